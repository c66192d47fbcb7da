//! The Cortex-M0 example's figures in one command: builds `firmware-sim/firmware-m0` for
//! `thumbv6m-none-eabi` with rustup's toolchain, boots it on QEMU's `microbit` and prints
//! its flash, static RAM, stack and instructions per tick.
//!
//! ```sh
//! rustup target add thumbv6m-none-eabi
//! cargo run -p armature-fw-runner --example firmware_m0 [-- TICKS]
//! ```
//!
//! Exit status: 0 with the figures, 2 when the example could not be built or run.

use armature_fw_runner::{self as runner};
use std::process::ExitCode;

fn main() -> ExitCode {
    let ticks = match std::env::args().nth(1).map(|a| a.parse::<u32>()) {
        None => runner::DEFAULT_TICKS,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("usage: firmware_m0 [TICKS]  (TICKS a positive number)");
            return ExitCode::from(2);
        }
    };
    match runner::measure_m0(ticks) {
        Ok(figures) => {
            println!("{figures}");
            if !figures.calibrated() {
                println!("(calibration is off: the instruction figures are not instructions)");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("firmware_m0: {e}");
            ExitCode::from(2)
        }
    }
}
