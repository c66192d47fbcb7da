//! `armature-firmware`: `armature-core` linked unchanged into a Cortex-M4F image (QEMU's
//! `mps2-an386`). A 100 Hz SysTick drives the loop; each tick plays one frame of core's
//! built-in OpenManipulator-X clip "demo" ([`playback`]: clip controller, four-phase update,
//! goal shaping with limits and step clamping) and writes the goals as one Dynamixel Sync
//! Write, encoded by core's Protocol 2.0 codec, on UART0. Every tenth tick a Sync Read of
//! Present Position follows it, and whatever UART0 receives is parsed by core's receiver
//! at the start of each tick; silence (QEMU's `-serial file:`) counts as timeouts and
//! changes nothing else. All of it goes through core's `ServoBus` trait, which
//! `armature-bus` implements over UART0 as an `embedded-io` port ([`board::Uart0`]).
//! Before the first tick, [`app::start_up`] asks the servos where they are, starts the step
//! limiter there, sets the goals of those that answered to where they stand and only then
//! switches their torque on. Start-up and the tick ([`app`]) are board-neutral; this file
//! is the QEMU measurement around them.
//!
//! After [`TICKS`] ticks it reports, over semihosting, what the host's tests and budget check
//! read: frames and bytes sent, instructions per tick (from SysTick under QEMU's `-icount`,
//! see [`Calibration`]), the stack high-water mark and the bus's counts, as one
//! `armature_fw_report::Report` (the format the host parses it with), then exits with
//! `EXIT_SUCCESS`.
//!
//! No heap, no `static mut`: the rig, its pose pool and clips are core's `static`s, the
//! playback state a `static` built by `const fn` and handed out once. `unsafe` is denied
//! here and allowed only in [`board`].
#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod app;
mod board;
mod bus;
mod playback;
mod reach;

use armature_fw_report::Report;
use bus::{Bus, Feedback};
use playback::Playback;

/// The tick rate, in hertz of emulated (or real) time.
const TICK_HZ: u32 = 100;

/// UART0's line rate: 1 Mbps, the usual rate for an X-series chain streaming at 100 Hz.
const UART_BAUD: u32 = 1_000_000;

/// Ticks to run before reporting and exiting: `ARMATURE_FW_TICKS` at build time, else 800
/// (one whole 7 s round of clip "demo" and a second of the next; the host's default too).
pub const TICKS: u32 = match option_env!("ARMATURE_FW_TICKS") {
    Some(s) => parse_u32(s),
    None => 800,
};

/// `ARMATURE_FW_REACH=1` at build time: time [`reach::TARGETS`] reach solves at start-up and
/// report them. Off by default, so the default image links no solver (its flash budget
/// has no room for one).
pub const REACH: bool = match option_env!("ARMATURE_FW_REACH") {
    // Byte-wise: `str` cannot be compared in a constant.
    Some(s) => matches!(s.as_bytes(), b"1"),
    None => false,
};

/// Parses a decimal `u32` at compile time; a bad value fails the build.
const fn parse_u32(s: &str) -> u32 {
    let b = s.as_bytes();
    assert!(!b.is_empty(), "ARMATURE_FW_TICKS is empty");
    let mut v: u32 = 0;
    let mut i = 0;
    while i < b.len() {
        assert!(
            b[i].is_ascii_digit(),
            "ARMATURE_FW_TICKS must be a decimal number"
        );
        v = match v.checked_mul(10) {
            Some(x) => match x.checked_add((b[i] - b'0') as u32) {
                Some(y) => y,
                None => panic!("ARMATURE_FW_TICKS is too large"),
            },
            None => panic!("ARMATURE_FW_TICKS is too large"),
        };
        i += 1;
    }
    v
}

/// All the animation data that changes: clip controller, hierarchy state, goal shaper, in
/// `.data` (not the stack).
static PLAYBACK: board::TakeOnce<Playback> = board::TakeOnce::new(Playback::new());

/// The bus: UART0 behind core's `ServoBus` (`armature-bus`), with its receiver, frame
/// buffer, open read and counts.
static BUS: board::TakeOnce<Bus<board::Uart0, board::SysClock>> =
    board::TakeOnce::new(Bus::new(board::Uart0::new(), board::SysClock));

/// The reach image's two hierarchy states (targets are made in one, solves start from the
/// other), in `.data` rather than on the stack. The default image never takes them, so the
/// linker drops them.
static REACH_SCRATCH: board::TakeOnce<reach::ArmState> = board::TakeOnce::new(reach::arm_state());
static REACH_START: board::TakeOnce<reach::ArmState> = board::TakeOnce::new(reach::arm_state());

