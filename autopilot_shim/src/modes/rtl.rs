//! RTL: climb to `RTL_ALT` above home (or keep a higher altitude), fly home at `RTL_SPEED`
//! (or `WPNAV_SPEED`), loiter `RTL_LOIT_TIME`, then descend as LAND (or stop at
//! `RTL_ALT_FINAL` when that is set).

use glam::{DVec2, DVec3};

use super::land::LandState;
use super::{Controllers, Ctx, Demand, YawDemand};
use crate::params::P;

/// Stage of an RTL.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RtlStage {
    /// Climbing to the return altitude.
    Climb,
    /// Flying home at the return altitude.
    Return,
    /// Waiting above home, since this time (µs).
    Loiter(u64),
    /// Final descent (LAND profile).
    Land(LandState),
    /// Holding `RTL_ALT_FINAL` above home.
    Final,
}

/// RTL state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RtlState {
    stage: RtlStage,
    return_alt: f64,
    heading: f64,
    start_xy: DVec2,
    home: DVec3,
}

impl RtlState {
    pub(super) fn new(c: &Ctx) -> RtlState {
        let rtl_alt = c.home.z + c.p.v(P::RTL_ALT) / 100.0;
        RtlState {
            stage: RtlStage::Climb,
            return_alt: rtl_alt.max(c.est.position.z),
            heading: c.yaw(),
            start_xy: c.est.position.truncate(),
            home: c.home,
        }
    }

    /// Current stage.
    pub fn stage(&self) -> RtlStage {
        self.stage
    }

    /// Where the stage is steering to, m.
    pub fn target(&self) -> DVec3 {
        match self.stage {
            RtlStage::Climb => DVec3::new(self.start_xy.x, self.start_xy.y, self.return_alt),
            RtlStage::Return | RtlStage::Loiter(_) => {
                DVec3::new(self.home.x, self.home.y, self.return_alt)
            }
            RtlStage::Final | RtlStage::Land(_) => self.home,
        }
    }

    pub(super) fn run(&mut self, c: &Ctx, ctl: &mut Controllers) -> Demand {
        if c.landed && !matches!(self.stage, RtlStage::Final) {
            return Demand::idle(c.est);
        }
        let home = c.home.truncate();
        let speed = if c.p.v(P::RTL_SPEED) > 0.0 {
            c.p.v(P::RTL_SPEED)
        } else {
            c.p.v(P::WPNAV_SPEED)
        };
        let accel = c.p.v(P::WPNAV_ACCEL);
        let (up, dn, az) = (
            c.p.v(P::WPNAV_SPEED_UP),
            c.p.v(P::WPNAV_SPEED_DN),
            c.p.v(P::WPNAV_ACCEL_Z),
        );
        let pos = c.est.position;
        match self.stage {
            RtlStage::Climb if pos.z >= self.return_alt - 0.5 => self.stage = RtlStage::Return,
            RtlStage::Return if (pos.truncate() - home).length() < 1.0 => {
                self.stage = RtlStage::Loiter(c.now_us)
            }
            RtlStage::Loiter(t0)
                if c.now_us.saturating_sub(t0) as f64 * 1e-3 >= c.p.v(P::RTL_LOIT_TIME) =>
            {
                self.stage = if c.p.v(P::RTL_ALT_FINAL) > 0.0 {
                    RtlStage::Final
                } else {
                    RtlStage::Land(LandState::new(c))
                };
            }
            _ => {}
        }
        let (xy, z) = match self.stage {
            RtlStage::Climb => (self.start_xy, self.return_alt),
            RtlStage::Return | RtlStage::Loiter(_) => (home, self.return_alt),
            RtlStage::Final => (home, c.home.z + c.p.v(P::RTL_ALT_FINAL) / 100.0),
            RtlStage::Land(ref mut l) => return l.run(c, ctl),
        };
        let (roll, pitch) = ctl.xy(c, Some(xy), DVec2::ZERO, speed, accel);
        let throttle = ctl.z(c, Some(z), 0.0, up, dn, az);
        Demand {
            roll,
            pitch,
            yaw: YawDemand::Heading(self.heading),
            throttle,
            ground_idle: false,
        }
    }
}
