//! The reading side of the servo bus, in core's terms only (no board, no `unsafe`): every
//! [`SYNC_READ_PERIOD_TICKS`] ticks a Sync Read of Present Position for the rig's servos,
//! and the replies, parsed from whatever bytes UART0 received by core's [`Receiver`], matched
//! to the request and counted.
//!
//! Nothing here waits. The request goes out after the tick's Sync Write; the tick loop hands
//! over the received bytes at the start of every tick; a request still short of replies
//! [`REPLY_TIMEOUT_TICKS`] ticks (emulated or real time) after it was sent is counted as a
//! timeout, and the receiver is told the line went quiet so a cut-off reply cannot swallow
//! the next one. With QEMU's `-serial file:` nobody answers: every request times out and the
//! stream of goals is exactly what it would be without the reads. Time is SysTick's tick
//! count, which runs on through start-up (where `main.rs` sends one read with the longer
//! [`STARTUP_TIMEOUT_TICKS`]) into the animation loop.
//!
//! Replies are trusted no further than they check out: a status from an ID not asked, a
//! second reply from one servo, a reply after its request timed out, or one whose data is not
//! four bytes is counted as unexpected and otherwise ignored. The present positions are kept
//! ([`Bus::present`]) with the largest |goal - present| seen, the tracking error.

use armature_core::dynamixel::control_table::PRESENT_POSITION;
use armature_core::dynamixel::{self, EncodeError, Receiver, ServoId, StatusPacket};
use armature_core::rigs::openmanipulator_x as rig;
use armature_core::servo::Ticks;

/// Servos read: the rig's, in `rig::SERVOS` order.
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

/// Bytes the receiver holds: a whole round of replies (75 bytes) and some line noise.
pub const RX_CAPACITY: usize = 128;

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

/// What the bus saw, for the closing report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BusStats {
    /// Sync Reads sent.
    pub sync_reads: u32,
    /// Sync Reads whose every servo answered in time.
    pub reads_complete: u32,
    /// Sync Reads that timed out short of replies.
    pub reply_timeouts: u32,
    /// Replies missing at those timeouts, summed over servos.
    pub replies_missing: u32,
    /// Good replies: the right servo, in time, four bytes of Present Position.
    pub status_replies: u32,
    /// Replies whose error field reports an error or a hardware alert.
    pub status_errors: u32,
    /// Bytes received.
    pub rx_bytes: u32,
    /// Frames the receiver refused (bad CRC, bad length, truncated, too long).
    pub rx_frame_errors: u32,
    /// Well-formed frames that answer nothing asked (see the module doc).
    pub rx_unexpected: u32,
    /// The largest |goal - present position| over every good reply, ticks, the goal being
    /// the one sent in the same tick as the request.
    pub tracking_error_max: u32,
    /// The most ticks a complete read took, from the tick it was sent to the tick its last
    /// reply was parsed (0: within the tick; replies are parsed at the start of each tick,
    /// so 1 is the least a reply that crosses the wire can show).
    pub reply_latency_max_ticks: u32,
}

/// The Sync Read waiting for replies.
#[derive(Clone, Copy, Debug)]
struct PendingRead {
    sent_tick: u32,
    timeout_ticks: u32,
    goals: Option<[Ticks; SERVO_COUNT]>,
    answered: [bool; SERVO_COUNT],
}

/// The bus's reading state; lives in a `static` (see `main.rs`).
pub struct Bus {
    rx: Receiver<RX_CAPACITY>,
    pending: Option<PendingRead>,
    present: [Option<Ticks>; SERVO_COUNT],
    stats: BusStats,
}

