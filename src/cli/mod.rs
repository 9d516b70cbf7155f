//! Subcommands of the `landsim` binary, one module each, and the exit-code convention they
//! share: 0 all checks passed, 1 a check failed, 2 bad input or usage.

pub mod args;
pub mod bench;
pub mod dataset;
pub mod detect;
pub mod eval;
pub mod render;
pub mod run;
pub mod serve;
pub mod suite;
pub mod sweep;

use std::fmt;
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

/// Marks an error as the user's input being wrong (exit 2) rather than a failure of ours.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Wraps a message as a [`BadInput`] error.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(message.into()))
}

/// Exit code for an error: 2 when any cause in its chain is [`BadInput`], otherwise 1.
pub fn error_exit_code(error: &anyhow::Error) -> ExitCode {
    if error
        .chain()
        .any(|c| c.downcast_ref::<BadInput>().is_some())
    {
        ExitCode::from(2)
    } else {
        ExitCode::from(1)
    }
}
