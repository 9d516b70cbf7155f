//! The command tracker both vehicle clients use: one command in flight at a time, its
//! COMMAND_ACK matched by command id, a timeout when none comes, and a pause before a
//! refused command is tried again while the vehicle is still getting ready (estimator
//! converging, no position fix yet, pre-arm checks failing) — as a ground-station script
//! waits for a vehicle to become armable.

use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavResult};

/// How long to wait for an acknowledgement before the command counts as lost, seconds.
pub const ACK_TIMEOUT_S: f64 = 3.0;
/// How long a command refused while the vehicle is getting ready keeps being retried,
/// seconds from when the client started asking.
pub const READY_TIMEOUT_S: f64 = 30.0;
/// Pause before retrying a refused command, seconds.
pub const RETRY_PAUSE_S: f64 = 1.0;

/// The vehicle's answer to the command in flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ack {
    /// The command answered.
    pub command: MavCmd,
    /// The vehicle's verdict.
    pub result: MavResult,
}

impl Ack {
    /// Whether the vehicle accepted the command.
    pub fn accepted(&self) -> bool {
        self.result == MavResult::MAV_RESULT_ACCEPTED
    }
}

/// One command in flight, and the pause before a retry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandTracker {
    /// The command awaiting its acknowledgement and when it went out, seconds.
    pending: Option<(MavCmd, f64)>,
    /// No command goes out before this time, seconds.
    retry_at_s: f64,
}

impl Default for CommandTracker {
    fn default() -> Self {
        CommandTracker {
            pending: None,
            retry_at_s: f64::NEG_INFINITY,
        }
    }
}

/// Whether a command refused at `now_s` is worth retrying: the client started asking at
/// `started_s`, less than [`READY_TIMEOUT_S`] ago.
pub fn still_getting_ready(started_s: f64, now_s: f64) -> bool {
    now_s - started_s < READY_TIMEOUT_S
}

impl CommandTracker {
    /// Queues `msg` on `outbox` and awaits the acknowledgement of `command` from `now_s`.
    pub fn send(&mut self, outbox: &mut Vec<MavMessage>, msg: MavMessage, now_s: f64) {
        if let MavMessage::COMMAND_LONG(c) = &msg {
            self.pending = Some((c.command, now_s));
        }
        outbox.push(msg);
    }

    /// The command awaiting its acknowledgement, if any.
    pub fn pending(&self) -> Option<MavCmd> {
        self.pending.map(|(c, _)| c)
    }

    /// Folds a received message in: the acknowledgement of the command in flight ends the
    /// wait and is returned; anything else (other commands' acknowledgements included) is
    /// ignored.
    pub fn on_message(&mut self, msg: &MavMessage) -> Option<Ack> {
        let (Some((command, _)), MavMessage::COMMAND_ACK(ack)) = (self.pending, msg) else {
            return None;
        };
        if ack.command != command {
            return None;
        }
        self.pending = None;
        Some(Ack {
            command,
            result: ack.result,
        })
    }

    /// The command in flight whose acknowledgement is overdue at `now_s` (more than
    /// [`ACK_TIMEOUT_S`]); the wait ends.
    pub fn timed_out(&mut self, now_s: f64) -> Option<MavCmd> {
        let (command, sent_s) = self.pending?;
        (now_s - sent_s > ACK_TIMEOUT_S).then(|| {
            self.pending = None;
            command
        })
    }

    /// Pauses for [`RETRY_PAUSE_S`] from `now_s` before the next command.
    pub fn retry_later(&mut self, now_s: f64) {
        self.retry_at_s = now_s + RETRY_PAUSE_S;
    }

    /// Whether the client must hold its next command at `now_s`: one is in flight, or a
    /// retry pause runs.
    pub fn busy(&self, now_s: f64) -> bool {
        self.pending.is_some() || now_s < self.retry_at_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::commands;
    use mavlink::dialects::ardupilotmega::COMMAND_ACK_DATA;
    use proptest::prelude::*;

    fn ack(command: MavCmd, result: MavResult) -> MavMessage {
        MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command,
            result,
            ..Default::default()
        })
    }

    #[test]
    fn only_the_pending_commands_ack_ends_the_wait() {
        let mut t = CommandTracker::default();
        let mut out = Vec::new();
        t.send(&mut out, commands::arm(1, true), 0.0);
        assert_eq!(out.len(), 1);
        assert!(t.busy(0.1));
        let other = ack(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            MavResult::MAV_RESULT_ACCEPTED,
        );
        assert_eq!(t.on_message(&other), None);
        let a = t
            .on_message(&ack(
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                MavResult::MAV_RESULT_DENIED,
            ))
            .expect("the arm command's ack");
        assert!(!a.accepted());
        assert!(!t.busy(0.1));
        t.retry_later(0.1);
        assert!(t.busy(1.0));
        assert!(!t.busy(1.1));
    }

    #[test]
    fn a_fire_and_forget_message_awaits_nothing() {
        let mut t = CommandTracker::default();
        let mut out = Vec::new();
        t.send(&mut out, commands::position_target(1, [0.0; 3], None), 0.0);
        assert_eq!(t.pending(), None);
        assert!(!t.busy(0.0));
    }

    proptest! {
        #[test]
        fn the_wait_times_out_exactly_after_the_ack_timeout(sent in 0.0f64..1e4, dt in 0.0f64..10.0) {
            let mut t = CommandTracker::default();
            t.send(&mut Vec::new(), commands::takeoff(1, 2.0), sent);
            let lost = t.timed_out(sent + dt);
            prop_assert_eq!(lost.is_some(), (sent + dt) - sent > ACK_TIMEOUT_S);
            prop_assert_eq!(t.pending().is_none(), lost.is_some());
        }
    }
}
