//! The autopilot: one [`Autopilot::update`] per 400 Hz loop, MAVLink in and out.

use ::mavlink::dialects::ardupilotmega::MavMessage;
use glam::{DQuat, DVec3};

use crate::arming::{arm_check, mode_check, prearm_check, ArmingInputs};
use crate::control::attitude::{euler, AttitudeConfig, AttitudeController};
use crate::control::mixer::{mix, MixFactors, MixLimits, ThrustCurve};
use crate::estimator::{Estimate, Estimator};
use crate::failsafe::{Failsafe, FailsafeAction, FailsafeInputs, FailsafeState};
use crate::hal::{MotorOutputs, SensorInput};
use crate::land_detector::{LandDetector, LandInputs};
use crate::mavlink::{self as link, Severity};
use crate::mission::{Command, Mission, MissionItem};
use crate::modes::{
    AutoEvent, AutoIo, Controllers, Ctx, GuidedTarget, Mode, ModeState, PilotInput, RtlStage,
    YawDemand,
};
use crate::params::{ParamError, Params, P};

/// Why an [`Autopilot`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AutopilotError {
    /// A parameter combination makes no sense.
    #[error("inconsistent parameters: {0}")]
    Params(String),
}

/// MAVLink `MAV_LANDED_STATE` equivalent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandedState {
    /// On the ground (disarmed, or landed and idle).
    OnGround,
    /// Flying.
    InAir,
    /// Taking off.
    Takeoff,
    /// Landing (LAND or the final stage of RTL).
    Landing,
}

/// A snapshot for reports, tests and telemetry streams (world ENU, body FLU, SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// Autopilot time, µs.
    pub time_us: u64,
    /// Flight mode.
    pub mode: Mode,
    /// Armed.
    pub armed: bool,
    /// Landed state.
    pub landed_state: LandedState,
    /// Estimated position, m.
    pub position: DVec3,
    /// Estimated velocity, m/s.
    pub velocity: DVec3,
    /// Estimated attitude, body → world.
    pub attitude: DQuat,
    /// Estimated roll, pitch, yaw (ZYX Euler, FLU/ENU), rad.
    pub euler: DVec3,
    /// Body rates, rad/s.
    pub gyro: DVec3,
    /// Attitude target of the attitude controller (after input shaping), body → world.
    pub attitude_target: DQuat,
    /// Rangefinder height above ground when healthy, m.
    pub rangefinder_alt: Option<f64>,
    /// Position estimate usable.
    pub position_ok: bool,
    /// Home, m: set where the vehicle is when the position estimate first becomes usable
    /// (as ArduCopter sets it with the EKF origin) and again at arming.
    pub home: Option<DVec3>,
    /// Position the mode steers to (components may be NaN where not controlled).
    pub target_position: Option<DVec3>,
    /// Altitude the mode holds, m.
    pub target_altitude: Option<f64>,
    /// Active failsafes.
    pub failsafes: Vec<Failsafe>,
    /// Battery voltage (raw), V.
    pub battery_voltage_v: f64,
    /// Battery current, A.
    pub battery_current_a: f64,
    /// Charge drawn, mAh.
    pub battery_consumed_mah: f64,
    /// Remaining capacity, 0–100 %, if `BATT_CAPACITY` is set.
    pub battery_remaining_pct: Option<f64>,
    /// Last motor outputs.
    pub motors: MotorOutputs,
    /// Learned hover thrust.
    pub hover_throttle: f64,
    /// Pilot sticks in use (RC input or override).
    pub pilot: PilotInput,
    /// The mission's current item (0: no mission).
    pub mission_current: u16,
    /// Mission items including home (item 0).
    pub mission_count: u16,
    /// `None` if the pre-arm checks pass now, else the reason they fail (the checks made
    /// only at arming — mode, throttle — are not among them, as in ArduCopter).
    pub prearm_failure: Option<String>,
}

