//! # scenarios — scenario format, lockstep runner, companion and reports

#![warn(missing_docs)]
