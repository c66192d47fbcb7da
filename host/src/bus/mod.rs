//! The servo bus as the host sees it: core's [`ServoBus`] boundary over a serial port (a
//! real adapter or a virtual bus's pseudo-terminal).
//!
//! Two transports share the port. Acknowledged exchanges (ping, read, write: what the
//! pre-flight checks, `torque` and `scan` do) go through `dynamixel2`, with bounded retries
//! and a quiet time before each retry, since nothing streams then. What streams goes through
//! core's codec on a second handle to the same port: the Sync Write of goals (encoded as the
//! firmware encodes it, with the byte stuffing `dynamixel2` 0.9.1 leaves out), and the Sync
//! Read of present positions, whose replies core's [`Receiver`] parses from whatever bytes
//! have arrived, without ever sleeping to let the line go quiet. Every failure is put into
//! words that say which servo and what happened ("servo 12: hardware error: overheating").
//!
//! The errors and their words are in `error`, the open Sync Read's bookkeeping in `read`;
//! what they define is re-exported here, so `bus::BusError` and the rest keep their paths.

mod error;
mod read;

pub use error::{describe_status, BusError};

use armature_core::dynamixel::bus::{Micros, Reading, ServoBus};
use armature_core::dynamixel::control_table::{self as ct, Address, PRESENT_POSITION};
use armature_core::dynamixel::{
    self as dxl, sync_write_goal_positions, HardwareErrorStatus, PingReply, Receiver, ServoId,
};
use armature_core::servo::Ticks;
use dynamixel2::TransferError;
use error::{not_a_port, with_attempts, Failure};
use read::OpenRead;
use serial2::SerialPort;
use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How many times a timed-out or corrupted acknowledged exchange is tried again.
pub const DEFAULT_RETRIES: u32 = 3;

/// How long the bus is left to go quiet after a failed acknowledged exchange, before the
/// retry: a reply that comes late must not be taken for the answer to the next request.
/// Never used while streaming.
pub const SETTLE_AFTER_ERROR: Duration = Duration::from_millis(150);

/// Bytes of Present Position.
const PRESENT_LEN: u16 = 4;

/// Counts of what crossed the bus, for the summary and the benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BusCounters {
    /// Instruction bytes written (every kind of instruction).
    pub bytes_written: u64,
    /// Bytes of the Sync Write frames alone.
    pub sync_write_bytes: u64,
    /// Bytes received while reading present positions.
    pub bytes_read: u64,
    /// Frames that failed core's receiver's checks while reading present positions.
    pub bad_frames: u64,
}

/// A Dynamixel Protocol 2.0 bus on a serial port.
pub struct SerialBus {
    bus: dynamixel2::Bus<Vec<u8>, Vec<u8>>,
    port: SerialPort,
    path: PathBuf,
    baud: u32,
    retries: u32,
    counters: BusCounters,
    frame: Vec<u8>,
    rx: Receiver<512>,
    read: Option<OpenRead>,
    chunk: Vec<u8>,
}

impl std::fmt::Debug for SerialBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialBus")
            .field("path", &self.path)
            .field("baud", &self.baud)
            .finish()
    }
}

impl SerialBus {
    /// Opens `path` at `baud` bits per second, which must be a rate the servos use.
    pub fn open(path: &Path, baud: u32) -> Result<SerialBus, BusError> {
        if ct::baud_code(baud).is_none() {
            return Err(BusError::UnsupportedBaud { baud });
        }
        if let Some(what) = not_a_port(path) {
            return Err(BusError::NotASerialPort {
                path: path.to_path_buf(),
                what,
            });
        }
        let open_error = |source: io::Error| {
            // ENOTTY: it opened, but it has no serial line settings (e.g. /dev/null).
            if source.raw_os_error() == Some(25) {
                BusError::NotASerialPort {
                    path: path.to_path_buf(),
                    what: "a device without serial line settings",
                }
            } else if source.kind() == io::ErrorKind::NotFound {
                BusError::NoSuchPort {
                    path: path.to_path_buf(),
                }
            } else {
                BusError::Open {
                    path: path.to_path_buf(),
                    source,
                }
            }
        };
        let bus = dynamixel2::Bus::open(path, baud).map_err(open_error)?;
        let port = bus.serial_port().try_clone().map_err(open_error)?;
        Ok(SerialBus {
            bus,
            port,
            path: path.to_path_buf(),
            baud,
            retries: DEFAULT_RETRIES,
            counters: BusCounters::default(),
            frame: Vec::new(),
            rx: Receiver::new(),
            read: None,
            chunk: vec![0; 512],
        })
    }

    /// The port's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The line rate, bits per second.
    pub fn baud(&self) -> u32 {
        self.baud
    }

