//! Touchdown and crash detection from rapier contacts.
//!
//! After each rapier step every vehicle collider's contact manifolds are scanned; a point
//! with separation ≤ [`TOUCH_DISTANCE_M`] is a contact (ground points over a pit footprint
//! are ignored: the pit cuts the ground). Then:
//! - a **touchdown** is every transition from no gear contact to gear contact. Its speeds are
//!   those of the pre-step velocity with the largest descent rate among the last
//!   [`IMPACT_HISTORY`] steps: rapier's speculative contacts already slow the body in the step
//!   before the contact points close, so the last pre-step velocity alone under-reads the
//!   impact;
//! - a **crash** is the first of: touchdown vertical speed above [`CRASH_SPEED_MPS`], tilt above
//!   [`CRASH_TILT_DEG`] at a touchdown, or any contact of the body box or a rotor disc with
//!   anything static (obstacle, ground or drop-off).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::colliders::VehiclePart;

/// Separation below which a manifold point counts as touching, m.
pub const TOUCH_DISTANCE_M: f64 = 2e-3;
/// Impact speed above which a touchdown is a crash, m/s.
pub const CRASH_SPEED_MPS: f64 = 3.0;
/// Tilt at contact above which a touchdown is a crash, degrees.
pub const CRASH_TILT_DEG: f64 = 60.0;
/// Number of pre-step velocities searched for the impact speed.
pub const IMPACT_HISTORY: usize = 4;

/// One airborne → gear-contact transition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Touchdown {
    /// Simulation time of the step in which the contact was registered, s.
    pub time_s: f64,
    /// Vehicle centre-of-mass position at that time, world m.
    pub position_m: [f64; 3],
    /// Vehicle attitude (body FLU → world ENU) at that time: with `position_m`, the pose the
    /// clearance judge places the vehicle's shape at.
    pub attitude: glam::DQuat,
    /// World point of the first gear contact, m.
    pub contact_point_m: [f64; 3],
    /// Descent speed at impact, m/s (positive down).
    pub vertical_speed_mps: f64,
    /// Horizontal speed at impact, m/s.
    pub horizontal_speed_mps: f64,
    /// Angle between body z and world z at touchdown, degrees.
    pub tilt_deg: f64,
    /// Whether a gear foot touched an obstacle (rather than the ground or a drop-off).
    pub on_obstacle: bool,
    /// Object the gear touched ([`crate::scene::object_id`]); an obstacle wins over ground.
    pub object: u16,
}

/// Why the vehicle crashed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CrashReason {
    /// Touchdown faster than [`CRASH_SPEED_MPS`].
    HardImpact {
        /// Descent speed at impact, m/s.
        vertical_speed_mps: f64,
    },
    /// Touchdown tilted more than [`CRASH_TILT_DEG`].
    Tilt {
        /// Tilt at touchdown, degrees.
        tilt_deg: f64,
    },
    /// The body box or a rotor disc touched static geometry.
    BodyContact {
        /// The vehicle part that touched.
        part: VehiclePart,
    },
}

/// The first crash of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crash {
    /// Simulation time, s.
    pub time_s: f64,
    /// Why.
    pub reason: CrashReason,
    /// Vehicle position, world m.
    pub position_m: [f64; 3],
    /// Object involved ([`crate::scene::object_id`]).
    pub object: u16,
}

/// One contact found by the scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactHit {
    /// Vehicle part.
    pub part: VehiclePart,
    /// Static object id.
    pub object: u16,
    /// World contact point on the vehicle, m.
    pub point: DVec3,
}

/// What the vehicle's motion was, kept for the impact speed.
#[derive(Debug, Clone, Default)]
pub struct ImpactHistory {
    velocities: [DVec3; IMPACT_HISTORY],
    next: usize,
}

impl ImpactHistory {
    /// Records the velocity before a step.
    #[inline]
    pub fn push(&mut self, v: DVec3) {
        self.velocities[self.next] = v;
        self.next = (self.next + 1) % IMPACT_HISTORY;
    }

    /// The recorded velocity with the largest descent rate.
    pub fn impact_velocity(&self) -> DVec3 {
        self.velocities
            .iter()
            .copied()
            .fold(self.velocities[0], |a, b| if b.z < a.z { b } else { a })
    }
}

/// Touchdown and crash bookkeeping.
#[derive(Debug, Clone, Default)]
pub struct TouchdownDetector {
    gear_in_contact: bool,
    touchdowns: Vec<Touchdown>,
    crash: Option<Crash>,
    /// Pre-step velocity history.
    pub history: ImpactHistory,
}

impl TouchdownDetector {
    /// Processes the contacts of one step. `position`, `attitude` and `tilt_deg` describe the
    /// vehicle after the step.
    pub fn update(
        &mut self,
        time_s: f64,
        contacts: &[ContactHit],
        position: DVec3,
        attitude: glam::DQuat,
        tilt_deg: f64,
    ) {
        let is_gear = |c: &&ContactHit| matches!(c.part, VehiclePart::GearFoot(_));
        let first_gear = contacts.iter().find(is_gear);
        if let (Some(first_gear), false) = (first_gear, self.gear_in_contact) {
            let v = self.history.impact_velocity();
            let obstacle = contacts
                .iter()
                .filter(is_gear)
                .find(|c| crate::scene::object_id::obstacle_index(c.object).is_some());
            let first = obstacle.unwrap_or(first_gear);
            let td = Touchdown {
                time_s,
                position_m: position.to_array(),
                attitude,
                contact_point_m: first.point.to_array(),
                vertical_speed_mps: -v.z,
                horizontal_speed_mps: v.x.hypot(v.y),
                tilt_deg,
                on_obstacle: obstacle.is_some(),
                object: first.object,
            };
            if self.crash.is_none() {
                let reason = if td.vertical_speed_mps > CRASH_SPEED_MPS {
                    Some(CrashReason::HardImpact {
                        vertical_speed_mps: td.vertical_speed_mps,
                    })
                } else if tilt_deg > CRASH_TILT_DEG {
                    Some(CrashReason::Tilt { tilt_deg })
                } else {
                    None
                };
                if let Some(reason) = reason {
                    self.crash = Some(Crash {
                        time_s,
                        reason,
                        position_m: td.position_m,
                        object: td.object,
                    });
                }
            }
            self.touchdowns.push(td);
        }
        self.gear_in_contact = first_gear.is_some();
        if self.crash.is_none() {
            if let Some(c) = contacts
                .iter()
                .find(|c| !matches!(c.part, VehiclePart::GearFoot(_)))
            {
                self.crash = Some(Crash {
                    time_s,
                    reason: CrashReason::BodyContact { part: c.part },
                    position_m: position.to_array(),
                    object: c.object,
                });
            }
        }
    }

    /// Whether a gear foot is in contact now.
    pub fn gear_in_contact(&self) -> bool {
        self.gear_in_contact
    }

    /// Sets the gear contact state without a touchdown (at the start, or when the vehicle
    /// leaves the contact margin).
    pub fn set_gear_in_contact(&mut self, on: bool) {
        self.gear_in_contact = on;
    }

    /// Every touchdown so far.
    pub fn touchdowns(&self) -> &[Touchdown] {
        &self.touchdowns
    }

    /// The first crash, if any.
    pub fn crash(&self) -> Option<&Crash> {
        self.crash.as_ref()
    }
}
