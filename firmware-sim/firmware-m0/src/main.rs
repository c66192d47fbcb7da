//! `armature-firmware-m0`: the Cortex-M4F image's application on a Cortex-M0
//! (`thumbv6m-none-eabi`: no FPU, no compare-and-swap; an RP2040's cores are M0+), as an
//! example for firmware authors. Core's player on the built-in OpenManipulator-X rig plays
//! clip "demo" at 100 Hz and streams its goals through `armature-bus` over an
//! `embedded-io` UART; start-up asks where the servos stand, holds them there and only
//! then switches their torque on. Start-up and the tick are the M4F image's own
//! (`../firmware/src/app.rs`, `bus/`, `playback.rs`, included here unchanged), so both
//! images and the host tests run one application.
//!
//! This file is board-neutral: statics, start-up, the loop and the measurements. What a
//! port changes is `board.rs` (the UART and its pins, here QEMU's micro:bit); `arch.rs` is
//! what every Cortex-M0 shares (SysTick, sleeping, the exits). After [`TICKS`] ticks it
//! prints the same report as the M4F image over semihosting and exits, so the host-side
//! runner reads both alike (`cargo run -p armature-fw-runner --example firmware_m0`).
#![no_std]
#![no_main]
#![deny(unsafe_code)]

#[path = "../../firmware/src/app.rs"]
mod app;
mod arch;
mod board;
#[path = "../../firmware/src/bus/mod.rs"]
mod bus;
#[path = "../../firmware/src/playback.rs"]
mod playback;

use armature_fw_report::Report;
use bus::{Bus, Feedback};
use playback::Playback;

/// The tick rate.
const TICK_HZ: u32 = 100;

/// Ticks before the report: `ARMATURE_FW_TICKS` at build time, else 800, as the M4F image.
pub const TICKS: u32 = match option_env!("ARMATURE_FW_TICKS") {
    Some(s) => parse_u32(s),
    None => 800,
};

/// A decimal `u32` at compile time; a bad value fails the build.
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

/// The animation state, in `.data`.
static PLAYBACK: arch::TakeOnce<Playback> = arch::TakeOnce::new(Playback::new());

/// The bus on the board's UART.
static BUS: arch::TakeOnce<Bus<board::Uart, arch::SysClock>> =
    arch::TakeOnce::new(Bus::new(board::Uart::new(), arch::SysClock));

/// Instructions per SysTick count, measured: under `qemu -icount shift=0` each instruction
/// is 1 ns, so timing a loop of known length gives the ratio (62.5 at a 16 MHz SysTick),
/// and a run without `-icount` shows up as another ratio instead of wrong figures.
struct Calibration {
    insns: u32,
    counts: u32,
    overhead_counts: u32,
}

impl Calibration {
    /// `asm::delay` iterations, as the M4F image (2 instructions each).
    const LOOP_ITERATIONS: u32 = 100_000;

    fn measure(syst: &mut cortex_m::peripheral::SYST) -> Calibration {
        arch::systick_free_run(syst);
        let a = arch::systick_now();
        let b = arch::systick_now();
        cortex_m::asm::delay(Self::LOOP_ITERATIONS - 1);
        let c = arch::systick_now();
        Calibration {
            insns: 2 * Self::LOOP_ITERATIONS,
            counts: arch::systick_elapsed(b, c),
            overhead_counts: arch::systick_elapsed(a, b),
        }
    }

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

/// SysTick as the application's tick.
struct SysTicker;

impl app::Ticker for SysTicker {
    fn wait_for_tick(&mut self, last: u32) -> u32 {
        arch::wait_for_tick(last)
    }

    fn ticks(&mut self) -> u32 {
        arch::ticks()
    }
}

fn on_error<T>(r: Result<T, impl Into<app::TickError>>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => arch::fail(&e.into()),
    }
}

/// Set up, run [`TICKS`] ticks, report, exit.
fn run() -> ! {
    let (Some(playback), Some(bus), Some(mut syst)) =
        (PLAYBACK.take(), BUS.take(), arch::take_systick())
    else {
        arch::fail(&"state taken twice")
    };
    board::uart_init();
    let calibration = Calibration::measure(&mut syst);
    arch::systick_start(&mut syst, TICK_HZ);

    let mut feedback = Feedback::new();
    let (mut seen, startup) = on_error(app::start_up(bus, &mut SysTicker, &mut feedback, playback));

    let mut compute = CostStats::default();
    let mut total = CostStats::default();
    let mut overruns: u32 = 0;
    for tick in 0..TICKS {
        let now = arch::wait_for_tick(seen);
        overruns += now.wrapping_sub(seen).saturating_sub(1);
        seen = now;
        let t0 = arch::systick_now();
        let w0 = bus.port().tx_counts();
        on_error(app::tick(bus, &mut feedback, playback, tick));
        let t1 = arch::systick_now();
        let writing = bus.port().tx_counts().wrapping_sub(w0);
        if arch::ticks() != seen {
            overruns += 1;
        }
        let elapsed = arch::systick_elapsed(t0, t1);
        compute.record(elapsed.saturating_sub(writing));
        total.record(elapsed);
    }
    let stack = arch::stack_usage();

    let c = &calibration;
    let flags = playback.flags();
    let b = bus.stats();
    let report = Report {
        tick_hz: TICK_HZ,
        ticks: TICKS,
        frames: compute.n,
        uart_bytes: bus.port().tx_bytes(),
        uart_tx_full_polls: bus.port().tx_busy_polls(),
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
        rx_dropped: board::uart_rx_dropped(),
        rx_frame_errors: b.rx_frame_errors,
        rx_unexpected: b.rx_unexpected,
        present_position_ticks: feedback.present().map(|p| p.map(|t| t.0)),
        startup_positions_known: startup.known,
        startup_torque_on: startup.torque_on,
        // This image times no reach solves (see ../firmware/README.md).
        reach_solves: 0,
        reach_insns_mean: 0,
        reach_insns_max: 0,
        reach_pitch_insns_mean: 0,
        reach_pitch_insns_max: 0,
        reach_miss_max_um: 0,
    };
    cortex_m_semihosting::hprintln!("{}", report);
    arch::exit_success()
}