/// The ArduCopter stand-in. See the crate docs for the loop contract.
#[derive(Debug, Clone)]
pub struct Autopilot {
    params: Params,
    att_cfg: AttitudeConfig,
    curve: ThrustCurve,
    factors: MixFactors,
    est: Estimator,
    estimate: Estimate,
    att: AttitudeController,
    ctl: Controllers,
    mode: Mode,
    state: ModeState,
    armed: bool,
    home: Option<DVec3>,
    land: LandDetector,
    fs: FailsafeState,
    pilot: PilotInput,
    outgoing: Vec<MavMessage>,
    last_heartbeat_us: Option<u64>,
    now_us: u64,
    last_update_us: Option<u64>,
    limits: MixLimits,
    hover: f64,
    last_gcs_us: Option<u64>,
    idle_since_us: Option<u64>,
    battery: (f64, f64, f64),
    motors: MotorOutputs,
    flying: bool,
    mission: Mission,
    auto_armed: bool,
}

fn check_params(p: &Params) -> Result<(), AutopilotError> {
    if p.v(P::MOT_SPIN_MIN) >= p.v(P::MOT_SPIN_MAX) {
        return Err(AutopilotError::Params(
            "MOT_SPIN_MIN must be below MOT_SPIN_MAX".into(),
        ));
    }
    if p.v(P::MOT_SPIN_ARM) > p.v(P::MOT_SPIN_MIN) {
        return Err(AutopilotError::Params(
            "MOT_SPIN_ARM must not exceed MOT_SPIN_MIN".into(),
        ));
    }
    if p.v(P::MOT_BAT_VOLT_MAX) > 0.0 && p.v(P::MOT_BAT_VOLT_MIN) >= p.v(P::MOT_BAT_VOLT_MAX) {
        return Err(AutopilotError::Params(
            "MOT_BAT_VOLT_MIN must be below MOT_BAT_VOLT_MAX".into(),
        ));
    }
    Ok(())
}

fn thrust_curve(p: &Params) -> ThrustCurve {
    ThrustCurve {
        expo: p.v(P::MOT_THST_EXPO),
        spin_min: p.v(P::MOT_SPIN_MIN),
        spin_max: p.v(P::MOT_SPIN_MAX),
        batt_volt_max: p.v(P::MOT_BAT_VOLT_MAX),
        batt_volt_min: p.v(P::MOT_BAT_VOLT_MIN),
    }
}

/// What a flight mode sees of the autopilot besides the parameters and the estimate: small
/// values copied out each loop, so that a [`Ctx`] can be built while the mode state, the
/// controllers and the mission are borrowed mutably.
#[derive(Debug, Clone, Copy)]
struct CtxInputs {
    hover: f64,
    land: LandDetector,
    limits: MixLimits,
    home: Option<DVec3>,
    pilot: PilotInput,
    now_us: u64,
}

impl CtxInputs {
    fn ctx<'a>(self, p: &'a Params, est: &'a Estimate, dt: f64) -> Ctx<'a> {
        Ctx {
            p,
            est,
            dt,
            hover: self.hover,
            landed: self.land.landed(),
            maybe_landed: self.land.maybe_landed(),
            limits: self.limits,
            home: self.home.unwrap_or(est.position),
            pilot: self.pilot,
            now_us: self.now_us,
        }
    }
}

/// Hover-thrust learning time constant, s (AP_MOTORS_THST_HOVER_TC).
const HOVER_LEARN_TC_S: f64 = 10.0;

impl Autopilot {
    /// Loop rate the autopilot is designed for, Hz.
    pub const LOOP_HZ: u32 = 400;

