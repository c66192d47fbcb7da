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

use armature_core::dynamixel::bus::{self, BusErrorKind, Micros, ReadFault, Reading, ServoBus};
use armature_core::dynamixel::control_table::{self as ct, Address, PRESENT_POSITION};
use armature_core::dynamixel::{
    self as dxl, sync_write_goal_positions, ErrorNumber, HardwareErrorStatus, PingReply, Receiver,
    ServoId,
};
use armature_core::servo::Ticks;
use dynamixel2::{ReadError, TransferError, WriteError};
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

/// What went wrong on the bus. `Display` names the servo and the failure; the OS's words,
/// when there are any, are the error's source, printed once after it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BusError {
    /// A baud rate the servos cannot use (and a serial port would divide by).
    #[error(
        "{baud} bps is not a rate Dynamixel X-series servos use (one of {})",
        rates()
    )]
    UnsupportedBaud {
        /// The rate asked for.
        baud: u32,
    },
    /// The path is not a serial port at all.
    #[error("{} is not a serial port ({what})", path.display())]
    NotASerialPort {
        /// The path.
        path: PathBuf,
        /// What it is instead.
        what: &'static str,
    },
    /// The port could not be opened.
    #[error("cannot open {}", path.display())]
    Open {
        /// The port.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// The port went away (adapter unplugged, virtual bus stopped).
    #[error("the port {} is gone; is the adapter still plugged in?", path.display())]
    PortGone {
        /// The port.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// No answer in time.
    #[error("servo {id}: no answer (timeout) after {attempts} attempts")]
    Timeout {
        /// The servo.
        id: ServoId,
        /// Attempts made.
        attempts: u32,
    },
    /// The answer was corrupted.
    #[error("servo {id}: corrupted answer ({detail}) after {attempts} attempts")]
    Corrupt {
        /// The servo.
        id: ServoId,
        /// What was wrong.
        detail: String,
        /// Attempts made.
        attempts: u32,
    },
    /// The servo answered with an error status or its alert bit.
    #[error("servo {id}: {}", describe_status(*error, *alert, *hardware))]
    Status {
        /// The servo.
        id: ServoId,
        /// The error number, if any (the alert bit alone carries none).
        error: Option<ErrorNumber>,
        /// The alert bit.
        alert: bool,
        /// The hardware error status, when it could be read.
        hardware: Option<HardwareErrorStatus>,
    },
    /// An instruction that cannot be encoded (too many servos for one frame).
    #[error("cannot encode the {what}")]
    Encode {
        /// Which instruction.
        what: &'static str,
        /// Why.
        source: dxl::EncodeError,
    },
    /// Any other I/O failure.
    #[error("I/O error on {}", path.display())]
    Io {
        /// The port.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
}

impl bus::BusError for BusError {
    fn kind(&self) -> BusErrorKind {
        match self {
            BusError::Timeout { .. } => BusErrorKind::Timeout,
            BusError::Corrupt { .. } => BusErrorKind::Corrupt,
            BusError::Status { .. } => BusErrorKind::Status,
            BusError::PortGone { .. } => BusErrorKind::PortGone,
            _ => BusErrorKind::Other,
        }
    }

    fn servo(&self) -> Option<ServoId> {
        match self {
            BusError::Timeout { id, .. }
            | BusError::Corrupt { id, .. }
            | BusError::Status { id, .. } => Some(*id),
            _ => None,
        }
    }
}

impl BusError {
    /// True for the failures that a retry may cure.
    pub fn is_transient(&self) -> bool {
        bus::BusError::kind(self).is_transient()
    }
}

fn rates() -> String {
    (0..=7u8)
        .filter_map(ct::baud_rate)
        .map(|r| r.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A status's error field in words.
pub fn describe_status(
    error: Option<ErrorNumber>,
    alert: bool,
    hw: Option<HardwareErrorStatus>,
) -> String {
    let mut parts = Vec::new();
    if let Some(e) = error {
        parts.push(format!("error status: {e}"));
    }
    if alert {
        match hw {
            Some(h) if !h.is_empty() => parts.push(format!("hardware error: {h}")),
            Some(_) => parts.push("alert bit set (hardware error status reads clear)".to_string()),
            None => parts.push("alert bit set (hardware error status unreadable)".to_string()),
        }
    }
    if parts.is_empty() {
        parts.push("unexpected status".to_string());
    }
    parts.join("; ")
}

/// True for I/O errors that mean the port itself is gone.
fn is_gone(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::BrokenPipe
            | io::ErrorKind::NotConnected
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::UnexpectedEof
            | io::ErrorKind::NotFound
    ) || matches!(
        e.raw_os_error(),
        Some(5 /* EIO */ | 6 /* ENXIO */ | 19 /* ENODEV */)
    )
}

/// What `path` is, when it is plainly not a serial port.
fn not_a_port(path: &Path) -> Option<&'static str> {
    let meta = std::fs::metadata(path).ok()?;
    let t = meta.file_type();
    if t.is_dir() {
        return Some("a directory");
    }
    if t.is_file() {
        return Some("a regular file");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a named pipe");
        }
        if t.is_socket() {
            return Some("a socket");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
    }
    None
}

/// A failed exchange, sorted by whether a retry may cure it.
enum Failure {
    Transient(BusError),
    Fatal(BusError),
}

/// The last transient error with the number of attempts made.
fn with_attempts(last: Option<BusError>, id: ServoId, attempts: u32) -> BusError {
    match last {
        Some(BusError::Timeout { id, .. }) => BusError::Timeout { id, attempts },
        Some(BusError::Corrupt { id, detail, .. }) => BusError::Corrupt {
            id,
            detail,
            attempts,
        },
        Some(other) => other,
        None => BusError::Timeout { id, attempts },
    }
}

/// The Sync Read of Present Position waiting for its replies.
struct OpenRead {
    ids: Vec<ServoId>,
    readings: Vec<Reading>,
    // A frame that failed its checks while this servo was the next to answer: if no good
    // reply comes, the servo's answer was corrupted rather than missing.
    garbled: Vec<bool>,
    closes_at: Instant,
}

impl OpenRead {
    fn complete(&self) -> bool {
        !self.readings.contains(&Reading::Pending)
    }

    fn close(&mut self) {
        for (r, garbled) in self.readings.iter_mut().zip(&self.garbled) {
            if *r == Reading::Pending {
                *r = Reading::Missed(if *garbled {
                    ReadFault::Corrupt
                } else {
                    ReadFault::Timeout
                });
            }
        }
    }

    /// Accounts for one frame the receiver produced.
    fn take(
        &mut self,
        frame: Result<Result<dxl::StatusPacket<'_>, dxl::FrameError>, dxl::FrameError>,
    ) {
        let status = match frame {
            Ok(Ok(status)) => status,
            // An instruction: a half-duplex adapter echoing what was sent.
            Ok(Err(_)) => return,
            Err(_) => {
                if let Some(i) = self.readings.iter().position(|r| *r == Reading::Pending) {
                    if let Some(g) = self.garbled.get_mut(i) {
                        *g = true;
                    }
                }
                return;
            }
        };
        let Some(i) = self.ids.iter().position(|&id| id == status.id) else {
            return;
        };
        let Some(slot) = self.readings.get_mut(i) else {
            return;
        };
        if *slot != Reading::Pending {
            return; // a second answer from the same servo: not this request's
        }
        *slot = if status.error.alert() || status.error.error().is_some() {
            Reading::Missed(ReadFault::Status(status.error))
        } else {
            match *status.params {
                [a, b, c, d] => Reading::Position(Ticks(i32::from_le_bytes([a, b, c, d]))),
                _ => {
                    if let Some(g) = self.garbled.get_mut(i) {
                        *g = true;
                    }
                    Reading::Pending
                }
            }
        };
    }
}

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

    fn io(&self, source: io::Error) -> BusError {
        if is_gone(&source) {
            BusError::PortGone {
                path: self.path.clone(),
                source,
            }
        } else {
            BusError::Io {
                path: self.path.clone(),
                source,
            }
        }
    }

    fn write_error(&self, e: WriteError) -> BusError {
        match e {
            WriteError::Write(source) | WriteError::DiscardBuffer(source) => self.io(source),
            WriteError::BufferTooSmall(b) => BusError::Io {
                path: self.path.clone(),
                source: io::Error::other(format!("instruction too large: {b:?}")),
            },
        }
    }

    fn classify_read(&mut self, id: ServoId, e: ReadError) -> Failure {
        match e {
            ReadError::Io(source) if source.kind() == io::ErrorKind::TimedOut => {
                Failure::Transient(BusError::Timeout { id, attempts: 1 })
            }
            ReadError::Io(source) => Failure::Fatal(self.io(source)),
            ReadError::InvalidMessage(m) => Failure::Transient(BusError::Corrupt {
                id,
                detail: format!("{m}"),
                attempts: 1,
            }),
            ReadError::BufferFull(b) => Failure::Transient(BusError::Corrupt {
                id,
                detail: format!("{b}"),
                attempts: 1,
            }),
            ReadError::MotorError(m) => {
                let hardware = if m.alert() {
                    self.hardware_error_once(id)
                } else {
                    None
                };
                Failure::Fatal(BusError::Status {
                    id,
                    error: ErrorNumber::from_number(m.error_number()),
                    alert: m.alert(),
                    hardware,
                })
            }
        }
    }

    fn classify_transfer(&mut self, id: ServoId, e: TransferError) -> Failure {
        match e {
            TransferError::WriteError(w) => Failure::Fatal(self.write_error(w)),
            TransferError::ReadError(r) => self.classify_read(id, r),
        }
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

    /// Ends the open read, if any: what did not answer is missed.
    fn close_read(&mut self) {
        if let Some(read) = self.read.as_mut() {
            read.close();
        }
        self.read = None;
    }

    /// Moves what the port has received into the receiver and accounts for every whole
    /// frame, waiting at most `wait` for the first byte.
    fn receive(&mut self, wait: Duration) -> Result<(), BusError> {
        // Millisecond resolution is serial2's; a wait under 1 ms polls once.
        if self.port.set_read_timeout(wait).is_err() {
            // Only on a handle that cannot take a timeout; reading then blocks no longer
            // than the last timeout set, which is harmless.
        }
        let n = match self.port.read(&mut self.chunk) {
            Ok(0) => {
                return Err(self.io(io::Error::from(io::ErrorKind::UnexpectedEof)));
            }
            Ok(n) => n,
            Err(e)
                if e.kind() == io::ErrorKind::TimedOut || e.kind() == io::ErrorKind::WouldBlock =>
            {
                return Ok(())
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => return Ok(()),
            Err(e) => return Err(self.io(e)),
        };
        self.counters.bytes_read += n as u64;
        let chunk = std::mem::take(&mut self.chunk);
        let mut rest = chunk.get(..n).unwrap_or(&[]);
        while !rest.is_empty() {
            let taken = self.rx.push(rest);
            rest = rest.get(taken..).unwrap_or(&[]);
            self.drain_frames();
            if taken == 0 {
                // Full with no frame to take out: start afresh rather than spin.
                self.rx.clear();
                self.counters.bad_frames += 1;
            }
        }
        self.chunk = chunk;
        Ok(())
    }

    fn drain_frames(&mut self) {
        while let Some(next) = self.rx.next_frame() {
            if next.is_err() {
                self.counters.bad_frames += 1;
            }
            // With no read open, nobody asked: stale bytes of a closed request.
            if let Some(read) = self.read.as_mut() {
                read.take(next.map(|f| f.status()));
            }
        }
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
        let (bytes, alert) = self.with_retries(id, |s| {
            s.counters.bytes_written += 14;
            s.bus
                .read(id.get(), address.0, len)
                .map(|r| (r.data.to_vec(), r.alert))
        })?;
        self.check_alert(id, alert)?;
        for (d, b) in data.iter_mut().zip(bytes) {
            *d = b;
        }
        Ok(())
    }

    fn write(&mut self, id: ServoId, address: Address, data: &[u8]) -> Result<(), BusError> {
        let r = self.with_retries(id, |s| {
            s.counters.bytes_written += 12 + data.len() as u64;
            s.bus.write(id.get(), address.0, data)
        })?;
        self.check_alert(id, r.alert)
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
