//! The firmware's side of core's bus boundary: [`Bus`] implements
//! [`ServoBus`](armature_core::dynamixel::bus::ServoBus) over a byte [`Port`] (UART0 and
//! SysTick on the board, a scripted double in the host tests), in core's terms only (no
//! board, no `unsafe`), so the host tests compile this module and drive every method.
//!
//! What streams never waits. [`ServoBus::write_goals`] encodes one Sync Write with core's
//! codec and sends it; [`ServoBus::request_present`] sends a Sync Read of Present Position
//! and returns; [`ServoBus::poll_present`] with [`Micros::ZERO`] parses what the port has
//! received (core's [`Receiver`]) and returns at once, and with a longer wait polls the port
//! no longer than told, on the port's microsecond clock. A request still short of replies
//! [`Bus::set_reply_timeout`] ticks (SysTick periods: emulated or real time) after it went
//! out is closed by the next poll: its missing servos read
//! [`ReadFault::Timeout`](core_bus::ReadFault::Timeout), or
//! [`ReadFault::Corrupt`](core_bus::ReadFault::Corrupt) when a garbled frame came in their
//! place, and the receiver is told the line went quiet so a cut-off reply cannot swallow the
//! next one. The tick loop polls at the start of every tick, so replies are parsed as they come;
//! with QEMU's `-serial file:` nobody answers and every request times out.
//!
//! Ping, read and write are acknowledged exchanges for start-up: the instruction goes out
//! and the port is polled, sleeping between interrupts ([`Port::wait`]), until the servo's
//! status comes or [`EXCHANGE_TIMEOUT_TICKS`] pass. One attempt each: the caller decides
//! what a silent servo means.
//!
//! Replies are trusted no further than they check out: a status from an ID not asked, a
//! second reply from one servo, a reply after its request closed, one whose data is not the
//! length asked, or an instruction (a half-duplex echo) is counted as unexpected and
//! otherwise ignored. [`Feedback`] keeps what the readings said: each servo's last position
//! and the largest |goal - present| against the goals of the request's tick.
//!
//! This file is the bus itself: its constants, the port, errors, counts and the
//! `ServoBus` methods. What an open request waits for, and which replies answer it, is
//! [`request`]; what the application keeps of the readings is [`feedback`].

mod feedback;
mod request;

pub use feedback::Feedback;
// `bus::Known` as before the split, though nothing names it yet (code takes it from
// `Feedback::known`), so the import is allowed to go unused.
#[allow(unused_imports)]
pub use feedback::Known;

use armature_core::dynamixel::bus::{self as core_bus, BusErrorKind, Micros, Reading, ServoBus};
use armature_core::dynamixel::control_table::{Address, PRESENT_POSITION};
use armature_core::dynamixel::{self, EncodeError, ErrorField, PingReply, Receiver, ServoId};
use armature_core::rigs::openmanipulator_x as rig;
use armature_core::servo::Ticks;
use request::{Awaiting, OpenRead};

/// Servos read: the rig's, in `rig::SERVOS` order. A request names at most this many.
pub const SERVO_COUNT: usize = rig::SERVOS.len();

/// Ticks between two Sync Reads: 10 Hz of position feedback, a tenth of the goal rate, so
/// reading costs the bus little (a request is 19 bytes, the replies 5 x 15).
pub const SYNC_READ_PERIOD_TICKS: u32 = 10;

/// Ticks a Sync Read waits for its replies: 50 ms. On a real 1 Mbps bus five replies take
/// about 1 ms (plus each servo's return delay); under QEMU on a pseudo-terminal the CMSDK
/// UART's one-byte receive buffer takes bytes at the pace of QEMU's main loop, and a round of
/// replies was seen to take up to 30 ms of emulated time on `EmulatedClock::RealTime` (the
/// runner's; the clock a real-time peer needs). Waiting longer than needed costs nothing but
/// the time to notice a silent servo; the period stays longer, so one request is out at a
/// time.
pub const REPLY_TIMEOUT_TICKS: u32 = 5;

