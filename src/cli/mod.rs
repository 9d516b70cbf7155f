//! Subcommands of the `landsim` binary, one module each, and the exit-code convention they
//! share: 0 all checks passed, 1 a check failed (or `detect` found the zone unsafe), 2 an
//! error — bad input or usage, an input that cannot be read, an output that cannot be
//! written. Exit 1 is only ever a verdict ([`Verdict::CheckFailed`]), never an error.

pub mod args;
pub mod bench;
pub mod companion;
pub mod dataset;
pub mod detect;
pub mod eval;
pub mod firmware;
pub mod render;
pub mod run;
pub mod serve;
pub mod suite;
pub mod sweep;

use std::process::ExitCode;

/// What a subcommand concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Everything checked passed (exit 0).
    Pass,
    /// The command ran but a check failed (exit 1).
    CheckFailed,
}

impl Verdict {
    /// Pass when `ok`, otherwise CheckFailed.
    pub fn from_ok(ok: bool) -> Self {
        if ok {
            Verdict::Pass
        } else {
            Verdict::CheckFailed
        }
    }

    /// The process exit code for this verdict.
    pub fn exit_code(self) -> ExitCode {
        match self {
            Verdict::Pass => ExitCode::from(0),
            Verdict::CheckFailed => ExitCode::from(1),
        }
    }
}

/// An error with `message`: the input was wrong (a field, a flag, a file).
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::msg(message.into())
}

/// The exit code of every error: 2. Exit 1 means "a check failed" or "unsafe", a verdict a
/// command reaches by running to its end; an error — bad input, an input file that cannot be
/// read, an output that cannot be written (before the work, or later: a full disk), or any
/// other failure — is exit 2, with a message that names the path or the field and the reason.
pub const ERROR_EXIT_CODE: u8 = 2;
