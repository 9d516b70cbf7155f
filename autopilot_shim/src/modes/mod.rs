//! Flight modes with ArduCopter's numbers and behaviour.
//!
//! Each mode turns pilot input, targets and the estimate into a [`Demand`]: lean angles, a
//! yaw demand and a collective thrust demand, or "ground idle". The shared controllers
//! ([`Controllers`]) carry the position-controller state across modes.

mod alt_hold;
mod auto;
mod guided;
mod land;
mod loiter;
mod rtl;
mod stabilize;

pub use auto::{AutoEvent, AutoIo, AutoStage, AutoState};
pub use guided::{GuidedState, GuidedTarget};
pub use land::LandState;
pub use rtl::{RtlStage, RtlState};

use glam::{DVec2, DVec3};

use crate::control::attitude::euler;
use crate::control::mixer::MixLimits;
use crate::control::position::{
    accel_to_lean_angles, XyConfig, XyController, ZConfig, ZController,
};
use crate::estimator::Estimate;
use crate::params::{Params, P};

/// Flight modes; the discriminant is ArduCopter's `custom_mode` number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Mode {
    /// Manual throttle, self-levelling.
    Stabilize = 0,
    /// Altitude held by the baro; pilot controls climb rate.
    AltHold = 2,
    /// Mission mode: flies the stored mission.
    Auto = 3,
    /// Position/velocity targets from a companion or GCS.
    Guided = 4,
    /// Position hold with pilot velocity input.
    Loiter = 5,
    /// Return to launch and land.
    Rtl = 6,
    /// Land with ArduCopter's descent profile.
    Land = 9,
}

impl Mode {
    /// Mode from an ArduCopter `custom_mode` number.
    pub fn from_custom_mode(n: u32) -> Option<Mode> {
        Some(match n {
            0 => Mode::Stabilize,
            2 => Mode::AltHold,
            3 => Mode::Auto,
            4 => Mode::Guided,
            5 => Mode::Loiter,
            6 => Mode::Rtl,
            9 => Mode::Land,
            _ => return None,
        })
    }

    /// ArduCopter `custom_mode` number.
    pub fn custom_mode(self) -> u32 {
        self as u32
    }

    /// Upper-case name as ArduCopter prints it.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Stabilize => "STABILIZE",
            Mode::AltHold => "ALT_HOLD",
            Mode::Auto => "AUTO",
            Mode::Guided => "GUIDED",
            Mode::Loiter => "LOITER",
            Mode::Rtl => "RTL",
            Mode::Land => "LAND",
        }
    }

    /// Whether the mode needs a position estimate.
    pub fn requires_position(self) -> bool {
        matches!(self, Mode::Guided | Mode::Loiter | Mode::Rtl | Mode::Auto)
    }

    /// Whether the vehicle may be armed in this mode (AUTO: only with `AUTO_OPTIONS` bit 0,
    /// see [`crate::arming::mode_check`]).
    pub fn armable(self) -> bool {
        matches!(
            self,
            Mode::Stabilize | Mode::AltHold | Mode::Guided | Mode::Loiter
        )
    }

    /// Whether the heartbeat sets MAV_MODE_FLAG_GUIDED_ENABLED.
    pub fn guided_flag(self) -> bool {
        matches!(self, Mode::Guided | Mode::Loiter | Mode::Rtl | Mode::Auto)
    }
}

/// Pilot sticks, as they would come from RC: roll, pitch and yaw in [−1, 1], throttle in
/// [0, 1] (0.5 = mid stick).
///
/// The default is what ArduPilot SITL's simulated receiver gives with no transmitter:
/// RC1/2/4 = 1500 µs (centred), RC3 = 1000 µs (throttle low) — so the vehicle arms in
/// STABILIZE, and ALT_HOLD or LOITER descend until a ground station raises the throttle
/// (RC_CHANNELS_OVERRIDE). [`PilotInput::CENTRED`] is a pilot holding every stick at
/// centre, throttle at mid (hold altitude in ALT_HOLD and LOITER).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PilotInput {
    /// Roll stick, −1 (left) … 1 (right).
    pub roll: f64,
    /// Pitch stick, −1 (forward) … 1 (back), as on a transmitter.
    pub pitch: f64,
    /// Yaw stick, −1 (left) … 1 (right).
    pub yaw: f64,
    /// Throttle stick, 0 … 1.
    pub throttle: f64,
}

impl Default for PilotInput {
    /// ArduPilot SITL's receiver with no transmitter: sticks centred, throttle low.
    fn default() -> Self {
        PilotInput {
            throttle: 0.0,
            ..PilotInput::CENTRED
        }
    }
}

impl PilotInput {
    /// Every stick centred, throttle at mid stick.
    pub const CENTRED: PilotInput = PilotInput {
        roll: 0.0,
        pitch: 0.0,
        yaw: 0.0,
        throttle: 0.5,
    };

