//! GUIDED: fly to a position and/or velocity target sent by a companion computer or GCS,
//! with an optional heading or yaw rate; NAV_TAKEOFF climbs from the ground first.
//! Velocity targets expire after `GUID_TIMEOUT` (the vehicle then holds where it stopped).

use glam::DVec3;

use super::{Controllers, Ctx, Demand, YawDemand};
use crate::params::P;

/// A GUIDED target in world ENU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GuidedTarget {
    /// Fly to and hold this point, m.
    Position(DVec3),
    /// Fly this velocity, m/s; `received_us` starts the timeout.
    Velocity {
        /// Velocity, m/s.
        velocity: DVec3,
        /// When it was received, µs.
        received_us: u64,
    },
    /// Track a moving point: position with velocity feed-forward.
    PositionVelocity {
        /// Position, m.
        position: DVec3,
        /// Velocity, m/s.
        velocity: DVec3,
        /// When it was received, µs.
        received_us: u64,
    },
}

/// GUIDED state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidedState {
    target: GuidedTarget,
    /// Heading target (ENU yaw) or yaw rate.
    yaw: Option<YawDemand>,
    /// Takeoff in progress to this altitude (m, world z).
    takeoff_alt: Option<f64>,
    /// Horizontal speed set by DO_CHANGE_SPEED, cm/s (else `WPNAV_SPEED`).
    speed_cms: Option<f64>,
}

impl GuidedState {
    pub(super) fn new(c: &Ctx) -> GuidedState {
        GuidedState {
            target: GuidedTarget::Position(c.est.position),
            yaw: None,
            takeoff_alt: None,
            speed_cms: None,
        }
    }

    /// Sets the horizontal speed of position targets, cm/s (DO_CHANGE_SPEED).
    pub fn set_speed_cms(&mut self, v: f64) {
        self.speed_cms = Some(v);
    }

    /// Start a takeoff to `alt` (m, world z) above the current point.
    pub fn start_takeoff(&mut self, c: &Ctx, alt: f64) {
        let p = c.est.position;
        self.target = GuidedTarget::Position(DVec3::new(p.x, p.y, alt));
        self.takeoff_alt = Some(alt);
    }

    /// Whether a takeoff is under way.
    pub fn taking_off(&self) -> bool {
        self.takeoff_alt.is_some()
    }

    /// Replace the target; `yaw = None` keeps a heading target and turns a yaw-rate
    /// target into holding the heading reached.
    pub fn set_target(&mut self, target: GuidedTarget, yaw: Option<YawDemand>) {
        self.target = target;
        self.takeoff_alt = None;
        match yaw {
            Some(y) => self.yaw = Some(y),
            None => {
                if matches!(self.yaw, Some(YawDemand::Rate(_))) {
                    self.yaw = None;
                }
            }
        }
    }

    /// The current target.
    pub fn target(&self) -> GuidedTarget {
        self.target
    }

    /// Target position if the target has one.
    pub fn target_position(&self) -> Option<DVec3> {
        match self.target {
            GuidedTarget::Position(p) | GuidedTarget::PositionVelocity { position: p, .. } => {
                Some(p)
            }
            GuidedTarget::Velocity { .. } => None,
        }
    }

    pub(super) fn run(&mut self, c: &Ctx, ctl: &mut Controllers) -> Demand {
        if c.landed && self.takeoff_alt.is_none() {
            self.target = GuidedTarget::Position(c.est.position);
            return Demand::idle(c.est);
        }
        if let Some(alt) = self.takeoff_alt {
            if c.est.position.z >= alt - 0.1 {
                self.takeoff_alt = None;
            }
        }
        let timeout_us = (c.p.v(P::GUID_TIMEOUT) * 1e6) as u64;
        match self.target {
            GuidedTarget::Velocity { received_us, .. }
            | GuidedTarget::PositionVelocity { received_us, .. }
                if c.now_us.saturating_sub(received_us) > timeout_us =>
            {
                self.target = GuidedTarget::Position(c.est.position);
            }
            _ => {}
        }
        let speed = self.speed_cms.unwrap_or(c.p.v(P::WPNAV_SPEED));
        let accel = c.p.v(P::WPNAV_ACCEL);
        let up = c.p.v(P::WPNAV_SPEED_UP);
        let dn = c.p.v(P::WPNAV_SPEED_DN);
        let acc_z = c.p.v(P::WPNAV_ACCEL_Z);
        let (pos, vel) = match self.target {
            GuidedTarget::Position(p) => (Some(p), DVec3::ZERO),
            GuidedTarget::Velocity { velocity, .. } => (None, velocity),
            GuidedTarget::PositionVelocity {
                position, velocity, ..
            } => (Some(position), velocity),
        };
        let (roll, pitch) = ctl.xy(c, pos.map(|p| p.truncate()), vel.truncate(), speed, accel);
        let throttle = ctl.z(c, pos.map(|p| p.z), vel.z, up, dn, acc_z);
        let yaw = match self.yaw {
            Some(y) => y,
            None => {
                // no yaw target: hold the heading we have now
                let h = YawDemand::Heading(c.yaw());
                self.yaw = Some(h);
                h
            }
        };
        Demand {
            roll,
            pitch,
            yaw,
            throttle,
            ground_idle: false,
        }
    }
}
