//! The runner's one error type: what went wrong at each step (toolchain, build, QEMU, ELF,
//! report), with what to do about it where there is something to do.

use crate::toolchain::{install_hint, MissingTool};
use std::fmt;
use std::io;
use std::process::ExitStatus;
use std::time::Duration;

/// What went wrong, with what to do about it where there is something to do.
#[derive(Debug)]
pub enum Error {
    /// Tools the firmware needs are not installed.
    ToolchainMissing {
        /// Each missing tool and the Debian package that brings it.
        missing: Vec<MissingTool>,
    },
    /// `cargo build` of the firmware failed.
    Build {
        /// Its exit status.
        status: ExitStatus,
        /// The end of its error output.
        stderr_tail: String,
    },
    /// QEMU did not exit within the timeout (it was killed).
    Timeout {
        /// The timeout.
        after: Duration,
        /// Semihosting output up to the kill.
        semihosting: String,
        /// QEMU's error output up to the kill.
        stderr: String,
    },
    /// A file or process operation failed.
    Io {
        /// What was being done.
        context: String,
        /// The error.
        source: io::Error,
    },
    /// The ELF could not be read as a 32-bit little-endian ELF.
    Elf(String),
    /// The firmware's semihosting report is not one (a field missing, unknown or garbled,
    /// or the run failed before it reported), or its figures cannot be used.
    Report(String),
}

impl Error {
    pub(crate) fn io(context: impl Into<String>, source: io::Error) -> Error {
        Error::Io {
            context: context.into(),
            source,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::ToolchainMissing { missing } => {
                write!(f, "the firmware's toolchain is incomplete:")?;
                for m in missing {
                    write!(f, " {} (Debian package {});", m.tool, m.package)?;
                }
                write!(f, " install with: {}", install_hint())
            }
            Error::Build {
                status,
                stderr_tail,
            } => write!(f, "firmware build failed ({status}):\n{stderr_tail}"),
            Error::Timeout {
                after,
                semihosting,
                stderr,
            } => write!(
                f,
                "QEMU still running after {after:?}, killed; semihosting so far:\n{semihosting}\
                 \nQEMU stderr:\n{stderr}"
            ),
            Error::Io { context, source } => write!(f, "{context}: {source}"),
            Error::Elf(why) => write!(f, "ELF: {why}"),
            Error::Report(why) => write!(f, "firmware report: {why}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
