//! Streaming a clip to servos, written against core's [`ServoBus`] boundary: the pre-flight
//! checks, the fixed-rate loop that drives core's [`Player`], and the exit policy.
//!
//! Before torque goes on, every servo is pinged, its model and operating mode checked and
//! its present position read; a servo outside its joint limits is reported (or refused);
//! then one Sync Write sets every Goal Position to the present position, so that enabling
//! torque moves nothing.
//!
//! Each frame is due on an absolute deadline (start + k periods). The player's goals go out
//! as one Sync Write at the deadline. When the loop falls behind, it skips to the current
//! deadline: the frames it missed are dropped (counted), the clip is stepped by all the time
//! that passed, and one frame is sent, whose goals move at most one step. Feedback is best
//! effort: a Sync Read of present positions is requested after the Sync Write and its
//! replies are collected until just before the next deadline, never later; a servo whose
//! reads fail `max_missed_reads` times in a row ends the stream. Sleeps wake at once on
//! SIGINT, SIGTERM and SIGHUP. Whatever ends the stream, the exit policy runs before
//! [`stream`] returns.
//!
//! A closed loop (a read every frame) sends each frame's goals and its read together
//! ([`ServoBus::write_goals_and_request`]); the read is a Fast Sync Read where the bus says
//! the servos take it, and [`check_wire`] counts its bytes and its one return delay.
//!
//! A rig whose servos are spread over several buses streams with [`stream_buses`]: one
//! loop sends frame k to every bus at deadline k, then collects every bus's replies, so
//! the buses' frames stay on the same deadlines and their wires work in parallel (nothing
//! here waits on one bus while another has something to send). A fault on any bus ends the
//! stream on all of them, and the exit policy runs on every bus.

use crate::bus::BusError;
use crate::clock::Clock;
use crate::csv_log::{CsvLog, LogError};
use crate::rig::{Rig, MAX_CLIPS, MAX_JOINTS, MAX_KEYFRAMES, MAX_SERVOS};
use crate::signals::{Signal, Stop};
use armature_core::clip::ClipIndex;
use armature_core::dynamixel::bus::{Micros, PresentRead, ReadFault, Reading, ServoBus};
use armature_core::dynamixel::ServoId;
use armature_core::layer::ClipLayer;
use armature_core::playback::{GoalCounts, GoalStage, PlaybackError, Player};
use armature_core::servo::Ticks;
use armature_core::state::InterpolationMode;
use std::time::{Duration, Instant};

/// Position mode, the operating mode goals are streamed in.
pub const POSITION_MODE: u8 = 3;

/// The bus every streaming function talks to.
pub type Bus<'b> = dyn ServoBus<Error = BusError> + 'b;

/// The player at the host rig's capacities.
pub type HostPlayer<'r> = Player<'r, MAX_JOINTS, MAX_KEYFRAMES, MAX_CLIPS, MAX_SERVOS>;

/// A clip layer at the host rig's capacities.
pub type HostLayer<'r> = ClipLayer<'r, MAX_JOINTS, MAX_KEYFRAMES, MAX_CLIPS>;

/// What happens to torque when streaming ends, whatever the reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum OnExit {
    /// Keep torque on: the servos hold the last goal.
    #[default]
    Hold,
    /// Turn torque off: the servos go limp.
    Release,
}

/// How long to stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlayLength {
    /// A number of seconds of animation time.
    Seconds(f64),
    /// A number of passes through the clip.
    Loops(u32),
    /// Exactly this many frames (tests and benchmarks).
    Frames(u64),
}

/// The most frames one stream may plan: a day at the highest rate.
pub const MAX_FRAMES: u64 = 10_000 * 86_400;

/// Everything `play` needs besides the rig and the bus.
#[derive(Clone, Debug)]
pub struct PlayOptions {
    /// The clip to play.
    pub clip: ClipIndex,
    /// Frames per second (checked by the caller: finite, 0.1..=10000).
    pub rate_hz: f64,
    /// How long.
    pub length: PlayLength,
    /// Step or lerp between key poses.
    pub interpolation: InterpolationMode,
    /// Torque policy at the end.
    pub on_exit: OnExit,
    /// A Sync Read of Present Position every this many frames sent (0: never).
    pub read_every: u32,
    /// Consecutive failed reads of one servo that end the stream (at least 1).
    pub max_missed_reads: u32,
}

