//! The QEMU process: the command line for QEMU's `mps2-an386` or, for the Cortex-M0
//! example, its `microbit` ([`Machine`]; semihosting on stdout, instruction-counted
//! emulated time), where UART0 goes ([`Serial`]: a capture file or a
//! terminal device such as the virtual servo bus's pty), how emulated time passes
//! ([`EmulatedClock`]), and [`run_firmware`], which boots an ELF, waits for its semihosting
//! exit or kills it at a timeout, and returns what it printed and sent.

use crate::toolchain::find_toolchain;
use crate::Error;
use armature_fw_report::Report;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// Where UART0's bytes go.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Serial {
    /// To the runner, which returns them in [`RunOutput::uart`]. QEMU writes them to a
    /// temporary file (`-serial file:...`): a file takes every byte at once, so UART0 never
    /// reports "TX full" and the firmware's per-tick timings are the same on every run. (A
    /// socket or pty with a lagging reader pushes back into the emulated UART, and the
    /// firmware's polling then varies with the host's scheduling; that was measured here,
    /// up to 7x the worst tick.)
    Capture,
    /// To an existing terminal device, e.g. the slave side of the pseudo-terminal that the
    /// virtual servo bus serves (`-serial /dev/pts/N`; QEMU puts it in raw mode). Two-way;
    /// [`RunOutput::uart`] stays empty, the device's owner sees the bytes.
    Tty(PathBuf),
}

/// How emulated time passes while the firmware idles (in `wfi`, between ticks). Either way
/// every instruction is exactly 1 ns (`-icount shift=0`), so the firmware's per-tick
/// instruction figures mean the same.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EmulatedClock {
    /// `sleep=off`: idle time is skipped at once, so 8 s of ticks take about a second and
    /// every run is the same. For capture and budgets; a peer answering in real time would
    /// see the firmware's reply timeouts (emulated milliseconds) pass in microseconds.
    #[default]
    Fast,
    /// `sleep=on`: idle time passes at wall-clock pace, so the firmware's timeouts are real
    /// durations to a peer on the line (the virtual servo bus). A run takes its emulated time.
    RealTime,
}

impl EmulatedClock {
    /// The `-icount` argument.
    pub fn icount_arg(self) -> &'static str {
        match self {
            EmulatedClock::Fast => "shift=0,sleep=off",
            EmulatedClock::RealTime => "shift=0,sleep=on",
        }
    }
}

/// The board QEMU emulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Machine {
    /// `mps2-an386`, a Cortex-M4F: the firmware (`firmware-sim/firmware`).
    #[default]
    Mps2An386,
    /// `microbit`, an nRF51822 (Cortex-M0): the Cortex-M0 example
    /// (`firmware-sim/firmware-m0`).
    Microbit,
}

impl Machine {
    /// The `-machine` (and `-cpu`) arguments.
    pub fn args(self) -> &'static [&'static str] {
        match self {
            Machine::Mps2An386 => &["-machine", "mps2-an386", "-cpu", "cortex-m4"],
            // The nRF51's Cortex-M0 is the machine's only CPU; `-cpu` is left to it.
            Machine::Microbit => &["-machine", "microbit"],
        }
    }
}

/// How to run the firmware.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunOptions {
    /// The board.
    pub machine: Machine,
    /// UART0's endpoint.
    pub serial: Serial,
    /// How emulated time passes while the firmware idles.
    pub clock: EmulatedClock,
    /// Wall-clock limit before QEMU is killed. Emulated time is decoupled from it: a
    /// default 800-tick run (8 s emulated) takes about a second.
    pub timeout: Duration,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            machine: Machine::Mps2An386,
            serial: Serial::Capture,
            clock: EmulatedClock::Fast,
            timeout: Duration::from_secs(60),
        }
    }
}

impl RunOptions {
    /// UART0 on the terminal device `tty` (e.g. the virtual servo bus's pseudo-terminal),
    /// on [`EmulatedClock::RealTime`] so the servos there have real time to answer.
    pub fn attached(tty: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            serial: Serial::Tty(tty.into()),
            clock: EmulatedClock::RealTime,
            ..RunOptions::default()
        }
    }
}

/// What a run produced.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunOutput {
    /// QEMU's exit code: 0 after the firmware's `EXIT_SUCCESS`, 1 after `EXIT_FAILURE`.
    pub exit_code: Option<i32>,
    /// What the firmware printed over semihosting (QEMU's stdout).
    pub semihosting: String,
    /// QEMU's own error output.
    pub stderr: String,
    /// Every byte written on UART0, in order ([`Serial::Capture`] only).
    pub uart: Vec<u8>,
}

impl RunOutput {
    /// True when the firmware exited with `EXIT_SUCCESS`.
    pub fn success(&self) -> bool {
        self.exit_code == Some(0)
    }