/// Ticks the start-up Sync Read waits: 0.5 s, time for servos still booting after power-on
/// (and for a peer on a pseudo-terminal to be scheduled). Start-up is outside the tick budget.
pub const STARTUP_TIMEOUT_TICKS: u32 = 50;

/// Ticks an acknowledged exchange waits for its status: as long as a Sync Read's round, for
/// the same pseudo-terminal pace.
pub const EXCHANGE_TIMEOUT_TICKS: u32 = REPLY_TIMEOUT_TICKS;

/// Bytes the receiver holds: a whole round of replies (75 bytes) and some line noise.
pub const RX_CAPACITY: usize = 128;

/// Room for one instruction: a Sync Write of five goals is 14 + 5 x 5 = 39 bytes unstuffed;
/// the rest is headroom for stuffing (a goal's bytes never hold FF FF FD, but the CRC could
/// start one), so the firmware's own frames never fail to encode. A larger instruction is
/// refused as [`Error::Unsendable`].
pub const FRAME_CAPACITY: usize = 64;

/// Received bytes taken from the port per step; one pump takes at most [`RX_STEPS`] steps,
/// so a babbling line cannot stretch a tick without bound.
const RX_CHUNK: usize = 32;
/// Steps per pump: 8 x 32 bytes drain the board's whole 256-byte ring.
const RX_STEPS: usize = 8;

/// Bytes of Present Position.
const PRESENT_POSITION_LEN: u16 = 4;

/// The IDs of [`SERVO_COUNT`] servos, as the Sync Read lists them.
pub const IDS: [ServoId; SERVO_COUNT] = {
    let mut ids = [ServoId::BROADCAST; SERVO_COUNT];
    let mut i = 0;
    while i < SERVO_COUNT {
        ids[i] = rig::SERVOS[i].id();
        i += 1;
    }
    ids
};

// One request out at a time; and a Sync Read names servos, which the broadcast ID is not.
const _: () = {
    assert!(REPLY_TIMEOUT_TICKS < SYNC_READ_PERIOD_TICKS);
    let mut i = 0;
    while i < SERVO_COUNT {
        assert!(!IDS[i].is_broadcast(), "a servo has the broadcast ID");
        i += 1;
    }
};

/// What carries the bytes and tells the time: UART0 and SysTick on the board.
pub trait Port {
    /// Writes `bytes` on the line, all of them, before returning.
    fn send(&mut self, bytes: &[u8]);
    /// Moves what has been received since the last call into `out`, oldest first, and
    /// returns how many bytes; never waits.
    fn receive(&mut self, out: &mut [u8]) -> usize;
    /// The tick count: SysTick periods since the tick started, wrapping.
    fn ticks(&mut self) -> u32;
    /// A microsecond clock, wrapping.
    fn micros(&mut self) -> u32;
    /// Sleeps until a byte may have arrived or the tick count may differ from `tick`
    /// (the next interrupt); may return sooner.
    fn wait(&mut self, tick: u32);
}

/// What went wrong on the bus. `Display` says which servo and the kind in core's words, no
/// more: every string here costs flash.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The servo did not answer in time.
    Timeout(ServoId),
    /// Only garbled frames, or a reply of the wrong length, came from it.
    Corrupt(ServoId),
    /// It answered with an error number or its alert bit set.
    Status(ServoId, ErrorField),
    /// The instruction cannot go out: larger than [`FRAME_CAPACITY`], more servos than a
    /// read holds ([`SERVO_COUNT`]), or an exchange with the broadcast ID, which no one
    /// servo answers.
    Unsendable,
}

impl core_bus::BusError for Error {
    fn kind(&self) -> BusErrorKind {
        match self {
            Error::Timeout(_) => BusErrorKind::Timeout,
            Error::Corrupt(_) => BusErrorKind::Corrupt,
            Error::Status(..) => BusErrorKind::Status,
            Error::Unsendable => BusErrorKind::Other,
        }
    }