/// Why a stream could not start or did not finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StreamError {
    /// Servos named by the rig did not answer.
    #[error("servos not found on the bus: {} (check power, wiring, IDs and baud rate; `armature scan` lists what answers)", list_ids(.0))]
    Missing(Vec<ServoId>),
    /// A servo is of another model than the rig says.
    #[error("servo {id}: the rig says {expected}, the servo reports model number {found}")]
    WrongModel {
        /// The servo.
        id: ServoId,
        /// What the rig names.
        expected: &'static str,
        /// What it answered.
        found: u16,
    },
    /// A servo is not in position mode.
    #[error(
        "servo {id}: operating mode is {mode} ({}), but armature streams in position mode (3) \
         only{}; set it with torque off, e.g. in ROBOTIS' Dynamixel Wizard, by writing 3 to \
         address 11",
        mode_name(*mode),
        if *mode == 4 { " (multi-turn goals are not supported)" } else { "" }
    )]
    WrongMode {
        /// The servo.
        id: ServoId,
        /// Its mode.
        mode: u8,
    },
    /// Servos stand outside their joint limits and `--refuse-outside-limits` was given.
    #[error("{} (--refuse-outside-limits: nothing was moved)", .0.join("; "))]
    OutsideLimits(Vec<String>),
    /// A servo's reads failed too many times in a row.
    #[error("{}; stopping", describe_missed(.servos, *.reads))]
    ReadsMissed {
        /// The servos, each with its last fault.
        servos: Vec<(ServoId, ReadFault)>,
        /// The reads in a row.
        reads: u32,
    },
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// The player refused (cannot happen with a validated rig and options).
    #[error("playback")]
    Playback(#[from] PlaybackError),
    /// The CSV log could not be written.
    #[error(transparent)]
    Log(#[from] LogError),
    /// Standard output could not be written (a closed pipe, a full disk).
    #[error("cannot write to standard output")]
    Output(#[source] std::io::Error),
    /// The length asked for comes to more frames than one stream may plan.
    #[error("{} frames is more than one stream may send ({MAX_FRAMES}); ask for less", crate::rig::number(*.0))]
    TooLong(f64),
    /// A frame is shorter than the time the bus needs on the wire for it.
    #[error("{0}")]
    TooFastForTheWire(String),
}

fn list_ids(ids: &[ServoId]) -> String {
    ids.iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn describe_missed(servos: &[(ServoId, ReadFault)], reads: u32) -> String {
    servos
        .iter()
        .map(|(id, f)| format!("servo {id}: {f} to {reads} reads in a row"))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The operating mode's name.
pub fn mode_name(mode: u8) -> &'static str {
    match mode {
        0 => "current",
        1 => "velocity",
        3 => "position",
        4 => "extended position",
        5 => "current-based position",
        16 => "PWM",
        _ => "unknown",
    }
}

/// What one streamed frame looked like (for the progress display and tests).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameReport {
    /// The frame's index: its deadline's number, from 0.
    pub frame: u64,
    /// Total frames planned.
    pub frames: u64,
    /// Animation time of the frame, seconds.
    pub time_s: f64,
    /// Frames per second sent so far.
    pub achieved_hz: f64,
    /// Largest |goal - present| of the last answered read, ticks.
    pub tracking_error_ticks: Option<u32>,
}

/// How a stream ended.
#[derive(Debug)]
pub enum StopReason {
    /// Every planned frame was sent (or dropped for lateness).
    Finished,
    /// A signal asked to stop.
    Signal(Signal),
    /// A fault ended it.
    Fault(StreamError),
}

/// Figures of a finished stream.
#[derive(Debug)]
pub struct Summary {
    /// Why it ended.
    pub reason: StopReason,
    /// Frames sent.
    pub frames_sent: u64,
    /// Frames planned.
    pub frames_planned: u64,
    /// Frames skipped because the loop fell behind their deadlines.
    pub frames_dropped: u64,
    /// Wall time from the first frame to the last.
    pub elapsed: Duration,
    /// Frames per second sent.
    pub achieved_hz: f64,
    /// Frames sent after their deadline by more than half a period.
    pub late_frames: u64,
    /// Send instants relative to the first frame, seconds (for period statistics).
    pub send_times_s: Vec<f64>,
    /// What the goal shaper did, frame by frame.
    pub goals: GoalCounts,
    /// Sync Reads requested.
    pub reads: u64,
    /// Servo replies that did not come, or came garbled, summed over reads and servos.
    pub missed_replies: u64,
    /// Tracking error of the last answered read, ticks.
    pub last_tracking_error_ticks: Option<u32>,
    /// Largest tracking error seen, ticks.
    pub max_tracking_error_ticks: Option<u32>,
    /// The goals of the last frame sent (map order).
    pub last_goals: Vec<Ticks>,
    /// What the exit policy did.
    pub exit_policy: ExitPolicyReport,
}

/// Checks the bus against the rig: every servo answers, is the right model and in
/// position mode. Returns the present positions (map order). Changes nothing on the
/// servos.
pub fn check_servos(bus: &mut Bus<'_>, rig: &Rig) -> Result<Vec<Ticks>, StreamError> {
    let all: Vec<usize> = (0..rig.servo_map.len()).collect();
    check_servos_in(bus, rig, &all)
}

/// [`check_servos`] for the rig's servos at map indices `servos` (those on this bus);
/// the present positions are in the order of `servos`.
pub fn check_servos_in(
    bus: &mut Bus<'_>,
    rig: &Rig,
    servos: &[usize],
) -> Result<Vec<Ticks>, StreamError> {
    let all: Vec<_> = rig.servos().collect();
    let chosen: Vec<_> = servos.iter().filter_map(|&i| all.get(i).copied()).collect();
    let mut missing = Vec::new();
    let mut found = Vec::new();
    for s in &chosen {
        match bus.ping(s.id()) {
            Ok(p) => found.push((s, p)),
            Err(BusError::Timeout { .. }) => missing.push(s.id()),
            Err(e) => return Err(e.into()),
        }
    }
    if !missing.is_empty() {
        return Err(StreamError::Missing(missing));
    }
    for (s, p) in &found {
        if p.model != s.model.number {
            return Err(StreamError::WrongModel {
                id: s.id(),
                expected: s.model.name,
                found: p.model.0,
            });
        }
    }
    for s in &chosen {
        let mode = bus.operating_mode(s.id())?;
        if mode != POSITION_MODE {
            return Err(StreamError::WrongMode { id: s.id(), mode });
        }
    }
    let mut present = Vec::with_capacity(chosen.len());
    for s in &chosen {
        present.push(bus.present_position(s.id())?);
    }
    Ok(present)
}

/// One line per servo that stands outside its joint limits, saying how it will be brought
/// in (empty when all are inside).
pub fn outside_limits(rig: &Rig, present: &[Ticks]) -> Result<Vec<String>, StreamError> {
    let mut stage = GoalStage::new(rig.max_step_ticks);
    stage.start(&rig.servo_map, present)?;
    Ok(stage
        .outside_limits(&rig.servo_map)
        .map(|o| {
            let joint = rig
                .hierarchy
                .node(o.spec.joint())
                .map_or("?", |n| n.name.as_str());
            let rate = match rig.max_step_ticks {
                Some(step) => format!("easing in at {step} ticks per frame"),
                None => "moving there in one frame (the rig sets no max_step_ticks)".to_string(),
            };
            format!(
                "servo {} starts outside {joint}'s limits (tick {}, limits {}..{}): {rate}",
                o.spec.id(),
                o.present,
                o.limits.min,
                o.limits.max
            )
        })
        .collect())
}

/// Sets every Goal Position to the present position (one Sync Write), then turns torque on
/// servo by servo, so that enabling torque moves nothing. On a failure, the servos already
/// enabled are listed in the error's context by the caller's exit policy.
pub fn enable_torque(bus: &mut Bus<'_>, rig: &Rig, present: &[Ticks]) -> Result<(), StreamError> {
    enable_torque_of(bus, &rig.servo_ids(), present)
}

/// [`enable_torque`] for the servos `ids` (those on this bus), `present[i]` for `ids[i]`.
pub fn enable_torque_of(
    bus: &mut Bus<'_>,
    ids: &[ServoId],
    present: &[Ticks],
) -> Result<(), StreamError> {
    bus.write_goals(ids, present)?;
    for &id in ids {
        bus.set_torque(id, true)?;
    }
    Ok(())
}

/// Each servo's Return Delay Time (address 9, in units of 2 µs), in microseconds, map
/// order: how long it waits before it answers.
pub fn return_delays_us(bus: &mut Bus<'_>, rig: &Rig) -> Result<Vec<u32>, StreamError> {
    return_delays_us_of(bus, &rig.servo_ids())
}

/// [`return_delays_us`] for the servos `ids`, in their order.
pub fn return_delays_us_of(bus: &mut Bus<'_>, ids: &[ServoId]) -> Result<Vec<u32>, StreamError> {
    let mut out = Vec::with_capacity(ids.len());
    for &id in ids {
        let mut b = [0u8; 1];
        bus.read(
            id,
            armature_core::dynamixel::control_table::RETURN_DELAY_TIME,
            &mut b,
        )?;
        out.push(u32::from(b[0]) * 2);
    }
    Ok(out)
}

/// Time on the wire for `bytes` bytes at `baud` (ten bits a byte).
fn wire(bytes: u64, baud: u32) -> Duration {
    Duration::from_nanos(bytes * 10 * 1_000_000_000 / u64::from(baud.max(1)))
}

/// Bytes on the wire of one frame to `servos` servos: the Sync Write of goals, and, with a
/// read, its request and replies (unstuffed, as goals and positions in range always are).
pub fn frame_bytes(servos: usize, read: Option<PresentRead>) -> u64 {
    let write = 14 + 5 * servos;
    let read = read.map_or(0, |r| r.request_bytes(servos) + r.reply_bytes(servos, 4));
    (write + read) as u64
}

/// The time one frame needs on the wire: [`frame_bytes`] at ten bits a byte, and, with a
/// read, the return delays: every servo's for a Sync Read (each waits its own before it
/// answers, in turn), the first servo's for a Fast Sync Read (one reply for all). This is
/// the wire's limit on a closed loop's period.
pub fn frame_wire_time(
    servos: usize,
    baud: u32,
    read: Option<PresentRead>,
    return_delays_us: &[u32],
) -> Duration {
    let delays: u64 = match read {
        None => 0,
        Some(PresentRead::Sync) => return_delays_us.iter().map(|&d| u64::from(d)).sum(),
        Some(PresentRead::FastSync) => return_delays_us.first().map_or(0, |&d| u64::from(d)),
    };
    wire(frame_bytes(servos, read), baud) + Duration::from_micros(delays)
}

/// Checks that a frame leaves the bus the time it needs: the Sync Write of every goal, and,
/// when reads are on, the read (`read`: Sync Read or Fast Sync Read, as the bus will send
/// it), its return delays and its replies, before the next frame's Sync Write (on a
/// half-duplex bus they cannot overlap). Says, when it does not fit, what rate would.
pub fn check_wire(
    servos: usize,
    baud: u32,
    rate_hz: f64,
    read_every: u32,
    read: PresentRead,
    return_delays_us: &[u32],
) -> Result<(), StreamError> {
    let reads = (read_every > 0).then_some(read);
    let needed = frame_wire_time(servos, baud, reads, return_delays_us);
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    if needed <= period {
        return Ok(());
    }
    let most = 1.0 / needed.as_secs_f64();
    let what = match reads {
        Some(PresentRead::Sync) => format!(
            "a Sync Write to {servos} servos and a Sync Read of them (their replies after \
             return delays of {} µs in all) take {} µs on the wire at {baud} bps",
            return_delays_us.iter().sum::<u32>(),
            needed.as_micros()
        ),
        Some(PresentRead::FastSync) => format!(
            "a Sync Write to {servos} servos and a Fast Sync Read of them (one reply after a \
             return delay of {} µs) take {} µs on the wire at {baud} bps",
            return_delays_us.first().copied().unwrap_or(0),
            needed.as_micros()
        ),
        None => format!(
            "a Sync Write to {servos} servos takes {} µs on the wire at {baud} bps",
            needed.as_micros()
        ),
    };
    let fix = if read_every > 0 {
        ", or --read-every 0, or lower the servos' Return Delay Time (address 9)"
    } else {
        ""
    };
    Err(StreamError::TooFastForTheWire(format!(
        "--rate {} Hz leaves {} µs a frame, but {what}: give --rate at most {}{fix}",
        crate::rig::number(rate_hz),
        period.as_micros(),
        most.floor().max(0.1)
    )))
}

/// What the exit policy did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExitPolicyReport {
    /// In words, for the terminal.
    pub text: String,
    /// True when every servo is as the policy says (false when some could not be reached).
    pub reached_all: bool,
}

/// Applies the exit policy on every servo that still answers; says what it did.
pub fn apply_exit_policy(bus: &mut Bus<'_>, rig: &Rig, on_exit: OnExit) -> ExitPolicyReport {
    apply_exit_policy_to(bus, &rig.servo_ids(), on_exit)
}

/// [`apply_exit_policy`] on the servos `ids` (those on this bus).
pub fn apply_exit_policy_to(
    bus: &mut Bus<'_>,
    ids: &[ServoId],
    on_exit: OnExit,
) -> ExitPolicyReport {
    match on_exit {
        OnExit::Hold => ExitPolicyReport {
            text: "torque held (servos keep the last goal)".to_string(),
            reached_all: true,
        },
        OnExit::Release => {
            // Releasing is what keeps a faulty arm from fighting on, so a servo that did not
            // acknowledge is tried again (each try already retries with a quiet time), while
            // the bus may still be clearing after the fault.
            let mut pending = ids.to_vec();
            let mut failed: Vec<String> = Vec::new();
            for _ in 0..EXIT_POLICY_PASSES {
                failed.clear();
                pending.retain(|&id| match bus.set_torque(id, false) {
                    Ok(()) => false,
                    Err(e) => {
                        failed.push(crate::error_text(&e));
                        true
                    }
                });
                if pending.is_empty() {
                    break;
                }
            }
            if failed.is_empty() {
                ExitPolicyReport {
                    text: "torque released".to_string(),
                    reached_all: true,
                }
            } else {
                ExitPolicyReport {
                    text: format!(
                        "torque released where the bus answered; NOT released: {}",
                        failed.join("; ")
                    ),
                    reached_all: false,
                }
            }
        }
    }
}

/// [`apply_exit_policy`] on every bus, each for its servos (`split[b]`: map indices of
/// bus `b`'s), every bus tried whatever the others did; one report for all.
pub fn apply_exit_policy_on(
    buses: &mut [&mut Bus<'_>],
    split: &[Vec<usize>],
    rig: &Rig,
    on_exit: OnExit,
) -> ExitPolicyReport {
    let ids = rig.servo_ids();
    let reports: Vec<ExitPolicyReport> = buses
        .iter_mut()
        .zip(split)
        .map(|(bus, servos)| {
            let on_bus: Vec<ServoId> = servos.iter().filter_map(|&i| ids.get(i).copied()).collect();
            apply_exit_policy_to(&mut **bus, &on_bus, on_exit)
        })
        .collect();
    let reached_all = reports.iter().all(|r| r.reached_all);
    let text = match reports.as_slice() {
        [] => String::new(),
        [first, rest @ ..] if rest.iter().all(|r| r.text == first.text) => first.text.clone(),
        all => all
            .iter()
            .enumerate()
            .map(|(b, r)| format!("bus {}: {}", b + 1, r.text))
            .collect::<Vec<_>>()
            .join("; "),
    };
    ExitPolicyReport { text, reached_all }
}

/// How many times the exit policy goes over the servos that did not acknowledge.
pub const EXIT_POLICY_PASSES: usize = 3;

/// Number of frames a play length comes to at `rate_hz` for `clip`: the frame at time 0
/// and one per period after it, up to and including the end.
pub fn planned_frames(
    rig: &Rig,
    clip: ClipIndex,
    rate_hz: f64,
    length: PlayLength,
) -> Result<u64, StreamError> {
    let seconds = match length {
        PlayLength::Frames(n) => return Ok(n.clamp(1, MAX_FRAMES)),
        PlayLength::Seconds(s) => s,
        PlayLength::Loops(n) => {
            let d = rig
                .clips
                .clip(clip)
                .map_or(0.0, |c| f64::from(c.duration_s()));
            d * f64::from(n)
        }
    };
    let periods = (seconds * rate_hz).round();
    if !(periods.is_finite() && periods >= 0.0 && periods < MAX_FRAMES as f64) {
        return Err(StreamError::TooLong(periods));
    }
    Ok((periods as u64).max(1) + 1)
}

/// The instant of deadline `k`: `start + k / rate`.
fn deadline(start: Instant, k: u64, rate_hz: f64) -> Instant {
    // Frames are bounded by MAX_FRAMES and the rate by 0.1 Hz, so the offset fits a
    // Duration; the fallback only keeps this total.
    let offset = Duration::try_from_secs_f64(k as f64 / rate_hz).unwrap_or(Duration::MAX);
    start.checked_add(offset).unwrap_or(start)
}

/// Streams the clip: call after [`enable_torque`] with the present positions. Never
/// returns early: whatever stops the stream is in the summary, after the exit policy ran.
#[allow(clippy::too_many_arguments)]
pub fn stream(
    bus: &mut Bus<'_>,
    rig: &Rig,
    opts: &PlayOptions,
    present: &[Ticks],
    stop: &Stop,
    clock: &dyn Clock,
    log: Option<&mut CsvLog>,
    on_frame: &mut dyn FnMut(&FrameReport) -> std::io::Result<()>,
) -> Summary {
    let all: Vec<usize> = (0..rig.servo_map.len()).collect();
    stream_buses(
        &mut [bus],
        &[all],
        rig,
        opts,
        present,
        stop,
        clock,
        log,
        on_frame,
    )
}

/// [`stream`] over several buses: `buses[b]` drives the servos at map indices `split[b]`
/// (every servo on exactly one bus; `present` in map order). Frame k goes to every bus at
/// deadline k; a fault on any bus ends the stream on all, and the exit policy runs on
/// every bus before this returns.
#[allow(clippy::too_many_arguments)]
pub fn stream_buses(
    buses: &mut [&mut Bus<'_>],
    split: &[Vec<usize>],
    rig: &Rig,
    opts: &PlayOptions,
    present: &[Ticks],
    stop: &Stop,
    clock: &dyn Clock,
    log: Option<&mut CsvLog>,
    on_frame: &mut dyn FnMut(&FrameReport) -> std::io::Result<()>,
) -> Summary {
    let mut summary = Summary {
        reason: StopReason::Finished,
        frames_sent: 0,
        frames_planned: 0,
        frames_dropped: 0,
        elapsed: Duration::ZERO,
        achieved_hz: 0.0,
        late_frames: 0,
        send_times_s: Vec::new(),
        goals: GoalCounts::default(),
        reads: 0,
        missed_replies: 0,
        last_tracking_error_ticks: None,
        max_tracking_error_ticks: None,
        last_goals: Vec::new(),
        exit_policy: ExitPolicyReport {
            text: String::new(),
            reached_all: true,
        },
    };
    let result = run_frames(
        buses,
        split,
        rig,
        opts,
        present,
        (stop, clock),
        log,
        on_frame,
        &mut summary,
    );
    summary.reason = match result {
        Ok(None) => StopReason::Finished,
        Ok(Some(signal)) => StopReason::Signal(signal),
        Err(e) => StopReason::Fault(e),
    };
    summary.exit_policy = apply_exit_policy_on(buses, split, rig, opts.on_exit);
    summary
}

/// The Sync Read in flight: its readings and the frame it belongs to (map order).
struct Feedback {
    ids: Vec<ServoId>,
    readings: Vec<Reading>,
    goals: Vec<Ticks>,
    missed_in_a_row: Vec<u32>,
}

/// What a read's readings say beyond the positions: a servo that reported a hardware error.
struct Alert {
    /// The servo's map index.
    servo: usize,
    field: armature_core::dynamixel::ErrorField,
}

impl Feedback {
    fn id(&self, i: usize) -> ServoId {
        self.ids.get(i).copied().unwrap_or(ServoId::BROADCAST)
    }

    /// Accounts for a read whose readings are all in: tracking error, misses in a row. A
    /// hardware error comes back as an [`Alert`] for the caller, who knows the servo's bus.
    fn settle(&mut self, max: u32, summary: &mut Summary) -> Result<Option<Alert>, StreamError> {
        let mut err: Option<u32> = None;
        let mut failing = Vec::new();
        for (i, (r, goal)) in self.readings.iter().zip(&self.goals).enumerate() {
            let Some(count) = self.missed_in_a_row.get_mut(i) else {
                continue;
            };
            match *r {
                Reading::Position(t) => {
                    *count = 0;
                    err = err.max(Some(goal.distance(t)));
                }
                Reading::Missed(ReadFault::Status(field)) if field.alert() => {
                    // A hardware error shuts the servo down: say which one and stop now.
                    return Ok(Some(Alert { servo: i, field }));
                }
                Reading::Missed(fault) => {
                    *count = count.saturating_add(1);
                    summary.missed_replies = summary.missed_replies.saturating_add(1);
                    if *count >= max {
                        failing.push((i, fault));
                    }
                }
                Reading::Pending => {}
            }
        }
        if err.is_some() {
            summary.last_tracking_error_ticks = err;
            summary.max_tracking_error_ticks = summary.max_tracking_error_ticks.max(err);
        }
        if !failing.is_empty() {
            return Err(StreamError::ReadsMissed {
                servos: failing.into_iter().map(|(i, f)| (self.id(i), f)).collect(),
                reads: max,
            });
        }
        Ok(None)
    }
}

/// One bus's share of each frame: its servos (map indices and IDs), their goals and their
/// readings, gathered from and scattered back to the rig's map order.
struct Lane {
    servos: Vec<usize>,
    ids: Vec<ServoId>,
    goals: Vec<Ticks>,
    readings: Vec<Reading>,
}

impl Lane {
    fn new(servos: &[usize], ids: &[ServoId]) -> Lane {
        let servos: Vec<usize> = servos.iter().copied().filter(|&i| i < ids.len()).collect();
        Lane {
            ids: servos.iter().filter_map(|&i| ids.get(i).copied()).collect(),
            goals: Vec::with_capacity(servos.len()),
            readings: vec![Reading::Pending; servos.len()],
            servos,
        }
    }

    fn gather(&mut self, goals: &[Ticks]) {
        self.goals.clear();
        self.goals.extend(
            self.servos
                .iter()
                .map(|&i| goals.get(i).copied().unwrap_or_default()),
        );
    }

    fn scatter(&self, readings: &mut [Reading]) {
        for (&i, r) in self.servos.iter().zip(&self.readings) {
            if let Some(slot) = readings.get_mut(i) {
                *slot = *r;
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_frames(
    buses: &mut [&mut Bus<'_>],
    split: &[Vec<usize>],
    rig: &Rig,
    opts: &PlayOptions,
    present: &[Ticks],
    (stop, clock): (&Stop, &dyn Clock),
    mut log: Option<&mut CsvLog>,
    on_frame: &mut dyn FnMut(&FrameReport) -> std::io::Result<()>,
    summary: &mut Summary,
) -> Result<Option<Signal>, StreamError> {
    let frames = planned_frames(rig, opts.clip, opts.rate_hz, opts.length)?;
    summary.frames_planned = frames;
    let playback = rig.playback();
    let mut player = HostPlayer::new(&playback, opts.clip, opts.interpolation)?;
    player.start(&playback, present)?;
    // A clip's layer (its rig file's `layer`) is blended in by core's player, before the
    // goal stage: the limits and the step limit hold for the layered pose.
    let mut layer = rig
        .layer(opts.clip)
        .map(|spec| HostLayer::new(&rig.pool, &rig.clips, spec))
        .transpose()
        .map_err(PlaybackError::from)?;
    let ids = rig.servo_ids();
    let mut lanes: Vec<Lane> = split.iter().map(|s| Lane::new(s, &ids)).collect();
    let rate = opts.rate_hz;
    let period_s = (1.0 / rate) as f32;
    let period = Duration::from_secs_f64(1.0 / rate);
    // Replies are collected until this long before the next deadline: room to make the next
    // frame (a few µs even for the humanoid) before it is due. Every µs of it is taken from
    // the replies, which at a rate near the wire's limit arrive just before the deadline, so
    // it is kept small: a wake-up from the reply wait that comes a little late sends the
    // frame a little late, far inside the half period that makes a frame late.
    let guard = (period / 20).min(Duration::from_micros(50));
    let max_missed = opts.max_missed_reads.max(1);
    let mut feedback = Feedback {
        readings: vec![Reading::Pending; ids.len()],
        goals: Vec::new(),
        missed_in_a_row: vec![0; ids.len()],
        ids: ids.clone(),
    };
    summary.send_times_s.reserve(frames.min(1 << 20) as usize);
    let start = clock.now();
    let mut k: u64 = 0;
    let mut stepped_to: u64 = 0;
    loop {
        if let Some(signal) = stop.signal() {
            return Ok(Some(signal));
        }
        let dt = (k - stepped_to) as f32 * period_s;
        stepped_to = k;
        match layer.as_mut() {
            Some(layer) => player.step_layered(&playback, dt, layer)?,
            None => player.step(&playback, dt)?,
        };
        let due = deadline(start, k, rate);
        if let Some(signal) = clock.sleep_until(due, stop) {
            return Ok(Some(signal));
        }
        let sent_at = clock.now();
        if sent_at.saturating_duration_since(due) > period / 2 {
            summary.late_frames += 1;
        }
        let read_now = opts.read_every > 0 && summary.frames_sent % u64::from(opts.read_every) == 0;
        // Every bus gets its frame before any bus is waited on: the wires run in parallel.
        for (lane, bus) in lanes.iter_mut().zip(buses.iter_mut()) {
            lane.gather(player.goals());
            if read_now {
                bus.write_goals_and_request(&lane.ids, &lane.goals)?;
                lane.readings.iter_mut().for_each(|r| *r = Reading::Pending);
            } else {
                bus.write_goals(&lane.ids, &lane.goals)?;
            }
        }
        summary.frames_sent += 1;
        summary.goals = player.stage().counts();
        let elapsed = sent_at.duration_since(start);
        summary.send_times_s.push(elapsed.as_secs_f64());
        summary.elapsed = elapsed;
        summary.last_goals.clear();
        summary.last_goals.extend_from_slice(player.goals());
        let time_s = k as f64 / rate;
        if read_now {
            summary.reads += 1;
            feedback.goals.clear();
            feedback.goals.extend_from_slice(player.goals());
        }

        // The next deadline: the next one, or, when the loop has fallen behind, the latest
        // one already passed (the final frame is always sent).
        let last = k + 1 >= frames;
        let mut next = k + 1;
        if !last {
            let behind = (clock.now().saturating_duration_since(start).as_secs_f64() * rate) as u64;
            if behind > next {
                let to = behind.min(frames - 1);
                summary.frames_dropped += to - next;
                next = to;
            }
        }

        // Collect replies until just before the next deadline (for the reply timeout after
        // the last frame, and when free running), then close the read: on a half-duplex bus
        // a reply still coming would meet the next Sync Write. Every bus is given until the
        // same instant; while one is waited on, the others' replies wait in their ports.
        let mut logged_present = false;
        if read_now {
            let until = if last {
                clock.now() + Duration::from_millis(100)
            } else {
                deadline(start, next, rate)
                    .checked_sub(guard)
                    .unwrap_or(start)
            };
            for (lane, bus) in lanes.iter_mut().zip(buses.iter_mut()) {
                let wait = until.saturating_duration_since(clock.now());
                let micros = Micros(u32::try_from(wait.as_micros()).unwrap_or(u32::MAX));
                if !bus.poll_present(&mut lane.readings, micros)? {
                    bus.close_present(&mut lane.readings)?;
                }
                lane.scatter(&mut feedback.readings);
            }
            if let Some(log) = log.as_deref_mut() {
                let present: Option<Vec<Ticks>> =
                    feedback.readings.iter().map(|r| r.position()).collect();
                log.row(k, time_s, player.goals(), present.as_deref())?;
                logged_present = true;
            }
            if let Some(alert) = feedback.settle(max_missed, summary)? {
                let id = feedback.id(alert.servo);
                let bus = lanes
                    .iter()
                    .position(|l| l.servos.contains(&alert.servo))
                    .and_then(|b| buses.get_mut(b));
                let hardware = bus.and_then(|bus| bus.hardware_error(id).ok());
                return Err(StreamError::Bus(BusError::Status {
                    id,
                    error: alert.field.error(),
                    alert: true,
                    hardware,
                }));
            }
        }
        if !logged_present {
            if let Some(log) = log.as_deref_mut() {
                log.row(k, time_s, player.goals(), None)?;
            }
        }
        summary.achieved_hz = if summary.frames_sent > 1 && elapsed > Duration::ZERO {
            (summary.frames_sent - 1) as f64 / elapsed.as_secs_f64()
        } else {
            0.0
        };
        on_frame(&FrameReport {
            frame: k,
            frames,
            time_s,
            achieved_hz: summary.achieved_hz,
            tracking_error_ticks: summary.last_tracking_error_ticks,
        })
        .map_err(StreamError::Output)?;
        if last {
            break;
        }
        k = next;
    }
    if let Some(log) = log {
        log.finish()?;
    }
    Ok(None)
}
