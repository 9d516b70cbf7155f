//! AUTO: flies the stored mission ([`crate::mission`]) as ArduCopter's `ModeAuto` does.
//!
//! * NAV_TAKEOFF climbs straight up to its altitude (above the take-off point when the
//!   frame is relative), waiting on the ground until the vehicle is "auto-armed": the
//!   throttle raised once since arming, or `AUTO_OPTIONS` bit 1 (take off without raising
//!   the throttle).
//! * NAV_WAYPOINT flies to the point at `WPNAV_SPEED` (or DO_CHANGE_SPEED's speed); it is
//!   reached within its acceptance radius (param2, else `WPNAV_RADIUS`), then held for
//!   param1 seconds. NAV_LOITER_TIME is the same with its time.
//! * NAV_LAND flies to its point (if it has one) at the current altitude, then lands with
//!   LAND's profile and disarms; NAV_RETURN_TO_LAUNCH is RTL.
//! * DO_CHANGE_SPEED and DO_LAND_START run as they are passed.
//!
//! Every reached navigation item is reported (MISSION_ITEM_REACHED, "Reached command #n");
//! after the last one the vehicle holds where it is (ArduCopter: loiter at the end of the
//! mission).

use glam::DVec3;

use super::guided::{GuidedState, GuidedTarget};
use super::land::LandState;
use super::rtl::RtlState;
use super::{Controllers, Ctx, Demand};
use crate::mission::{Command, Mission};
use crate::params::P;

/// What AUTO is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AutoStage {
    /// Waiting for the first command to start (entering AUTO).
    Start,
    /// NAV_TAKEOFF to this world z.
    Takeoff(f64),
    /// Flying to a point (NAV_WAYPOINT, NAV_LOITER_TIME, the approach of NAV_LAND).
    Fly {
        /// The point.
        to: DVec3,
        /// Acceptance radius, m.
        radius_m: f64,
        /// Time to stay once there, s.
        hold_s: f64,
        /// When it was reached, µs.
        reached_us: Option<u64>,
        /// Land once there (NAV_LAND's approach).
        then_land: bool,
    },
    /// NAV_LAND's descent.
    Land(LandState),
    /// NAV_RETURN_TO_LAUNCH.
    Rtl(RtlState),
    /// The mission is over: holding position.
    Done,
}

/// Something the executor reports for the autopilot to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoEvent {
    /// Navigation item `seq` reached (MISSION_ITEM_REACHED).
    Reached(u16),
    /// The current item changed to `seq` (MISSION_CURRENT).
    Current(u16),
    /// The mission ended.
    Complete,
}

/// What AUTO reads and reports besides the [`Ctx`]: the mission, whether the vehicle may
/// leave the ground, and the events of this loop.
#[derive(Debug)]
pub struct AutoIo<'a> {
    /// The stored mission (its current item advances).
    pub mission: &'a mut Mission,
    /// Armed and the throttle raised once since (or `AUTO_OPTIONS` bit 1).
    pub auto_armed: bool,
    /// Events of this loop.
    pub events: Vec<AutoEvent>,
}

/// AUTO state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoState {
    stage: AutoStage,
    guided: GuidedState,
}

impl AutoState {
    pub(super) fn new(c: &Ctx) -> AutoState {
        AutoState {
            stage: AutoStage::Start,
            guided: GuidedState::new(c),
        }
    }

    /// Current stage.
    pub fn stage(&self) -> AutoStage {
        self.stage
    }

    /// Sets the horizontal speed of the legs, cm/s (DO_CHANGE_SPEED).
    pub fn set_speed_cms(&mut self, v: f64) {
        self.guided.set_speed_cms(v);
    }

    /// Whether the vehicle is landing (NAV_LAND's descent, or RTL's).
    pub fn landing(&self) -> bool {
        match &self.stage {
            AutoStage::Land(_) => true,
            AutoStage::Rtl(r) => matches!(r.stage(), super::RtlStage::Land(_)),
            _ => false,
        }
    }

    /// Whether a takeoff is under way.
    pub fn taking_off(&self) -> bool {
        matches!(self.stage, AutoStage::Takeoff(_))
    }

    /// The point being flown to.
    pub fn target_position(&self) -> Option<DVec3> {
        match &self.stage {
            AutoStage::Land(l) => l.target(),
            AutoStage::Rtl(r) => Some(r.target()),
            _ => self.guided.target_position(),
        }
    }

    /// Sets the heading to hold (CONDITION_YAW), ENU rad.
    pub fn set_heading(&mut self, yaw: f64) {
        let t = self.guided.target();
        self.guided
            .set_target(t, Some(super::YawDemand::Heading(yaw)));
    }