    /// Sets how many times transient failures of acknowledged exchanges are retried.
    pub fn set_retries(&mut self, retries: u32) {
        self.retries = retries;
    }

    /// What crossed the bus so far.
    pub fn counters(&self) -> BusCounters {
        self.counters
    }

    /// Runs `op` up to 1 + retries times while it fails transiently. Closes an open read
    /// first: `dynamixel2` throws away what the port has received when it writes.
    fn with_retries<T>(
        &mut self,
        id: ServoId,
        mut op: impl FnMut(&mut Self) -> Result<T, TransferError>,
    ) -> Result<T, BusError> {
        self.close_read();
        let attempts = self.retries.saturating_add(1);
        let mut last = None;
        for attempt in 0..attempts {
            if attempt > 0 {
                self.settle_after_error();
            }
            match op(self) {
                Ok(v) => return Ok(v),
                Err(e) => match self.classify_transfer(id, e) {
                    Failure::Transient(e) => last = Some(e),
                    Failure::Fatal(e) => return Err(e),
                },
            }
        }
        Err(with_attempts(last, id, attempts))
    }

    /// Reads the hardware error status of `id` once, without retries (used while already
    /// reporting an error).
    fn hardware_error_once(&mut self, id: ServoId) -> Option<HardwareErrorStatus> {
        // A servo with a latched hardware error answers reads with the alert bit set;
        // dynamixel2 passes the alert bit alone through with the data.
        self.bus
            .read_u8(id.get(), ct::HARDWARE_ERROR_STATUS.0)
            .ok()
            .map(|r| HardwareErrorStatus(r.data))
    }

    fn check_alert(&mut self, id: ServoId, alert: bool) -> Result<(), BusError> {
        if alert {
            let hardware = self.hardware_error_once(id);
            return Err(BusError::Status {
                id,
                error: None,
                alert: true,
                hardware,
            });
        }
        Ok(())
    }