/// How many instructions one SysTick count stands for, measured rather than assumed.
///
/// Under `qemu -icount shift=0` every instruction advances emulated time by exactly 1 ns and
/// SysTick (clocked from the 25 MHz core clock) counts once per 40 ns, so a SysTick interval
/// measures instructions to within 40. Calibration times a loop of known length
/// (`asm::delay`: 2 instructions per iteration), so a run without `-icount` or on another
/// clock shows up as a ratio other than 40 instead of silently wrong figures.
struct Calibration {
    /// Instructions in the calibration loop.
    insns: u32,
    /// SysTick counts it took.
    counts: u32,
    /// SysTick counts between two back-to-back readings (the measurement's own cost).
    overhead_counts: u32,
}

impl Calibration {
    /// `asm::delay(n)` runs n + 1 iterations of `subs; bne`.
    const LOOP_ITERATIONS: u32 = 100_000;

    fn measure(syst: &mut cortex_m::peripheral::SYST) -> Calibration {
        board::systick_free_run(syst);
        let a = board::systick_now();
        let b = board::systick_now();
        cortex_m::asm::delay(Self::LOOP_ITERATIONS - 1);
        let c = board::systick_now();
        Calibration {
            insns: 2 * Self::LOOP_ITERATIONS,
            counts: board::systick_elapsed(b, c),
            overhead_counts: board::systick_elapsed(a, b),
        }
    }

    /// Instructions for `counts` SysTick counts.
    fn insns(&self, counts: u32) -> u64 {
        if self.counts == 0 {
            return 0;
        }
        u64::from(counts) * u64::from(self.insns) / u64::from(self.counts)
    }
}

/// Per-tick costs, in SysTick counts.
#[derive(Default)]
struct CostStats {
    min: u32,
    max: u32,
    sum: u64,
    n: u32,
}

impl CostStats {
    fn record(&mut self, counts: u32) {
        if self.n == 0 || counts < self.min {
            self.min = counts;
        }
        self.max = self.max.max(counts);
        self.sum += u64::from(counts);
        self.n += 1;
    }

    fn mean(&self) -> u32 {
        if self.n == 0 {
            0
        } else {
            (self.sum / u64::from(self.n)) as u32
        }
    }
}

/// Ends the run on a start-up or tick error: the firmware's own frames always fit, and the
/// compile-time rig always plays.
fn on_error<T>(r: Result<T, impl Into<app::TickError>>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => board::fail(&e.into()),
    }
}

/// The board's SysTick as the application's tick.
struct SysTicker;

impl app::Ticker for SysTicker {
    fn wait_for_tick(&mut self, last: u32) -> u32 {
        board::wait_for_tick(last)
    }

    fn ticks(&mut self) -> u32 {
        board::ticks()
    }
}

/// The timed reach solves: instructions per solve for a position alone and with a pitch,
/// and the largest distance any left, micrometres.
#[derive(Default)]
struct ReachStats {
    position: CostStats,
    pitch: CostStats,
    miss_max_um: u32,
}

/// Times the reach solves, while SysTick runs free (before the tick starts): each solve
/// alone, between two readings, less the readings' own cost. Not inlined, so that its frame
/// (the solver, the targets) is on the stack only while it runs.
#[inline(never)]
fn time_reach(calibration: &Calibration) -> ReachStats {
    let (Some(scratch), Some(start)) = (REACH_SCRATCH.take(), REACH_START.take()) else {
        board::fail(&"reach: states taken twice")
    };
    let (Ok(mut targets), Ok(solver)) = (reach::Targets::new(scratch), reach::Solver::new(start))
    else {
        board::fail(&"reach: the arm's chain was refused")
    };
    let mut stats = ReachStats::default();
    let miss_um = |m: f32| (m * 1.0e6) as u32;
    for _ in 0..reach::TARGETS {
        let Ok((position, pitched)) = targets.next_target() else {
            board::fail(&"reach: a target could not be made")
        };
        for (target, into) in [(position, &mut stats.position), (pitched, &mut stats.pitch)] {
            let a = board::systick_now();
            let miss = solver.solve(&target);
            let b = board::systick_now();
            into.record(board::systick_elapsed(a, b).saturating_sub(calibration.overhead_counts));
            stats.miss_max_um = stats.miss_max_um.max(miss_um(miss));
        }
    }
    stats
}