impl Bus {
    /// Nothing sent, nothing received.
    pub const fn new() -> Bus {
        Bus {
            rx: Receiver::new(),
            pending: None,
            present: [None; SERVO_COUNT],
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
                tracking_error_max: 0,
                reply_latency_max_ticks: 0,
            },
        }
    }

    /// True when animation tick `tick` (from 0) sends a Sync Read.
    pub const fn read_due(tick: u32) -> bool {
        tick % SYNC_READ_PERIOD_TICKS == 0
    }

    /// Takes the bytes received since the last call, parses what replies they complete, and
    /// times out a request whose time is up at tick `tick` (SysTick's count).
    pub fn poll(&mut self, tick: u32, bytes: &[u8]) {
        self.stats.rx_bytes = self
            .stats
            .rx_bytes
            .saturating_add(u32::try_from(bytes.len()).unwrap_or(u32::MAX));
        let mut rest = bytes;
        while !rest.is_empty() {
            let taken = self.rx.push(rest);
            rest = rest.get(taken..).unwrap_or(&[]);
            self.drain(tick);
            if taken == 0 {
                // Full and nothing to take out: cannot happen with frames that fit, but
                // starting afresh beats spinning on it.
                self.rx.clear();
                self.stats.rx_frame_errors = self.stats.rx_frame_errors.saturating_add(1);
            }
        }
        if let Some(p) = self.pending {
            if tick.wrapping_sub(p.sent_tick) >= p.timeout_ticks {
                self.time_out(tick);
            }
        }
    }

    /// Writes a Sync Read of Present Position into `buf` and returns its length. It is
    /// sent at tick `tick` (SysTick's count) and waits `timeout_ticks` for replies; `goals`
    /// are the goals last sent, which the replies are compared with (`None` before any goal
    /// went out: at start-up there is nothing to track).
    pub fn start_read(
        &mut self,
        tick: u32,
        timeout_ticks: u32,
        goals: Option<&[Ticks; SERVO_COUNT]>,
        buf: &mut [u8],
    ) -> Result<usize, EncodeError> {
        if self.pending.is_some() {
            // The period outlasts the timeout, so `poll` has already closed it; should the
            // constants ever say otherwise, the old request still ends as a timeout.
            self.time_out(tick);
        }
        let len = dynamixel::sync_read(buf, PRESENT_POSITION, PRESENT_POSITION_LEN, &IDS)?;
        self.pending = Some(PendingRead {
            sent_tick: tick,
            timeout_ticks,
            goals: goals.copied(),
            answered: [false; SERVO_COUNT],
        });
        self.stats.sync_reads = self.stats.sync_reads.saturating_add(1);
        Ok(len)
    }

    /// The counts so far.
    pub fn stats(&self) -> BusStats {
        self.stats
    }

    /// The last Present Position each servo reported (`None` before its first reply).
    pub fn present(&self) -> &[Option<Ticks>; SERVO_COUNT] {
        &self.present
    }

    /// True while a Sync Read waits for replies.
    pub fn read_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// Ends the pending request short of replies.
    fn time_out(&mut self, tick: u32) {
        if let Some(p) = self.pending.take() {
            let missing = p.answered.iter().filter(|&&a| !a).count();
            self.stats.reply_timeouts = self.stats.reply_timeouts.saturating_add(1);
            self.stats.replies_missing = self
                .stats
                .replies_missing
                .saturating_add(u32::try_from(missing).unwrap_or(u32::MAX));
        }
        // A reply cut off mid-frame will not be completed: report it now, not when its
        // length field has swallowed the next reply's bytes.
        self.rx.line_idle();
        self.drain(tick);
    }

    /// Takes every whole frame (or frame error) out of the receiver, at tick `tick`.
    fn drain(&mut self, tick: u32) {
        let Bus {
            rx,
            pending,
            present,
            stats,
        } = self;
        while let Some(next) = rx.next_frame() {
            match next.map(|frame| frame.status()) {
                Ok(Ok(status)) => on_status(status, tick, pending, present, stats),
                // An instruction (a half-duplex line can echo the firmware's own frames).
                Ok(Err(_)) => stats.rx_unexpected = stats.rx_unexpected.saturating_add(1),
                Err(_) => stats.rx_frame_errors = stats.rx_frame_errors.saturating_add(1),
            }
        }
    }
}

/// Accounts for one status packet, parsed at tick `tick`, against the pending request.
fn on_status(
    status: StatusPacket<'_>,
    tick: u32,
    pending: &mut Option<PendingRead>,
    present: &mut [Option<Ticks>; SERVO_COUNT],
    stats: &mut BusStats,
) {
    let unexpected = |stats: &mut BusStats| {
        stats.rx_unexpected = stats.rx_unexpected.saturating_add(1);
    };
    let Some(i) = IDS.iter().position(|&id| id == status.id) else {
        return unexpected(stats);
    };
    let Some(p) = pending.as_mut() else {
        return unexpected(stats);
    };
    if p.answered.get(i).copied().unwrap_or(true) {
        return unexpected(stats);
    }
    if let Some(answered) = p.answered.get_mut(i) {
        *answered = true;
    }
    if status.error.alert() || status.error.error().is_some() {
        // An error status carries no position; an alert's data is valid but the servo
        // needs attention. Counted either way; only an error keeps its position out.
        stats.status_errors = stats.status_errors.saturating_add(1);
    }
    if status.error.error().is_none() {
        match status.params {
            &[a, b, c, d] => {
                let ticks = Ticks(i32::from_le_bytes([a, b, c, d]));
                if let Some(slot) = present.get_mut(i) {
                    *slot = Some(ticks);
                }
                if let Some(goal) = p.goals.as_ref().and_then(|g| g.get(i)) {
                    stats.tracking_error_max =
                        stats.tracking_error_max.max(goal.0.abs_diff(ticks.0));
                }
                stats.status_replies = stats.status_replies.saturating_add(1);
            }
            _ => unexpected(stats),
        }
    }
    if p.answered.iter().all(|&a| a) {
        stats.reads_complete = stats.reads_complete.saturating_add(1);
        stats.reply_latency_max_ticks = stats
            .reply_latency_max_ticks
            .max(tick.wrapping_sub(p.sent_tick));
        *pending = None;
    }
}