    /// A disarmed autopilot in STABILIZE.
    pub fn new(params: Params) -> Result<Autopilot, AutopilotError> {
        check_params(&params)?;
        let est = Estimator::default();
        let estimate = est.estimate();
        Ok(Autopilot {
            att_cfg: AttitudeConfig::from_params(&params),
            curve: thrust_curve(&params),
            factors: MixFactors::quad_x(),
            hover: params.v(P::MOT_THST_HOVER),
            params,
            est,
            estimate,
            att: AttitudeController::default(),
            ctl: Controllers::default(),
            mode: Mode::Stabilize,
            state: ModeState::Stabilize,
            armed: false,
            home: None,
            land: {
                let mut l = LandDetector::default();
                l.set_landed(true);
                l
            },
            fs: FailsafeState::default(),
            pilot: PilotInput::default(),
            outgoing: Vec::new(),
            last_heartbeat_us: None,
            now_us: 0,
            last_update_us: None,
            limits: MixLimits::default(),
            last_gcs_us: None,
            idle_since_us: None,
            battery: (0.0, 0.0, 0.0),
            motors: [0.0; 4],
            flying: false,
            mission: Mission::new(),
            auto_armed: false,
        })
    }

    /// Parameters in use.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Set a parameter (range-checked) and apply it.
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let mut next = self.params.clone();
        next.set(name, value)?;
        if let Err(AutopilotError::Params(why)) = check_params(&next) {
            return Err(ParamError::Inconsistent {
                name: name.to_string(),
                message: why,
            });
        }
        self.params = next;
        self.att_cfg = AttitudeConfig::from_params(&self.params);
        self.curve = thrust_curve(&self.params);
        if name == "MOT_THST_HOVER" {
            self.hover = value;
        }
        Ok(())
    }

    /// Set the pilot sticks used by STABILIZE, ALT_HOLD and LOITER.
    pub fn set_pilot_input(&mut self, input: PilotInput) {
        self.pilot = input.sanitised();
    }

    /// Align the estimated heading (ENU yaw, rad, counter-clockwise from east) — what a
    /// compass would provide; call before arming when the vehicle does not start facing
    /// east. Non-finite values are ignored.
    pub fn set_heading(&mut self, yaw_rad: f64) {
        self.est.set_heading(yaw_rad);
        self.estimate = self.est.estimate();
        self.att.reset_target(self.estimate.attitude, true);
    }

    /// Current estimate.
    pub fn estimate(&self) -> &Estimate {
        &self.estimate
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The HEARTBEAT that describes the vehicle now (mode, armed, failsafe), as the 1 Hz
    /// stream sends it: for a session's last word before it closes its links.
    pub fn current_heartbeat(&self) -> MavMessage {
        link::heartbeat::heartbeat(self.mode, self.armed, !self.fs.active().is_empty())
    }

    /// Armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Autopilot time of the last update, µs.
    pub fn time_us(&self) -> u64 {
        self.now_us
    }

    /// Unsolicited messages queued since the last call (HEARTBEAT, STATUSTEXT).
    pub fn take_outgoing(&mut self) -> Vec<MavMessage> {
        std::mem::take(&mut self.outgoing)
    }

    /// Handle one incoming MAVLink message; returns the direct replies.
    pub fn handle_message(
        &mut self,
        header: &::mavlink::MavHeader,
        msg: &MavMessage,
    ) -> Vec<MavMessage> {
        if header.system_id != self.params.v(P::SYSID_THISMAV) as u32 {
            self.last_gcs_us = Some(self.now_us);
        }
        link::handle(self, header, msg)
    }

    pub(crate) fn say(&mut self, severity: Severity, text: &str) {
        self.outgoing.push(link::statustext(severity, text));
    }

    fn ctx<'a>(&'a self, est: &'a Estimate, dt: f64) -> Ctx<'a> {
        self.ctx_inputs().ctx(&self.params, est, dt)
    }

    fn ctx_inputs(&self) -> CtxInputs {
        CtxInputs {
            hover: self.hover,
            land: self.land,
            limits: self.limits,
            home: self.home,
            pilot: self.pilot,
            now_us: self.now_us,
        }
    }

    fn battery_v(&self) -> f64 {
        self.fs.battery_voltage().unwrap_or(self.battery.0)
    }

    fn arming_inputs(&self) -> ArmingInputs<'_> {
        ArmingInputs {
            p: &self.params,
            est: &self.estimate,
            mode: self.mode,
            pilot: self.pilot,
            battery_v: self.battery_v(),
            battery_failsafe: self.fs.is_active(Failsafe::BatteryLow)
                || self.fs.is_active(Failsafe::BatteryCritical),
        }
    }

    /// Arm (recording home), running the pre-arm checks unless `force`.
    pub fn arm(&mut self, force: bool) -> Result<(), String> {
        if self.armed {
            return Ok(());
        }
        let check = if force {
            mode_check(self.mode, &self.params)
        } else {
            let inputs = self.arming_inputs();
            prearm_check(&inputs).and_then(|()| arm_check(&inputs))
        };
        if let Err(why) = check {
            self.say(Severity::Critical, &why);
            return Err(why);
        }
        self.armed = true;
        self.home = Some(self.estimate.position);
        self.land.set_landed(true);
        self.ctl.reset();
        self.idle_since_us = None;
        let est = self.estimate;
        self.state = ModeState::enter(self.mode, &self.ctx(&est, 1.0 / 400.0));
        self.say(Severity::Info, "Arming motors");
        Ok(())
    }

    /// Disarm; refused in flight unless `force`.
    pub fn disarm(&mut self, force: bool, reason: &str) -> Result<(), String> {
        if !self.armed {
            return Ok(());
        }
        if !force && !self.land.landed() {
            let why = "Disarm: vehicle is flying (use force)".to_string();
            self.say(Severity::Critical, &why);
            return Err(why);
        }
        self.armed = false;
        self.flying = false;
        self.auto_armed = false;
        self.fs.on_disarm();
        self.motors = [0.0; 4];
        self.say(Severity::Info, &format!("Disarming motors: {reason}"));
        Ok(())
    }

    /// Change mode with ArduCopter's preconditions.
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), ModeChangeError> {
        let fail = |this: &mut Autopilot, e: ModeChangeError| {
            this.say(Severity::Warning, &e.to_string());
            Err(e)
        };
        if mode == Mode::Auto && self.mission.is_empty() {
            return fail(self, ModeChangeError::Refused(mode, "no mission loaded"));
        }
        if mode == Mode::Auto
            && self.armed
            && self.land.landed()
            && !matches!(self.mission.first_nav(), Some(Command::Takeoff { .. }))
        {
            return fail(self, ModeChangeError::Refused(mode, "Missing Takeoff Cmd"));
        }
        if mode.requires_position() && !self.estimate.position_ok {
            return fail(self, ModeChangeError::NeedsPosition(mode));
        }
        if mode == Mode::Rtl && self.home.is_none() {
            return fail(self, ModeChangeError::Refused(mode, "home not set"));
        }
        if mode == self.mode {
            return Ok(());
        }
        self.enter_mode(mode);
        Ok(())
    }

    fn enter_mode(&mut self, mode: Mode) {
        let est = self.estimate;
        self.state = ModeState::enter(mode, &self.ctx(&est, 1.0 / 400.0));
        self.mode = mode;
        self.say(Severity::Info, &format!("Mode {}", mode.name()));
    }

    /// GUIDED takeoff to `alt_m` above home (NAV_TAKEOFF semantics).
    pub fn takeoff(&mut self, alt_m: f64) -> Result<(), String> {
        let why = if !alt_m.is_finite() || alt_m <= 0.0 {
            Some(format!("Takeoff: bad altitude {alt_m}"))
        } else if self.mode != Mode::Guided {
            Some(format!(
                "Takeoff: not in GUIDED (mode {})",
                self.mode.name()
            ))
        } else if !self.armed {
            Some("Takeoff: not armed".to_string())
        } else if !self.land.landed() {
            Some("Takeoff: already flying".to_string())
        } else {
            None
        };
        if let Some(w) = why {
            self.say(Severity::Warning, &w);
            return Err(w);
        }
        let est = self.estimate;
        let home_z = self.home.map_or(est.position.z, |h| h.z);
        let ctx = self.ctx_inputs().ctx(&self.params, &est, 1.0 / 400.0);
        if let ModeState::Guided(g) = &mut self.state {
            g.start_takeoff(&ctx, home_z + alt_m);
        }
        // a GUIDED takeoff lets AUTO leave the ground too (ArduCopter's do_user_takeoff)
        self.auto_armed = true;
        self.say(Severity::Info, &format!("Takeoff to {alt_m:.1} m"));
        Ok(())
    }

    /// Replace the GUIDED target (only in GUIDED and flying, as ArduCopter).
    pub fn set_guided_target(
        &mut self,
        target: GuidedTarget,
        yaw: Option<YawDemand>,
    ) -> Result<(), String> {
        if self.mode != Mode::Guided {
            return Err(format!("not in GUIDED (mode {})", self.mode.name()));
        }
        match &mut self.state {
            ModeState::Guided(g) => {
                if g.taking_off() || (self.armed && !self.land.landed()) {
                    g.set_target(target, yaw);
                    Ok(())
                } else {
                    Err("target ignored: not flying (use NAV_TAKEOFF)".into())
                }
            }
            _ => Err("GUIDED state missing".into()),
        }
    }

    /// Home, once set.
    pub fn home(&self) -> Option<DVec3> {
        self.home
    }

    /// The stored mission.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Replaces the mission (items 1…n). Flying AUTO, the new mission starts from its
    /// first item, as ArduPilot restarts a mission replaced under it.
    pub fn replace_mission(&mut self, items: Vec<MissionItem>) -> Result<(), String> {
        if items.len() > crate::mission::MAX_ITEMS {
            return Err(format!(
                "Mission: {} items, at most {}",
                items.len(),
                crate::mission::MAX_ITEMS
            ));
        }
        self.mission.replace(items);
        if self.mode == Mode::Auto {
            self.restart_auto();
        }
        Ok(())
    }

    /// Clears the mission; refused while AUTO flies it.
    pub fn clear_mission(&mut self) -> Result<(), String> {
        if self.mode == Mode::Auto && self.armed {
            let why = "Mission: cannot clear while AUTO flies it".to_string();
            self.say(Severity::Warning, &why);
            return Err(why);
        }
        self.mission.clear();
        Ok(())
    }

    /// Makes item `seq` current (MISSION_SET_CURRENT); in AUTO the vehicle goes there now.
    pub fn set_mission_current(&mut self, seq: u16) -> bool {
        if !self.mission.set_current(seq) {
            return false;
        }
        if self.mode == Mode::Auto {
            self.restart_auto();
        }
        true
    }

    fn restart_auto(&mut self) {
        let est = self.estimate;
        self.state = ModeState::enter(Mode::Auto, &self.ctx(&est, 1.0 / 400.0));
    }

    /// MAV_CMD_DO_LAND_START: AUTO from the mission's DO_LAND_START item.
    pub fn land_start(&mut self) -> Result<(), String> {
        let Some(seq) = self.mission.land_start() else {
            let why = "DO_LAND_START: no landing sequence in the mission".to_string();
            self.say(Severity::Warning, &why);
            return Err(why);
        };
        self.mission.set_current(seq);
        if self.mode == Mode::Auto {
            self.restart_auto();
            Ok(())
        } else {
            self.set_mode(Mode::Auto).map_err(|e| e.to_string())
        }
    }

    /// MAV_CMD_DO_CHANGE_SPEED: horizontal speed of GUIDED and AUTO legs, m/s (> 0).
    pub fn change_speed(&mut self, speed_mps: f64) -> Result<(), String> {
        if !(speed_mps.is_finite() && speed_mps > 0.0) {
            return Err(format!("Change speed: bad speed {speed_mps}"));
        }
        let cms = (speed_mps * 100.0).clamp(P::WPNAV_SPEED.info().min, P::WPNAV_SPEED.info().max);
        match &mut self.state {
            ModeState::Guided(g) => g.set_speed_cms(cms),
            ModeState::Auto(a) => a.set_speed_cms(cms),
            _ => {
                return Err(format!(
                    "Change speed: not in GUIDED or AUTO (mode {})",
                    self.mode.name()
                ))
            }
        }
        Ok(())
    }

    /// MAV_CMD_CONDITION_YAW in GUIDED or AUTO: hold `yaw` (ENU rad).
    pub fn condition_yaw(&mut self, yaw: f64) -> Result<(), String> {
        if !yaw.is_finite() {
            return Err("Condition yaw: bad angle".into());
        }
        match &mut self.state {
            ModeState::Guided(g) => {
                let t = g.target();
                g.set_target(t, Some(YawDemand::Heading(yaw)));
                Ok(())
            }
            ModeState::Auto(a) => {
                a.set_heading(yaw);
                Ok(())
            }
            _ => Err(format!(
                "Condition yaw: not in GUIDED or AUTO (mode {})",
                self.mode.name()
            )),
        }
    }

    /// Snapshot for reports, tests and telemetry.
    pub fn status(&self) -> Status {
        let e = &self.estimate;
        let landed_state = if !self.armed || self.land.landed() && !self.flying {
            match &self.state {
                ModeState::Guided(g) if self.armed && g.taking_off() => LandedState::Takeoff,
                _ => LandedState::OnGround,
            }
        } else {
            match &self.state {
                ModeState::Land(_) => LandedState::Landing,
                ModeState::Rtl(r) if matches!(r.stage(), RtlStage::Land(_)) => LandedState::Landing,
                ModeState::Guided(g) if g.taking_off() => LandedState::Takeoff,
                ModeState::Auto(a) if a.landing() => LandedState::Landing,
                ModeState::Auto(a) if a.taking_off() => LandedState::Takeoff,
                _ => LandedState::InAir,
            }
        };
        let cap = self.params.v(P::BATT_CAPACITY);
        Status {
            time_us: self.now_us,
            mode: self.mode,
            armed: self.armed,
            landed_state,
            position: e.position,
            velocity: e.velocity,
            attitude: e.attitude,
            euler: euler(e.attitude),
            gyro: e.gyro,
            attitude_target: self.att.target(),
            rangefinder_alt: e.rangefinder_alt,
            position_ok: e.position_ok,
            home: self.home,
            target_position: self.state.target_position(),
            target_altitude: self.state.target_altitude(),
            failsafes: self.fs.active().to_vec(),
            battery_voltage_v: self.battery.0,
            battery_current_a: self.battery.1,
            battery_consumed_mah: self.battery.2,
            battery_remaining_pct: (cap > 0.0)
                .then(|| (100.0 * (1.0 - self.battery.2 / cap)).clamp(0.0, 100.0)),
            motors: self.motors,
            hover_throttle: self.hover,
            pilot: self.pilot,
            mission_current: self.mission.current(),
            mission_count: u16::try_from(self.mission.len() + 1).unwrap_or(u16::MAX),
            prearm_failure: prearm_check(&self.arming_inputs()).err(),
        }
    }

    /// One 400 Hz loop: estimate, failsafes, mode, attitude control, mixer.
    pub fn update(&mut self, input: &SensorInput) -> MotorOutputs {
        let dt = match self.last_update_us {
            Some(t) if input.time_us > t => ((input.time_us - t) as f64 * 1e-6).clamp(0.0005, 0.02),
            _ => 1.0 / f64::from(Self::LOOP_HZ),
        };
        self.last_update_us = Some(input.time_us);
        self.now_us = input.time_us;
        let finite_or = |x: f64, d: f64| if x.is_finite() { x } else { d };
        self.battery = (
            finite_or(input.battery_voltage_v, self.battery.0),
            finite_or(input.battery_current_a, 0.0),
            finite_or(input.battery_consumed_mah, self.battery.2),
        );
        self.est.update(&self.params, input, dt);
        self.estimate = self.est.estimate();
        if !self.armed && self.home.is_none() && self.estimate.position_ok {
            // ArduCopter sets the EKF origin and home once the position estimate is good
            self.home = Some(self.estimate.position);
        }
        if self.armed
            && !self.auto_armed
            && (self.pilot.throttle > 0.0 || (self.params.v(P::AUTO_OPTIONS) as u32) & 2 != 0)
        {
            self.auto_armed = true;
        }
        self.heartbeat();
        self.failsafes(dt);
        self.motors = if self.armed {
            self.fly(dt)
        } else {
            self.att.reset_target(self.estimate.attitude, true);
            self.att.relax_integrators(0.0);
            self.ctl.reset();
            self.land.set_landed(true);
            [0.0; 4]
        };
        self.motors
    }

    fn heartbeat(&mut self) {
        let due = self
            .last_heartbeat_us
            .is_none_or(|t| self.now_us.saturating_sub(t) >= 1_000_000);
        if due {
            self.last_heartbeat_us = Some(self.now_us);
            let hb = self.current_heartbeat();
            self.outgoing.push(hb);
        }
    }

    fn failsafes(&mut self, dt: f64) {
        let inputs = FailsafeInputs {
            now_us: self.now_us,
            battery_v: self.battery.0,
            consumed_mah: self.battery.2,
            armed: self.armed,
            position_ok: self.estimate.position_ok,
            mode_needs_position: self.mode.requires_position()
                || matches!(&self.state, ModeState::Land(l) if l.holds_position()),
            mode_is_manual: matches!(self.mode, Mode::Stabilize | Mode::AltHold),
            last_gcs_us: self.last_gcs_us,
        };
        for (fs, action) in self.fs.update(&self.params, &inputs, dt) {
            self.say(Severity::Critical, fs.describe());
            if !self.armed || self.land.landed() && !self.flying {
                continue;
            }
            let target = match action {
                FailsafeAction::Warn => None,
                FailsafeAction::Land => Some(Mode::Land),
                FailsafeAction::AltHold => Some(Mode::AltHold),
                FailsafeAction::Rtl => {
                    if self.estimate.position_ok && self.home.is_some() {
                        Some(Mode::Rtl)
                    } else {
                        Some(Mode::Land)
                    }
                }
            };
            match target {
                Some(Mode::Land) if self.mode == Mode::Land => {
                    if let (Failsafe::PositionLost, ModeState::Land(l)) = (fs, &mut self.state) {
                        l.release_position();
                    }
                }
                Some(m) if m != self.mode => self.enter_mode(m),
                _ => {}
            }
        }
    }

    fn fly(&mut self, dt: f64) -> MotorOutputs {
        let est = self.estimate;
        let ctx = self.ctx_inputs().ctx(&self.params, &est, dt);
        let mut io = AutoIo {
            mission: &mut self.mission,
            auto_armed: self.auto_armed,
            events: Vec::new(),
        };
        let demand = self.state.run(&ctx, &mut self.ctl, &mut io);
        let events = io.events;
        for e in events {
            self.auto_event(e);
        }
        let lift = self.curve.lift_scale(self.battery_v());
        let spin_arm = self.params.v(P::MOT_SPIN_ARM);
        if demand.ground_idle {
            self.att.reset_target(est.attitude, true);
            self.att.relax_integrators(0.0);
            self.ctl.reset();
            self.land.set_landed(true);
            self.flying = false;
            self.limits = MixLimits {
                throttle_lower: true,
                ..MixLimits::default()
            };
            let since = *self.idle_since_us.get_or_insert(self.now_us);
            let landing_mode = matches!(self.mode, Mode::Land | Mode::Rtl)
                || matches!(&self.state, ModeState::Auto(a) if a.landing());
            let delay = self.params.v(P::DISARM_DELAY);
            let idle_s = self.now_us.saturating_sub(since) as f64 * 1e-6;
            if landing_mode {
                let _ = self.disarm(true, "landed");
                return [0.0; 4];
            }
            if delay > 0.0 && idle_s >= delay {
                let _ = self.disarm(true, "auto-disarm, landed");
                return [0.0; 4];
            }
            return [spin_arm; 4];
        }
        self.idle_since_us = None;
        if !self.flying {
            self.flying = true;
            self.ctl.reset();
        }
        match demand.yaw {
            YawDemand::Rate(r) => {
                self.att
                    .input_angle_and_yaw_rate(&self.att_cfg, demand.roll, demand.pitch, r, dt)
            }
            YawDemand::Heading(h) => {
                self.att
                    .input_angle_and_yaw(&self.att_cfg, demand.roll, demand.pitch, h, dt)
            }
        }
        if self.land.maybe_landed() {
            // touching the ground: keep the rate integrators from winding against it
            self.att.relax_integrators(0.99);
        }
        let rpy = self
            .att
            .run(&self.att_cfg, est.attitude, est.gyro, dt, self.limits);
        let cos_tilt = (est.attitude * DVec3::Z).z;
        let throttle = demand.throttle.max(0.0) / cos_tilt.clamp(0.5, 1.0);
        let (lo, hi) = self.curve.thrust_range(lift);
        let (thrust, limits) = mix(&self.factors, rpy.x, rpy.y, rpy.z, throttle, lo, hi);
        self.limits = limits;
        // land detector
        self.land.update(
            &LandInputs {
                motors_at_lower_limit: limits.throttle_lower,
                accel: est.accel,
                climb_rate: est.velocity.z,
                rangefinder_alt: est.rangefinder_alt,
            },
            dt,
        );
        if self.land.landed() {
            self.flying = false;
        }
        self.learn_hover(demand.throttle, dt);
        thrust.map(|t| self.curve.actuator(t, lift))
    }

    fn auto_event(&mut self, e: AutoEvent) {
        use ::mavlink::dialects::ardupilotmega::MISSION_ITEM_REACHED_DATA;
        match e {
            AutoEvent::Reached(seq) => {
                self.outgoing.push(MavMessage::MISSION_ITEM_REACHED(
                    MISSION_ITEM_REACHED_DATA { seq },
                ));
                self.say(Severity::Info, &format!("Reached command #{seq}"));
            }
            AutoEvent::Current(_) => {
                self.outgoing
                    .push(crate::mission::protocol::mission_current(self));
            }
            AutoEvent::Complete => self.say(Severity::Info, "Mission complete"),
        }
    }

    fn learn_hover(&mut self, throttle: f64, dt: f64) {
        let e = &self.estimate;
        let level = {
            let r = euler(e.attitude);
            r.x.abs() < 5f64.to_radians() && r.y.abs() < 5f64.to_radians()
        };
        if self.params.v(P::MOT_HOVER_LEARN) >= 1.0
            && !self.land.maybe_landed()
            && e.velocity.z.abs() < 0.6
            && e.accel.z.abs() < 0.5
            && level
            && throttle > 0.0
            && !self.limits.throttle_upper
            && !self.limits.throttle_lower
        {
            let k = dt / (dt + HOVER_LEARN_TC_S);
            let info = P::MOT_THST_HOVER.info();
            self.hover = (self.hover + k * (throttle - self.hover)).clamp(info.min, info.max);
            if self.params.v(P::MOT_HOVER_LEARN) >= 2.0 {
                self.params.set_clamped(P::MOT_THST_HOVER, self.hover);
            }
        }
    }
}

/// Why a mode change was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ModeChangeError {
    /// The mode needs a position estimate that is not (yet) available.
    #[error("Mode change to {} failed: requires position", .0.name())]
    NeedsPosition(Mode),
    /// Refused for another reason.
    #[error("Mode change to {} failed: {}", .0.name(), .1)]
    Refused(Mode, &'static str),
}