    /// Sticks clamped to their ranges, NaN treated as the SITL default (centred, throttle low).
    pub fn sanitised(self) -> PilotInput {
        let c = |x: f64, lo: f64, hi: f64, n: f64| if x.is_finite() { x.clamp(lo, hi) } else { n };
        PilotInput {
            roll: c(self.roll, -1.0, 1.0, 0.0),
            pitch: c(self.pitch, -1.0, 1.0, 0.0),
            yaw: c(self.yaw, -1.0, 1.0, 0.0),
            throttle: c(self.throttle, 0.0, 1.0, 0.0),
        }
    }

    /// Lean angles (FLU roll, pitch) the sticks ask for, up to `ANGLE_MAX`.
    pub fn lean_angles(&self, p: &Params) -> (f64, f64) {
        let max = (p.v(P::ANGLE_MAX) / 100.0).to_radians();
        // stick back = nose up = negative FLU pitch
        (self.roll * max, -self.pitch * max)
    }

    /// Yaw rate (FLU, rad/s): right stick turns the nose right (negative about +z).
    pub fn yaw_rate(&self, p: &Params) -> f64 {
        -self.yaw * p.v(P::PILOT_Y_RATE).to_radians()
    }

    /// Climb rate from the throttle stick with ArduCopter's dead zone (`THR_DZ`), m/s.
    pub fn climb_rate(&self, p: &Params) -> f64 {
        let dz = p.v(P::THR_DZ) / 1000.0;
        let up = p.v(P::PILOT_SPEED_UP) / 100.0;
        let dn = pilot_speed_down(p);
        let lo = 0.5 - dz / 2.0;
        let hi = 0.5 + dz / 2.0;
        if self.throttle > hi {
            up * (self.throttle - hi) / (1.0 - hi)
        } else if self.throttle < lo {
            -dn * (lo - self.throttle) / lo
        } else {
            0.0
        }
    }
}

/// `PILOT_SPEED_DN`, or `PILOT_SPEED_UP` where it is 0, in m/s.
pub fn pilot_speed_down(p: &Params) -> f64 {
    let d = p.v(P::PILOT_SPEED_DN);
    if d > 0.0 {
        d / 100.0
    } else {
        p.v(P::PILOT_SPEED_UP) / 100.0
    }
}

/// Yaw part of a demand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum YawDemand {
    /// Turn at this rate (FLU, rad/s).
    Rate(f64),
    /// Hold this heading (ENU yaw, rad).
    Heading(f64),
}

/// What a mode asks of the attitude controller and motors this loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// Roll angle, rad (FLU).
    pub roll: f64,
    /// Pitch angle, rad (FLU).
    pub pitch: f64,
    /// Yaw demand.
    pub yaw: YawDemand,
    /// Collective thrust demand (thrust units, before angle boost).
    pub throttle: f64,
    /// On the ground waiting: motors at `MOT_SPIN_ARM`, controllers held at rest.
    pub ground_idle: bool,
}

impl Demand {
    /// Ground idle, holding the current heading.
    pub fn idle(est: &Estimate) -> Demand {
        Demand {
            roll: 0.0,
            pitch: 0.0,
            yaw: YawDemand::Heading(euler(est.attitude).z),
            throttle: 0.0,
            ground_idle: true,
        }
    }
}

/// What every mode may read this loop.
#[derive(Debug, Clone, Copy)]
pub struct Ctx<'a> {
    /// Parameters.
    pub p: &'a Params,
    /// The estimate.
    pub est: &'a Estimate,
    /// Loop period, s.
    pub dt: f64,
    /// Hover thrust (learned `MOT_THST_HOVER`).
    pub hover: f64,
    /// Land detector says landed.
    pub landed: bool,
    /// Land detector says maybe landed.
    pub maybe_landed: bool,
    /// Mixer flags of the previous loop.
    pub limits: MixLimits,
    /// Home (set at arming), m.
    pub home: DVec3,
    /// Pilot sticks.
    pub pilot: PilotInput,
    /// Autopilot time, µs.
    pub now_us: u64,
}

impl Ctx<'_> {
    /// Current heading (ENU yaw), rad.
    pub fn yaw(&self) -> f64 {
        euler(self.est.attitude).z
    }

    /// Height above ground for landing decisions: rangefinder if healthy, else above home.
    pub fn height_above_ground(&self) -> f64 {
        self.est
            .rangefinder_alt
            .unwrap_or(self.est.position.z - self.home.z)
    }
}

/// Position-controller state shared across modes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Controllers {
    /// Horizontal controller.
    pub xy: XyController,
    /// Vertical controller.
    pub z: ZController,
}

impl Controllers {
    /// Reset both controllers for a start from rest, throttle integrator at 0.
    pub fn reset(&mut self) {
        self.xy.reset();
        self.z.reset(0.0);
    }