/// The application: set up, run [`TICKS`] ticks, report, exit.
fn run() -> ! {
    let Some(playback) = PLAYBACK.take() else {
        board::fail(&"playback state taken twice")
    };
    let Some(bus) = BUS.take() else {
        board::fail(&"bus state taken twice")
    };
    let Some(mut syst) = board::take_systick() else {
        board::fail(&"core peripherals taken twice")
    };
    board::uart0_init(UART_BAUD);
    let calibration = Calibration::measure(&mut syst);
    // SysTick still runs free here: a solve may take longer than a tick period.
    let reach_stats = if REACH {
        time_reach(&calibration)
    } else {
        ReachStats::default()
    };
    board::systick_start(&mut syst, TICK_HZ);

    let mut feedback = Feedback::new();
    let (mut seen, startup) = on_error(app::start_up(bus, &mut SysTicker, &mut feedback, playback));

    let mut compute = CostStats::default();
    let mut total = CostStats::default();
    let mut overruns: u32 = 0;
    for tick in 0..TICKS {
        let now = board::wait_for_tick(seen);
        // More than one SysTick since the last wake means a tick's work overran its period.
        overruns += now.wrapping_sub(seen).saturating_sub(1);
        seen = now;

        let t0 = board::systick_now();
        let w0 = bus.port().tx_counts();
        on_error(app::tick(bus, &mut feedback, playback, tick));
        let t1 = board::systick_now();
        // The UART writes are timed apart, so the compute figure is the tick without them.
        let writing = bus.port().tx_counts().wrapping_sub(w0);
        if board::ticks() != seen {
            // The work crossed into the next period: the readings wrapped more than once.
            overruns += 1;
        }
        let elapsed = board::systick_elapsed(t0, t1);
        compute.record(elapsed.saturating_sub(writing));
        total.record(elapsed);
    }
    // Scanned before the report, so the figure is the animation loop's own depth.
    let stack = board::stack_usage();

    let c = &calibration;
    // Whether the shaper ever clamped a goal to a limit, cut a step, or held on NaN.
    let flags = playback.flags();
    let b = bus.stats();
    let report = Report {
        tick_hz: TICK_HZ,
        ticks: TICKS,
        frames: compute.n,
        uart_bytes: bus.port().tx_bytes(),
        uart_tx_full_polls: bus.port().tx_full_polls(),
        overruns,
        calib_insns: c.insns,
        calib_counts: c.counts,
        calib_overhead_counts: c.overhead_counts,
        tick_compute_insns_min: c.insns(compute.min),
        tick_compute_insns_mean: c.insns(compute.mean()),
        tick_compute_insns_max: c.insns(compute.max),
        tick_total_insns_min: c.insns(total.min),
        tick_total_insns_mean: c.insns(total.mean()),
        tick_total_insns_max: c.insns(total.max),
        stack_used_bytes: stack.used,
        stack_size_bytes: stack.size,
        goals_limited: flags.limited,
        goals_slewed: flags.slewed,
        goals_held: flags.held,
        sync_reads: b.sync_reads,
        reads_complete: b.reads_complete,
        reply_timeouts: b.reply_timeouts,
        replies_missing: b.replies_missing,
        reads_pending: bus.read_pending(),
        status_replies: b.status_replies,
        status_errors: b.status_errors,
        tracking_error_max_ticks: feedback.tracking_error_max(),
        reply_latency_max_us: b.reply_latency_max_us,
        rx_bytes: b.rx_bytes,
        rx_dropped: board::uart0_rx_dropped(),
        rx_frame_errors: b.rx_frame_errors,
        rx_unexpected: b.rx_unexpected,
        // In `rig::SERVOS` order; an array of another length than the report's fails the build.
        present_position_ticks: feedback.present().map(|p| p.map(|t| t.0)),
        startup_positions_known: startup.known,
        startup_torque_on: startup.torque_on,
        reach_solves: reach_stats.position.n + reach_stats.pitch.n,
        reach_insns_mean: c.insns(reach_stats.position.mean()),
        reach_insns_max: c.insns(reach_stats.position.max),
        reach_pitch_insns_mean: c.insns(reach_stats.pitch.mean()),
        reach_pitch_insns_max: c.insns(reach_stats.pitch.max),
        reach_miss_max_um: reach_stats.miss_max_um,
    };
    cortex_m_semihosting::hprintln!("{}", report);
    board::exit_success()
}
