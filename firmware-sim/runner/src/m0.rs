//! The Cortex-M0 example (`firmware-sim/firmware-m0`, `thumbv6m-none-eabi`: RP2040-class,
//! no FPU): built with rustup's toolchain (`rustup target add thumbv6m-none-eabi`; it
//! links with rustup's own `rust-lld`, so no Debian package is needed to build it), booted
//! on QEMU's `microbit` (an nRF51822, a Cortex-M0) with UART0 captured, and measured from
//! its ELF and its report: flash, static RAM, stack and instructions per tick. These are
//! figures, not budgets: the example has none of its own, and an RP2040 has 2 MB of flash
//! and 264 KiB of RAM.

use crate::build::is_leaky_env;
use crate::elf::{elf_sizes, ElfSizes};
use crate::qemu::{run_firmware, Machine, RunOptions, RunOutput};
use crate::Error;
use armature_fw_report::Report;
use std::fmt;
use std::io;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The example's target triple.
pub const M0_TARGET: &str = "thumbv6m-none-eabi";
/// Its binary name.
pub const M0_BIN: &str = "armature-firmware-m0";
/// SysTick's clock on QEMU's micro:bit, 16 MHz: under `-icount shift=0` one count is 62.5
/// instructions, what the example's calibration should measure.
const MICROBIT_INSNS_PER_COUNT: f64 = 1.0e9 / 16.0e6;

/// The example's folder, beside the runner's in `firmware-sim/`.
pub fn firmware_m0_dir() -> PathBuf {
    let runner = Path::new(env!("CARGO_MANIFEST_DIR"));
    match runner.parent() {
        Some(sim) => sim.join("firmware-m0"),
        None => runner.join("../firmware-m0"),
    }
}

/// rustup's toolchain, with the calling cargo's variables kept out (they would point it at
/// this workspace's target folder, compiler or flags).
fn rustup_command(program: &str) -> Command {
    let mut cmd = Command::new(program);
    for (key, _) in std::env::vars_os() {
        if key.to_str().is_some_and(is_leaky_env) {
            cmd.env_remove(&key);
        }
    }
    cmd.stdin(Stdio::null());
    cmd
}

/// True when rustup's default toolchain has the target's `core`
/// (`rustup target add thumbv6m-none-eabi`).
pub fn m0_target_installed() -> bool {
    let out = rustup_command("rustc")
        .args(["--print", "target-libdir", "--target", M0_TARGET])
        .current_dir(firmware_m0_dir())
        .output();
    let Ok(out) = out else {
        return false;
    };
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    out.status.success()
        && std::fs::read_dir(&dir).is_ok_and(|entries| {
            entries
                .flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with("libcore-"))
        })
}

/// Builds the example (release) for `ticks` ticks and returns the ELF's path.
pub fn build_firmware_m0(ticks: u32) -> Result<PathBuf, Error> {
    let dir = firmware_m0_dir();
    let target = dir.join("target");
    let out = rustup_command("cargo")
        .args(["build", "--release", "--quiet"])
        .current_dir(&dir)
        .env("ARMATURE_FW_TICKS", ticks.to_string())
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .map_err(|e| Error::io("running cargo for the Cortex-M0 example", e))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let lines: Vec<&str> = stderr.lines().collect();
        let mut tail = lines[lines.len().saturating_sub(40)..].join("\n");
        if !m0_target_installed() {
            tail.push_str(
                "\n(rustup has no thumbv6m-none-eabi: rustup target add thumbv6m-none-eabi)",
            );
        }
        return Err(Error::Build {
            status: out.status,
            stderr_tail: tail,
        });
    }
    let elf = target.join(M0_TARGET).join("release").join(M0_BIN);
    if !elf.is_file() {
        return Err(Error::io(
            format!("build succeeded but {} is missing", elf.display()),
            io::Error::from(io::ErrorKind::NotFound),
        ));
    }
    Ok(elf)
}

/// The example's figures from one run.
#[derive(Clone, Debug, PartialEq)]
pub struct M0Figures {
    /// The ELF.
    pub elf: PathBuf,
    /// Its section sizes.
    pub sizes: ElfSizes,
    /// Its report.
    pub report: Report,
}

impl M0Figures {
    /// Instructions per SysTick count, as calibrated.
    pub fn insns_per_count(&self) -> f64 {
        let r = &self.report;
        if r.calib_counts == 0 {
            0.0
        } else {
            f64::from(r.calib_insns) / f64::from(r.calib_counts)
        }
    }

    /// True when the calibration measured what `-icount shift=0` and a 16 MHz SysTick
    /// give, so the instruction figures can be trusted.
    pub fn calibrated(&self) -> bool {
        (self.insns_per_count() - MICROBIT_INSNS_PER_COUNT).abs() < 0.5
    }
}

impl fmt::Display for M0Figures {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (s, r) = (&self.sizes, &self.report);
        writeln!(f, "Cortex-M0 example, {M0_TARGET} ({})", self.elf.display())?;
        writeln!(
            f,
            "  flash      {:>6} B   text {} + rodata {} + data image {}",
            s.flash(),
            s.text,
            s.rodata,
            s.data
        )?;
        writeln!(
            f,
            "  static RAM {:>6} B   data {} + bss {}",
            s.static_ram(),
            s.data,
            s.bss
        )?;
        writeln!(
            f,
            "  stack      {:>6} B   painted-stack high-water mark",
            r.stack_used_bytes
        )?;
        writeln!(
            f,
            "  per tick   {:>6} insns worst of {} ticks, mean {}; without the UART write {} worst",
            r.tick_total_insns_max, r.ticks, r.tick_total_insns_mean, r.tick_compute_insns_max
        )?;
        // An RP2040 at its default 125 MHz has 1.25 M cycles a 10 ms tick.
        writeln!(
            f,
            "  => at 125 MHz (RP2040) and one cycle per instruction the worst tick is {:.1} % of its 10 ms",
            r.tick_total_insns_max as f64 / 1.25e6 * 100.0
        )?;
        write!(
            f,
            "  method: SysTick under qemu -machine microbit -icount shift=0, {:.2} instructions per count (calibrated; {MICROBIT_INSNS_PER_COUNT} expected)",
            self.insns_per_count()
        )
    }
}

/// Boots an already built example once on QEMU's micro:bit with UART0 captured.
pub fn run_firmware_m0(elf: &Path) -> Result<RunOutput, Error> {
    run_firmware(
        elf,
        &RunOptions {
            machine: Machine::Microbit,
            ..RunOptions::default()
        },
    )
}

/// Builds the example, runs it once and reads its figures.
pub fn measure_m0(ticks: u32) -> Result<M0Figures, Error> {
    let elf = build_firmware_m0(ticks)?;
    let out = run_firmware_m0(&elf)?;
    if !out.success() {
        return Err(Error::Report(format!(
            "the Cortex-M0 example exited with {:?}:\n{}{}",
            out.exit_code, out.semihosting, out.stderr
        )));
    }
    Ok(M0Figures {
        sizes: elf_sizes(&elf)?,
        report: out.report()?,
        elf,
    })
}
