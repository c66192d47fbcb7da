//! `armature teach` and `armature record`: key poses and clips taken from the arm moved by
//! hand. The library plans and runs both; this opens what they need once the plan's checks
//! have passed (the signals, then the port), gives them the terminal, and turns their
//! errors into exit codes.

use crate::Failure;
use armature::bus::SerialBus;
use armature::clock::SystemClock;
use armature::signals::Stop;
use armature::virtual_bus::OpenError;
use std::path::Path;

/// A teach or record failure with its exit code.
fn authored(e: armature::author::AuthorError) -> Failure {
    let code = e.code();
    match e {
        armature::author::AuthorError::Input(e) | armature::author::AuthorError::Run(e) => {
            Failure::with(code, e)
        }
    }
}

/// The signals, then the port: what teach and record need once their checks have passed.
fn arm(port: &Path, baud: u32) -> Result<(Stop, SerialBus), Failure> {
    let stop = Stop::on_signals()
        .map_err(|e| Failure::run(anyhow::Error::new(e).context("cannot handle signals")))?;
    let bus = SerialBus::open(port, baud).map_err(|e| Failure::open(OpenError::Bus(e)))?;
    Ok((stop, bus))
}

fn author_io(out: &mut std::io::Stdout) -> armature::author::Io<'_> {
    use std::io::IsTerminal as _;
    armature::author::Io {
        live: out.is_terminal() && std::io::stdin().is_terminal(),
        input: armature::author::stdin_lines(),
        out,
    }
}

pub(crate) fn teach(a: armature::teach::TeachArgs) -> Result<u8, Failure> {
    let plan = armature::teach::Plan::new(a).map_err(authored)?;
    let (stop, mut bus) = arm(plan.port(), plan.baud())?;
    let mut stdout = std::io::stdout();
    plan.run(&mut bus, &stop, author_io(&mut stdout))
        .map_err(authored)
}

pub(crate) fn record(a: armature::record::RecordArgs) -> Result<u8, Failure> {
    let plan = armature::record::Plan::new(a).map_err(authored)?;
    let (stop, mut bus) = arm(plan.port(), plan.baud())?;
    let mut stdout = std::io::stdout();
    plan.run(&mut bus, &stop, &SystemClock, author_io(&mut stdout))
        .map_err(authored)
}