    fn servo(&self) -> Option<ServoId> {
        match *self {
            Error::Timeout(id) | Error::Corrupt(id) | Error::Status(id, _) => Some(id),
            Error::Unsendable => None,
        }
    }
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use core_bus::BusError;
        match self.servo() {
            // The ID as a u32: its Display is linked for the report already.
            Some(id) => write!(f, "servo {}: {}", u32::from(id.get()), self.kind().name()),
            None => f.write_str("instruction cannot be sent"),
        }
    }
}

impl core::error::Error for Error {}

/// What the bus saw, for the closing report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BusStats {
    /// Sync Reads sent.
    pub sync_reads: u32,
    /// Sync Reads every servo answered (a reply of any kind) before they closed.
    pub reads_complete: u32,
    /// Sync Reads closed short of replies (by their timeout, the next request or
    /// [`ServoBus::close_present`]).
    pub reply_timeouts: u32,
    /// Replies missing when those reads closed, summed over servos.
    pub replies_missing: u32,
    /// Good replies to Sync Reads: the right servo, in time, four bytes of Present Position.
    pub status_replies: u32,
    /// Sync Read replies whose error field reports an error or a hardware alert.
    pub status_errors: u32,
    /// Bytes received.
    pub rx_bytes: u32,
    /// Frames the receiver refused (bad CRC, bad length, truncated, too long).
    pub rx_frame_errors: u32,
    /// Well-formed frames that answer nothing asked (see the module doc).
    pub rx_unexpected: u32,
    /// The most ticks a complete read took, from the tick it was sent to the tick its last
    /// reply was parsed (0: within the tick; the tick loop polls at the start of each tick,
    /// so 1 is the least a reply that crosses the wire can show there).
    pub reply_latency_max_ticks: u32,
}

/// Core's [`ServoBus`] over a [`Port`]; lives in a `static` (see `main.rs`).
pub struct Bus<P> {
    port: P,
    rx: Receiver<RX_CAPACITY>,
    frame: [u8; FRAME_CAPACITY],
    read: Option<OpenRead>,
    reply_timeout_ticks: u32,
    stats: BusStats,
}

impl<P: Port> Bus<P> {
    /// Nothing sent, nothing received; Sync Reads wait [`REPLY_TIMEOUT_TICKS`].
    pub const fn new(port: P) -> Bus<P> {
        Bus {
            port,
            rx: Receiver::new(),
            frame: [0; FRAME_CAPACITY],
            read: None,
            reply_timeout_ticks: REPLY_TIMEOUT_TICKS,
            stats: BusStats {
                sync_reads: 0,
                reads_complete: 0,
                reply_timeouts: 0,
                replies_missing: 0,
                status_replies: 0,
                status_errors: 0,
                rx_bytes: 0,
                rx_frame_errors: 0,
                rx_unexpected: 0,
                reply_latency_max_ticks: 0,
            },
        }
    }

    /// True when animation tick `tick` (from 0) sends a Sync Read.
    pub const fn read_due(tick: u32) -> bool {
        tick % SYNC_READ_PERIOD_TICKS == 0
    }

    /// Sets how many ticks the Sync Reads requested from now on wait for their replies.
    pub fn set_reply_timeout(&mut self, ticks: u32) {
        self.reply_timeout_ticks = ticks;
    }

    /// The counts so far.
    pub fn stats(&self) -> BusStats {
        self.stats
    }

    /// True while a Sync Read waits for replies.
    pub fn read_pending(&self) -> bool {
        self.read.as_ref().is_some_and(|r| !r.complete())
    }

    /// The port, for its own counts.
    pub fn port(&self) -> &P {
        &self.port
    }

