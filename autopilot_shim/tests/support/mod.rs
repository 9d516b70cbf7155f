//! Dev-only test support: a small rigid-body quad model with the plant's constants, and a
//! lockstep loop (physics 1200 Hz, autopilot 400 Hz) around the autopilot.

#![allow(dead_code)]

pub mod quad;

use ::mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, COMMAND_LONG_DATA};
use autopilot_shim::params::Params;
use autopilot_shim::{Autopilot, PilotInput};

pub use quad::{Quad, QuadConfig};

/// Physics steps per autopilot loop.
pub const SUBSTEPS: u32 = 3;
/// Physics rate.
pub const PHYSICS_HZ: f64 = 1200.0;

/// Autopilot + model in lockstep.
pub struct Rig {
    /// The vehicle model.
    pub quad: Quad,
    /// The autopilot.
    pub ap: Autopilot,
    /// Messages the autopilot sent (outgoing + replies).
    pub messages: Vec<MavMessage>,
    motors: [f64; 4],
}

impl Rig {
    /// A rig with default parameters, vehicle on the ground at the origin.
    pub fn new(cfg: QuadConfig) -> Rig {
        Rig::with_params(cfg, Params::defaults())
    }

    /// A rig with given parameters.
    pub fn with_params(cfg: QuadConfig, params: Params) -> Rig {
        Rig {
            quad: Quad::new(cfg),
            ap: Autopilot::new(params).expect("valid params"),
            messages: Vec::new(),
            motors: [0.0; 4],
        }
    }

    /// Time, s.
    pub fn t(&self) -> f64 {
        self.quad.time_s()
    }

    /// One autopilot loop (3 physics steps first).
    pub fn tick(&mut self) {
        for _ in 0..SUBSTEPS {
            self.quad.step(self.motors, 1.0 / PHYSICS_HZ);
        }
        let input = self.quad.sample();
        self.motors = self.ap.update(&input);
        self.messages.extend(self.ap.take_outgoing());
    }

    /// Run for `secs`, calling `each` after every loop; stop early when it returns false.
    pub fn run(&mut self, secs: f64, mut each: impl FnMut(&mut Rig) -> bool) {
        let n = (secs * 400.0).round() as usize;
        for _ in 0..n {
            self.tick();
            if !each(self) {
                break;
            }
        }
    }

    /// Run for `secs` with no callback.
    pub fn run_for(&mut self, secs: f64) {
        self.run(secs, |_| true);
    }

    /// Send a COMMAND_LONG; returns the ACK result.
    pub fn command(&mut self, command: MavCmd, params: [f32; 7]) -> Vec<MavMessage> {
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: params[0],
            param2: params[1],
            param3: params[2],
            param4: params[3],
            param5: params[4],
            param6: params[5],
            param7: params[6],
            command,
            target_system: 1,
            target_component: 1,
            confirmation: 0,
        });
        self.send(&msg)
    }

    /// Send any message from a GCS (system 255).
    pub fn send(&mut self, msg: &MavMessage) -> Vec<MavMessage> {
        let header = ::mavlink::MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
        let replies = self.ap.handle_message(&header, msg);
        self.messages.extend(self.ap.take_outgoing());
        replies
    }

    /// Settle on the ground, switch to GUIDED, arm and take off to `alt` m; runs until the
    /// altitude is reached and 2 s more.
    pub fn guided_takeoff(&mut self, alt: f64) {
        self.run_for(2.0);
        self.ap
            .set_mode(autopilot_shim::Mode::Guided)
            .expect("GUIDED available");
        self.ap.arm(false).expect("arms");
        self.ap.takeoff(alt).expect("takeoff accepted");
        let mut reached = None;
        self.run(30.0, |r| {
            if reached.is_none() && r.quad.position().z > alt - 0.2 {
                reached = Some(r.t());
            }
            reached.is_none_or(|t0| r.t() < t0 + 2.0)
        });
        assert!(reached.is_some(), "takeoff reached {alt} m");
    }

    /// Arm in STABILIZE with the throttle down.
    pub fn arm_stabilize(&mut self) {
        self.run_for(2.0);
        self.ap.set_pilot_input(PilotInput {
            throttle: 0.0,
            ..PilotInput::CENTRED
        });
        self.ap.arm(false).expect("arms in STABILIZE");
    }

    /// All STATUSTEXT texts seen so far.
    pub fn texts(&self) -> Vec<String> {
        self.messages
            .iter()
            .filter_map(|m| match m {
                MavMessage::STATUSTEXT(s) => s.text.to_str().ok().map(str::to_string),
                _ => None,
            })
            .collect()
    }
}
