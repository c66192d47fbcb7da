//! `armature-firmware-m0`: the Cortex-M4F image's application on a Cortex-M0
//! (`thumbv6m-none-eabi`: no FPU, no compare-and-swap; an RP2040's cores are M0+), as an
//! example for firmware authors. Core's player on the built-in OpenManipulator-X rig plays
//! clip "demo" at 100 Hz and streams its goals through `armature-bus` over an
//! `embedded-io` UART; start-up asks where the servos stand, holds them there and only
//! then switches their torque on. Start-up and the tick are the M4F image's own
//! (`../firmware/src/app.rs`, `bus/`, `playback.rs`, included here unchanged), so both
//! images and the host tests run one application; so are the measured loop and its report
//! (`harness.rs`) and what every Cortex-M core shares (`cortex_m_common.rs`: SysTick,
//! sleeping, the exits).
//!
//! This file is board-neutral: the statics and the set-up. What a port changes is
//! `board.rs` (the UART and its pins, here QEMU's micro:bit). After [`harness::TICKS`]
//! ticks it prints the same report as the M4F image over semihosting and exits, so the
//! host-side runner reads both alike (`cargo run -p armature-fw-runner --example
//! firmware_m0`).
#![no_std]
#![no_main]
#![deny(unsafe_code)]

#[path = "../../firmware/src/app.rs"]
mod app;
mod board;
#[path = "../../firmware/src/bus/mod.rs"]
mod bus;
#[path = "../../firmware/src/cortex_m_common.rs"]
mod cortex_m_common;
#[path = "../../firmware/src/harness.rs"]
mod harness;
#[path = "../../firmware/src/playback.rs"]
mod playback;
#[path = "../../firmware/src/uart_port.rs"]
mod uart_port;

use bus::Bus;
use cortex_m_common::{self as cm, Calibration, SysClock, TakeOnce};
use harness::ReachStats;
use playback::Playback;
use uart_port::UartPort;

/// The animation state, in `.data`.
static PLAYBACK: TakeOnce<Playback> = TakeOnce::new(Playback::new());

/// The bus on the board's UART.
static BUS: TakeOnce<Bus<UartPort, SysClock>> = TakeOnce::new(Bus::new(UartPort::new(), SysClock));

/// Set up, run [`harness::TICKS`] ticks, report, exit.
fn run() -> ! {
    let (Some(playback), Some(bus), Some(mut syst)) =
        (PLAYBACK.take(), BUS.take(), cm::take_systick())
    else {
        cm::fail(&"state taken twice")
    };
    board::uart_init();
    let calibration = Calibration::measure(&mut syst);
    // This image times no reach solves (see ../firmware/README.md): their figures are 0.
    harness::run(
        playback,
        bus,
        &mut syst,
        &calibration,
        &ReachStats::default(),
    )
}