    /// Sends the first `len` bytes of the frame buffer (an encoder's length, so never more
    /// than the buffer; taken with `get` all the same, sending nothing rather than
    /// panicking).
    fn send(&mut self, len: usize) {
        self.port.send(self.frame.get(..len).unwrap_or(&[]));
    }

    /// Moves what the port received into the receiver and accounts for every whole frame,
    /// at tick `tick`: as the awaited exchange's answer if there is one, else against the
    /// open read.
    fn pump(&mut self, tick: u32, mut awaiting: Option<&mut Awaiting<'_>>) {
        let mut chunk = [0u8; RX_CHUNK];
        for _ in 0..RX_STEPS {
            let n = self.port.receive(&mut chunk);
            let bytes = chunk.get(..n).unwrap_or(&[]);
            self.stats.rx_bytes = self
                .stats
                .rx_bytes
                .saturating_add(u32::try_from(n).unwrap_or(u32::MAX));
            let mut rest = bytes;
            while !rest.is_empty() {
                let taken = self.rx.push(rest);
                rest = rest.get(taken..).unwrap_or(&[]);
                self.drain(tick, awaiting.as_deref_mut());
                if taken == 0 {
                    // Full and nothing to take out: cannot happen with frames that fit, but
                    // starting afresh beats spinning on it.
                    self.rx.clear();
                    self.stats.rx_frame_errors = self.stats.rx_frame_errors.saturating_add(1);
                }
            }
            if n < RX_CHUNK {
                break;
            }
        }
    }

    /// Takes every whole frame (or frame error) out of the receiver, at tick `tick`.
    fn drain(&mut self, tick: u32, mut awaiting: Option<&mut Awaiting<'_>>) {
        let Bus {
            rx, read, stats, ..
        } = self;
        while let Some(next) = rx.next_frame() {
            match next.map(|frame| frame.status()) {
                Ok(Ok(status)) => {
                    let taken = match awaiting.as_deref_mut() {
                        Some(a) => a.take(status),
                        None => read.as_mut().is_some_and(|r| r.take(status, tick, stats)),
                    };
                    if !taken {
                        stats.rx_unexpected = stats.rx_unexpected.saturating_add(1);
                    }
                }
                // An instruction (a half-duplex line can echo the firmware's own frames).
                Ok(Err(_)) => stats.rx_unexpected = stats.rx_unexpected.saturating_add(1),
                Err(_) => {
                    stats.rx_frame_errors = stats.rx_frame_errors.saturating_add(1);
                    match awaiting.as_deref_mut() {
                        Some(a) => a.garbled = true,
                        None => {
                            if let Some(r) = read.as_mut() {
                                r.garble();
                            }
                        }
                    }
                }
            }
        }
    }

    /// Ends the open read, if any, short of the replies still missing: a reply cut off
    /// mid-frame will not be completed, so it is reported now, not when its length field
    /// has swallowed the next reply's bytes.
    fn finish(&mut self, tick: u32) {
        self.rx.line_idle();
        self.drain(tick, None);
        if let Some(r) = self.read.as_mut() {
            let missing = r.miss();
            if missing > 0 {
                self.stats.reply_timeouts = self.stats.reply_timeouts.saturating_add(1);
                self.stats.replies_missing = self.stats.replies_missing.saturating_add(missing);
            }
        }
    }

    /// Closes the open read and forgets whatever is left of earlier replies, so none can be
    /// taken for the answer to what goes out next; returns the tick.
    fn quiet(&mut self) -> u32 {
        let tick = self.port.ticks();
        self.pump(tick, None);
        self.finish(tick);
        self.read = None;
        self.rx.clear();
        tick
    }