    /// Pings every ID in `ids` once each (no retries: this is a search), in order.
    /// Servos that answer with an error or garbled are skipped; a port that fails ends it.
    pub fn scan(
        &mut self,
        ids: impl IntoIterator<Item = ServoId>,
    ) -> Result<Vec<(ServoId, PingReply, bool)>, BusError> {
        let saved = self.retries;
        self.retries = 0;
        let mut found = Vec::new();
        let mut result = Ok(());
        for id in ids {
            match self.ping_with_alert(id) {
                Ok((p, alert)) => found.push((id, p, alert)),
                Err(
                    BusError::Timeout { .. } | BusError::Status { .. } | BusError::Corrupt { .. },
                ) => {}
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.retries = saved;
        result.map(|()| found)
    }

    /// A ping, with the alert bit of the reply.
    pub fn ping_with_alert(&mut self, id: ServoId) -> Result<(PingReply, bool), BusError> {
        let r = self.with_retries(id, |s| {
            s.counters.bytes_written += 10;
            s.bus.ping(id.get())
        })?;
        Ok((
            PingReply {
                model: ct::ModelNumber(r.data.model),
                firmware: r.data.firmware,
            },
            r.alert,
        ))
    }

    /// Lets the bus go quiet, then throws away whatever arrived meanwhile (late replies to
    /// an exchange that already failed). Only outside streaming.
    pub fn settle_after_error(&mut self) {
        std::thread::sleep(SETTLE_AFTER_ERROR);
        // Failing to discard only risks a stale byte, which the next exchange's checks catch.
        let _ = self.port.discard_input_buffer();
        self.rx.clear();
    }
}

impl ServoBus for SerialBus {
    type Error = BusError;

    fn ping(&mut self, id: ServoId) -> Result<PingReply, BusError> {
        let (reply, alert) = self.ping_with_alert(id)?;
        self.check_alert(id, alert)?;
        Ok(reply)
    }

    fn read(&mut self, id: ServoId, address: Address, data: &mut [u8]) -> Result<(), BusError> {
        let len = u16::try_from(data.len()).unwrap_or(u16::MAX);
        // An answer with the alert bit set still carries valid data (the e-Manual: the
        // instruction was carried out); the alert is reported where it matters, by ping
        // before torque on and by the present-position reads while streaming.
        let bytes = self.with_retries(id, |s| {
            s.counters.bytes_written += 14;
            s.bus
                .read(id.get(), address.0, len)
                .map(|r| r.data.to_vec())
        })?;
        for (d, b) in data.iter_mut().zip(bytes) {
            *d = b;
        }
        Ok(())
    }

    /// The alert bit is why Hardware Error Status gets read: here it is the answer's
    /// context, not a failure of the read (which [`ServoBus::read`] would make it).
    fn hardware_error(&mut self, id: ServoId) -> Result<HardwareErrorStatus, BusError> {
        let (bytes, _alert) = self.with_retries(id, |s| {
            s.counters.bytes_written += 14;
            s.bus
                .read(id.get(), ct::HARDWARE_ERROR_STATUS.0, 1)
                .map(|r| (r.data.to_vec(), r.alert))
        })?;
        Ok(HardwareErrorStatus(bytes.first().copied().unwrap_or(0)))
    }

    fn write(&mut self, id: ServoId, address: Address, data: &[u8]) -> Result<(), BusError> {
        // As for reads: with the alert bit alone the write was carried out (torque off on an
        // overheated servo does switch it off); a refusal comes as an error number.
        self.with_retries(id, |s| {
            s.counters.bytes_written += 12 + data.len() as u64;
            s.bus.write(id.get(), address.0, data)
        })?;
        Ok(())
    }

    /// One Sync Write of Goal Position, encoded by core's codec (the one the firmware sends,
    /// checked byte for byte against dynamixel2's) and written straight to the port in one
    /// system call.
    fn write_goals(&mut self, ids: &[ServoId], goals: &[Ticks]) -> Result<(), BusError> {
        let n = ids.len().min(goals.len());
        // A frame is never larger than its unstuffed size plus one stuffing byte per three
        // bytes of body.
        let unstuffed = 14 + 5 * n;
        self.frame.resize(unstuffed + unstuffed / 3 + 1, 0);
        let items = ids.iter().copied().zip(goals.iter().copied());
        let len = sync_write_goal_positions(&mut self.frame, items).map_err(|source| {
            BusError::Encode {
                what: "Sync Write of goals",
                source,
            }
        })?;
        let frame = self.frame.get(..len).unwrap_or(&[]);
        self.port.write_all(frame).map_err(|e| self.io(e))?;
        self.counters.bytes_written += len as u64;
        self.counters.sync_write_bytes += len as u64;
        Ok(())
    }

    fn request_present(&mut self, ids: &[ServoId]) -> Result<(), BusError> {
        self.close_read();
        // Whatever is left of earlier replies goes before the new request is out, so it
        // cannot be taken for the new replies.
        self.receive(Duration::ZERO)?;
        self.rx.line_idle();
        self.drain_frames();
        self.rx.clear();
        let n = ids.len();
        self.frame.resize(14 + n + (14 + n) / 3 + 1, 0);
        let len = dxl::sync_read(&mut self.frame, PRESENT_POSITION, PRESENT_LEN, ids).map_err(
            |source| BusError::Encode {
                what: "Sync Read of present positions",
                source,
            },
        )?;
        let frame = self.frame.get(..len).unwrap_or(&[]);
        self.port.write_all(frame).map_err(|e| self.io(e))?;
        self.counters.bytes_written += len as u64;
        // Long enough for every reply on the wire, each servo's default 500 µs return delay
        // and an operating system's scheduling; the caller's waits are usually shorter.
        let reply_bytes = (11 + u64::from(PRESENT_LEN)) * n as u64;
        let wire_us = (len as u64 + reply_bytes) * 10 * 1_000_000 / u64::from(self.baud.max(1));
        let closes_at = Instant::now()
            + Duration::from_micros(wire_us + 500 * n as u64)
            + Duration::from_millis(30);
        self.read = Some(OpenRead {
            ids: ids.to_vec(),
            readings: vec![Reading::Pending; n],
            garbled: vec![false; n],
            closes_at,
        });
        Ok(())
    }

    fn close_present(&mut self, readings: &mut [Reading]) -> Result<(), BusError> {
        // A reply cut off mid-frame will not be completed: count it as garbled now.
        self.rx.line_idle();
        self.drain_frames();
        if let Some(read) = self.read.as_mut() {
            read.close();
            for (out, r) in readings.iter_mut().zip(&read.readings) {
                *out = *r;
            }
        }
        self.read = None;
        Ok(())
    }

    fn poll_present(&mut self, readings: &mut [Reading], wait: Micros) -> Result<bool, BusError> {
        let until = Instant::now() + Duration::from_micros(u64::from(wait.0));
        loop {
            let Some(read) = self.read.as_ref() else {
                // Nothing asked: nothing pending.
                return Ok(true);
            };
            let now = Instant::now();
            let done = read.complete();
            let expired = now >= read.closes_at;
            if done || expired || now >= until {
                if !done && expired {
                    self.rx.line_idle();
                    self.drain_frames();
                }
                let Some(read) = self.read.as_mut() else {
                    return Ok(true);
                };
                if !read.complete() && expired {
                    read.close();
                }
                for (out, r) in readings.iter_mut().zip(&read.readings) {
                    *out = *r;
                }
                let complete = read.complete();
                if complete {
                    self.read = None;
                }
                return Ok(complete);
            }
            let next = until.min(read.closes_at);
            self.receive(next.saturating_duration_since(now))?;
        }
    }
}