    /// Lean angles that fly to `pos` (or just `vel_ff` when `None`) at the mode's limits.
    pub fn xy(
        &mut self,
        c: &Ctx,
        pos: Option<DVec2>,
        vel_ff: DVec2,
        speed_cms: f64,
        accel_cmss: f64,
    ) -> (f64, f64) {
        let cfg = XyConfig::from_params(c.p, speed_cms, accel_cmss);
        let a = self.xy.update(
            &cfg,
            pos,
            vel_ff,
            c.est.position.truncate(),
            c.est.velocity.truncate(),
            c.dt,
        );
        accel_to_lean_angles(a, c.yaw())
    }

    /// Collective thrust that flies to `alt` (or climbs at `climb_ff` when `None`).
    pub fn z(
        &mut self,
        c: &Ctx,
        alt: Option<f64>,
        climb_ff: f64,
        up_cms: f64,
        down_cms: f64,
        accel_cmss: f64,
    ) -> f64 {
        let cfg = ZConfig::from_params(c.p, up_cms, down_cms, accel_cmss);
        self.z.update(
            &cfg,
            alt,
            climb_ff,
            c.est.position.z,
            c.est.velocity.z,
            c.est.accel.z,
            c.hover,
            c.dt,
            c.limits.throttle_upper,
            c.limits.throttle_lower,
        )
    }
}

/// Per-mode state.
#[derive(Debug, Clone, PartialEq)]
pub enum ModeState {
    /// STABILIZE.
    Stabilize,
    /// ALT_HOLD: the altitude being held.
    AltHold(alt_hold::AltHoldState),
    /// LOITER: the position being held.
    Loiter(loiter::LoiterState),
    /// GUIDED.
    Guided(GuidedState),
    /// LAND.
    Land(LandState),
    /// RTL.
    Rtl(RtlState),
    /// AUTO.
    Auto(AutoState),
}

impl ModeState {
    /// Fresh state for entering `mode` at the current estimate.
    pub fn enter(mode: Mode, c: &Ctx) -> ModeState {
        match mode {
            Mode::Stabilize => ModeState::Stabilize,
            Mode::Auto => ModeState::Auto(AutoState::new(c)),
            Mode::AltHold => ModeState::AltHold(alt_hold::AltHoldState::new(c)),
            Mode::Loiter => ModeState::Loiter(loiter::LoiterState::new(c)),
            Mode::Guided => ModeState::Guided(GuidedState::new(c)),
            Mode::Land => ModeState::Land(LandState::new(c)),
            Mode::Rtl => ModeState::Rtl(RtlState::new(c)),
        }
    }

    /// Run one loop (`auto`: what AUTO needs besides the context).
    pub fn run(&mut self, c: &Ctx, ctl: &mut Controllers, auto: &mut AutoIo) -> Demand {
        match self {
            ModeState::Auto(s) => s.run(c, ctl, auto),
            ModeState::Stabilize => stabilize::run(c),
            ModeState::AltHold(s) => s.run(c, ctl),
            ModeState::Loiter(s) => s.run(c, ctl),
            ModeState::Guided(s) => s.run(c, ctl),
            ModeState::Land(s) => s.run(c, ctl),
            ModeState::Rtl(s) => s.run(c, ctl),
        }
    }

    /// The altitude the mode is steering to, if it has one (m, ENU z).
    pub fn target_altitude(&self) -> Option<f64> {
        match self {
            ModeState::AltHold(s) => Some(s.altitude()),
            other => other
                .target_position()
                .map(|p| p.z)
                .filter(|z| z.is_finite()),
        }
    }

    /// The position the mode is steering to, if it has one (m, ENU).
    pub fn target_position(&self) -> Option<DVec3> {
        match self {
            ModeState::Stabilize => None,
            ModeState::AltHold(_) => None,
            ModeState::Loiter(s) => Some(s.target()),
            ModeState::Guided(s) => s.target_position(),
            ModeState::Land(s) => s.target(),
            ModeState::Rtl(s) => Some(s.target()),
            ModeState::Auto(s) => s.target_position(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn custom_mode_numbers_match_arducopter() {
        for (n, m) in [
            (0, Mode::Stabilize),
            (2, Mode::AltHold),
            (3, Mode::Auto),
            (4, Mode::Guided),
            (5, Mode::Loiter),
            (6, Mode::Rtl),
            (9, Mode::Land),
        ] {
            assert_eq!(Mode::from_custom_mode(n), Some(m));
            assert_eq!(m.custom_mode(), n);
        }
        assert_eq!(Mode::from_custom_mode(1), None);
    }

    #[test]
    fn throttle_dead_zone_and_speed_limits() {
        let p = Params::defaults();
        let mid = PilotInput::CENTRED;
        assert_eq!(mid.climb_rate(&p), 0.0);
        let full = PilotInput {
            throttle: 1.0,
            ..mid
        };
        assert!((full.climb_rate(&p) - 2.5).abs() < 1e-12);
        let zero = PilotInput {
            throttle: 0.0,
            ..mid
        };
        assert!((zero.climb_rate(&p) + 2.5).abs() < 1e-12);
    }
}