    /// Starts item `seq` (executing DO_ items on the way to the next navigation item).
    fn start(&mut self, c: &Ctx, mission: &mut Mission, mut seq: u16, ev: &mut Vec<AutoEvent>) {
        loop {
            let Some(item) = mission.get(seq).map(|i| i.command) else {
                self.stage = AutoStage::Done;
                self.guided
                    .set_target(GuidedTarget::Position(c.est.position), None);
                ev.push(AutoEvent::Complete);
                return;
            };
            if mission.set_current(seq) {
                ev.push(AutoEvent::Current(seq));
            }
            match item {
                Command::ChangeSpeed { speed_mps } => {
                    if speed_mps > 0.0 {
                        self.guided.set_speed_cms(speed_mps * 100.0);
                    }
                    ev.push(AutoEvent::Reached(seq));
                    seq += 1;
                }
                Command::LandStart => {
                    seq += 1;
                }
                Command::Takeoff { alt } => {
                    let z = alt.z(c.home.z).max(c.est.position.z);
                    self.guided.start_takeoff(c, z);
                    self.stage = AutoStage::Takeoff(z);
                    return;
                }
                Command::Waypoint {
                    at,
                    hold_s,
                    radius_m,
                } => {
                    return self.fly(
                        c,
                        at.resolve(c.est.position, c.home.z),
                        radius_m,
                        hold_s,
                        false,
                    )
                }
                Command::LoiterTime { at, time_s } => {
                    return self.fly(c, at.resolve(c.est.position, c.home.z), 0.0, time_s, false)
                }
                Command::Land { xy } => {
                    match xy {
                        Some(p) if (p - c.est.position.truncate()).length() > 1.0 => {
                            let to = DVec3::new(p.x, p.y, c.est.position.z);
                            self.fly(c, to, 1.0, 0.0, true);
                        }
                        _ => self.stage = AutoStage::Land(LandState::new(c)),
                    }
                    return;
                }
                Command::ReturnToLaunch => {
                    self.stage = AutoStage::Rtl(RtlState::new(c));
                    return;
                }
            }
        }
    }

    fn fly(&mut self, c: &Ctx, to: DVec3, radius_m: f64, hold_s: f64, then_land: bool) {
        let radius_m = if radius_m > 0.0 {
            radius_m
        } else {
            c.p.v(P::WPNAV_RADIUS) / 100.0
        };
        self.guided.set_target(GuidedTarget::Position(to), None);
        self.stage = AutoStage::Fly {
            to,
            radius_m,
            hold_s,
            reached_us: None,
            then_land,
        };
    }

    /// One loop.
    pub(super) fn run(&mut self, c: &Ctx, ctl: &mut Controllers, io: &mut AutoIo) -> Demand {
        let AutoIo {
            mission,
            auto_armed,
            events: ev,
        } = io;
        let (mission, auto_armed): (&mut Mission, bool) = (mission, *auto_armed);
        if self.stage == AutoStage::Start {
            let seq = mission.current().max(1);
            self.start(c, mission, seq, ev);
        }
        let seq = mission.current();
        match &mut self.stage {
            AutoStage::Start | AutoStage::Done => self.guided.run(c, ctl),
            AutoStage::Takeoff(z) => {
                let z = *z;
                if c.landed && !auto_armed {
                    return Demand::idle(c.est);
                }
                let d = self.guided.run(c, ctl);
                if c.est.position.z >= z - 0.1 || !self.guided.taking_off() {
                    ev.push(AutoEvent::Reached(seq));
                    self.start(c, mission, seq + 1, ev);
                }
                d
            }
            AutoStage::Fly {
                to,
                radius_m,
                hold_s,
                reached_us,
                then_land,
            } => {
                let d = self.guided.run(c, ctl);
                if reached_us.is_none() && (c.est.position - *to).length() <= *radius_m {
                    *reached_us = Some(c.now_us);
                    if !*then_land {
                        ev.push(AutoEvent::Reached(seq));
                    }
                }
                if let Some(t0) = *reached_us {
                    if c.now_us.saturating_sub(t0) as f64 * 1e-6 >= *hold_s {
                        if *then_land {
                            self.stage = AutoStage::Land(LandState::new(c));
                        } else {
                            self.start(c, mission, seq + 1, ev);
                        }
                    }
                }
                d
            }
            AutoStage::Land(l) => {
                let d = l.run(c, ctl);
                if d.ground_idle {
                    ev.push(AutoEvent::Reached(seq));
                }
                d
            }
            AutoStage::Rtl(r) => r.run(c, ctl),
        }
    }
}
