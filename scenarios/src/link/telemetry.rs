//! What a client (the mission script, the companion) knows of the vehicle, built only from
//! the MAVLink messages it received.

use autopilot_shim::Mode;
use glam::{DQuat, DVec3, EulerRot};
use mavlink::dialects::ardupilotmega::{MavLandedState, MavMessage, MavModeFlag};

/// The latest reported state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleTelemetry {
    /// A HEARTBEAT has arrived.
    pub heartbeat_seen: bool,
    /// Motors armed.
    pub armed: bool,
    /// ArduCopter custom_mode as the heartbeat reports it (see [`VehicleTelemetry::flight_mode`]).
    pub mode: u32,
    /// A LOCAL_POSITION_NED has arrived.
    pub position_seen: bool,
    /// Estimated position, world ENU metres relative to the EKF origin.
    pub position_m: DVec3,
    /// Estimated velocity, world ENU m/s.
    pub velocity_mps: DVec3,
    /// An ATTITUDE has arrived.
    pub attitude_seen: bool,
    /// Estimated attitude, body FLU → world ENU.
    pub attitude: DQuat,
    /// EXTENDED_SYS_STATE says the vehicle is on the ground.
    pub on_ground: bool,
}

impl VehicleTelemetry {
    /// Whether the heartbeat reports flight mode `mode`.
    pub fn in_mode(&self, mode: Mode) -> bool {
        self.heartbeat_seen && self.mode == mode.custom_mode()
    }

    /// The reported flight mode, if it is one of [`Mode`]'s.
    pub fn flight_mode(&self) -> Option<Mode> {
        Mode::from_custom_mode(self.mode)
    }

    /// Folds one received message into the state.
    pub fn update(&mut self, msg: &MavMessage) {
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                self.heartbeat_seen = true;
                self.armed = hb
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                self.mode = hb.custom_mode;
            }
            MavMessage::LOCAL_POSITION_NED(p) => {
                self.position_seen = true;
                self.position_m = DVec3::new(f64::from(p.y), f64::from(p.x), -f64::from(p.z));
                self.velocity_mps = DVec3::new(f64::from(p.vy), f64::from(p.vx), -f64::from(p.vz));
            }
            MavMessage::ATTITUDE(a) => {
                self.attitude_seen = true;
                self.attitude =
                    attitude_from_ned(f64::from(a.roll), f64::from(a.pitch), f64::from(a.yaw));
            }
            MavMessage::EXTENDED_SYS_STATE(s) => {
                self.on_ground = s.landed_state == MavLandedState::MAV_LANDED_STATE_ON_GROUND;
            }
            _ => {}
        }
    }
}

/// Body FLU → world ENU attitude from MAVLink's NED/FRD Euler angles (radians).
///
/// Roll keeps its sign (right wing down in both), pitch flips (nose up is a negative
/// rotation about FLU's left-pointing y), and yaw turns from clockwise-from-north into
/// counter-clockwise-from-east.
pub fn attitude_from_ned(roll: f64, pitch: f64, yaw: f64) -> DQuat {
    DQuat::from_euler(
        EulerRot::ZYX,
        std::f64::consts::FRAC_PI_2 - yaw,
        -pitch,
        roll,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_north_points_the_nose_along_world_y() {
        let q = attitude_from_ned(0.0, 0.0, 0.0);
        let nose = q * DVec3::X;
        assert!((nose - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn pitch_up_raises_the_nose() {
        let q = attitude_from_ned(0.0, 0.2, 0.0);
        assert!((q * DVec3::X).z > 0.19);
    }

    #[test]
    fn roll_right_lowers_the_right_side() {
        let q = attitude_from_ned(0.2, 0.0, 0.0);
        // Body right is −y in FLU.
        assert!((q * DVec3::NEG_Y).z < -0.19);
    }
}