    /// The firmware's closing report, read with the format the firmware writes it in. A run
    /// that failed before it reported shows here as a header error quoting the firmware's
    /// `armature-firmware: error: ...` line.
    pub fn report(&self) -> Result<Report, Error> {
        Report::parse(&self.semihosting).map_err(|e| Error::Report(e.to_string()))
    }
}

/// The QEMU command line for `elf` with UART0 on the chardev `serial` describes (`-serial`
/// argument): the board, semihosting on stdout, instruction-counted emulated time.
///
/// `-icount shift=0` makes every instruction advance emulated time by exactly 1 ns, which is
/// what turns SysTick readings into instruction counts; `clock` says whether `wfi` idle time
/// is jumped over at once ([`EmulatedClock::Fast`]) or waited out in real time.
pub fn qemu_command(
    qemu: &Path,
    elf: &Path,
    machine: Machine,
    serial_args: &[String],
    clock: EmulatedClock,
) -> Command {
    let mut cmd = Command::new(qemu);
    cmd.args(machine.args())
        .args([
            "-nographic",
            "-monitor",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-icount",
            clock.icount_arg(),
        ])
        .args(serial_args)
        .arg("-kernel")
        .arg(elf);
    cmd
}

fn read_all_in_thread<R: Read + Send + 'static>(mut r: R) -> JoinHandle<Vec<u8>> {
    thread::spawn(move || {
        let mut buf = Vec::new();
        let _ = r.read_to_end(&mut buf);
        buf
    })
}

/// A capture file path unique to this process and call.
fn capture_path() -> PathBuf {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("armature-uart0-{}-{n}.bin", std::process::id()))
}

fn wait_with_timeout(child: &mut Child, timeout: Duration) -> io::Result<Option<ExitStatus>> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(Some(status));
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Ok(None);
        }
        thread::sleep(Duration::from_millis(10));
    }
}

/// Boots `elf` under QEMU and waits for it to exit (or kills it after the timeout).
pub fn run_firmware(elf: &Path, options: &RunOptions) -> Result<RunOutput, Error> {
    let tools = find_toolchain()?;
    let (serial_args, capture) = match &options.serial {
        Serial::Capture => {
            let path = capture_path();
            let arg = format!("file:{}", path.display());
            (vec!["-serial".to_string(), arg], Some(path))
        }
        Serial::Tty(device) => (
            vec!["-serial".to_string(), device.display().to_string()],
            None,
        ),
    };
    let mut child = qemu_command(
        &tools.qemu,
        elf,
        options.machine,
        &serial_args,
        options.clock,
    )
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .map_err(|e| Error::io(format!("starting {}", tools.qemu.display()), e))?;
    let stdout = child.stdout.take().map(read_all_in_thread);
    let stderr = child.stderr.take().map(read_all_in_thread);
    let status = wait_with_timeout(&mut child, options.timeout);
    let text = |h: Option<JoinHandle<Vec<u8>>>| {
        h.and_then(|h| h.join().ok())
            .map(|b| String::from_utf8_lossy(&b).into_owned())
            .unwrap_or_default()
    };
    let semihosting = text(stdout);
    let stderr = text(stderr);
    let uart = match &capture {
        Some(path) => {
            let bytes = std::fs::read(path);
            let _ = std::fs::remove_file(path);
            // No file means QEMU never opened it (it failed first); its stderr says why.
            bytes.unwrap_or_default()
        }
        None => Vec::new(),
    };
    match status.map_err(|e| Error::io("waiting for QEMU", e))? {
        Some(status) => Ok(RunOutput {
            exit_code: status.code(),
            semihosting,
            stderr,
            uart,
        }),
        None => Err(Error::Timeout {
            after: options.timeout,
            semihosting,
            stderr,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clocks() {
        assert_eq!(EmulatedClock::default(), EmulatedClock::Fast);
        assert_eq!(EmulatedClock::Fast.icount_arg(), "shift=0,sleep=off");
        let a = RunOptions::attached("/dev/pts/7");
        assert_eq!(a.serial, Serial::Tty(PathBuf::from("/dev/pts/7")));
        assert_eq!(a.clock, EmulatedClock::RealTime);
    }

    #[test]
    fn a_failed_run_is_a_report_error_quoting_the_firmware() {
        let out = RunOutput {
            exit_code: Some(1),
            semihosting: "armature-firmware: error: encode: buffer too small\n".into(),
            stderr: String::new(),
            uart: Vec::new(),
        };
        let err = out.report().unwrap_err();
        assert!(matches!(err, Error::Report(_)), "{err:?}");
        assert!(err.to_string().contains("error: encode"), "{err}");
    }
}