    /// Sends the `encoded` instruction to `id` and waits for its status, whose data must
    /// fill `reply`.
    fn exchange(
        &mut self,
        id: ServoId,
        encoded: Result<usize, EncodeError>,
        reply: &mut [u8],
    ) -> Result<(), Error> {
        let len = encoded.map_err(|_| Error::Unsendable)?;
        if id.is_broadcast() {
            return Err(Error::Unsendable);
        }
        let sent = self.quiet();
        self.send(len);
        let mut awaiting = Awaiting {
            id,
            data: reply,
            outcome: None,
            garbled: false,
        };
        loop {
            let tick = self.port.ticks();
            self.pump(tick, Some(&mut awaiting));
            if let Some(outcome) = awaiting.outcome {
                return outcome;
            }
            if tick.wrapping_sub(sent) >= EXCHANGE_TIMEOUT_TICKS {
                self.rx.line_idle();
                self.drain(tick, Some(&mut awaiting));
                return awaiting.outcome.unwrap_or(Err(if awaiting.garbled {
                    Error::Corrupt(id)
                } else {
                    Error::Timeout(id)
                }));
            }
            self.port.wait(tick);
        }
    }
}

impl<P: Port> ServoBus for Bus<P> {
    type Error = Error;

    fn ping(&mut self, id: ServoId) -> Result<PingReply, Error> {
        let len = dynamixel::ping(&mut self.frame, id);
        let mut params = [0u8; 3];
        self.exchange(id, len, &mut params)?;
        PingReply::from_params(&params).map_err(|_| Error::Corrupt(id))
    }

    fn read(&mut self, id: ServoId, address: Address, data: &mut [u8]) -> Result<(), Error> {
        let n = u16::try_from(data.len()).map_err(|_| Error::Unsendable)?;
        let len = dynamixel::read(&mut self.frame, id, address, n);
        self.exchange(id, len, data)
    }

    fn write(&mut self, id: ServoId, address: Address, data: &[u8]) -> Result<(), Error> {
        let len = dynamixel::write(&mut self.frame, id, address, data);
        self.exchange(id, len, &mut [])
    }

    fn write_goals(&mut self, ids: &[ServoId], goals: &[Ticks]) -> Result<(), Error> {
        let items = ids.iter().copied().zip(goals.iter().copied());
        let len = dynamixel::sync_write_goal_positions(&mut self.frame, items)
            .map_err(|_| Error::Unsendable)?;
        self.send(len);
        Ok(())
    }

    fn request_present(&mut self, ids: &[ServoId]) -> Result<(), Error> {
        if ids.len() > SERVO_COUNT {
            return Err(Error::Unsendable);
        }
        let tick = self.quiet();
        let len =
            dynamixel::sync_read(&mut self.frame, PRESENT_POSITION, PRESENT_POSITION_LEN, ids)
                .map_err(|_| Error::Unsendable)?;
        self.send(len);
        self.read = Some(OpenRead::new(ids, tick, self.reply_timeout_ticks));
        self.stats.sync_reads = self.stats.sync_reads.saturating_add(1);
        Ok(())
    }

    fn poll_present(&mut self, readings: &mut [Reading], wait: Micros) -> Result<bool, Error> {
        // The clock is read only for a real wait: the tick loop's polls never wait.
        let start = if wait.0 == 0 { 0 } else { self.port.micros() };
        loop {
            let tick = self.port.ticks();
            self.pump(tick, None);
            if self
                .read
                .as_ref()
                .is_some_and(|r| !r.complete() && tick.wrapping_sub(r.sent_tick) >= r.timeout_ticks)
            {
                self.finish(tick);
            }
            let Some(read) = self.read.as_ref() else {
                // Nothing asked: nothing pending.
                return Ok(true);
            };
            read.copy_to(readings);
            if read.complete() {
                self.read = None;
                return Ok(true);
            }
            if wait.0 == 0 || self.port.micros().wrapping_sub(start) >= wait.0 {
                return Ok(false);
            }
        }
    }

    fn close_present(&mut self, readings: &mut [Reading]) -> Result<(), Error> {
        let tick = self.port.ticks();
        self.pump(tick, None);
        self.finish(tick);
        if let Some(read) = self.read.take() {
            read.copy_to(readings);
        }
        Ok(())
    }
}
