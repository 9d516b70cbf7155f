//! Failsafes: battery (low and critical), position estimate lost, GCS/companion silent.
//!
//! * Battery: voltage (1 Hz low-pass) below `BATT_LOW_VOLT` for `BATT_LOW_TIMER` s, or
//!   remaining capacity (`BATT_CAPACITY` − consumed) below `BATT_LOW_MAH` → `BATT_FS_LOW_ACT`
//!   (0 warn, 1 LAND, 2 RTL); the same with `BATT_CRT_VOLT` and `BATT_FS_CRT_ACT`.
//! * Position lost: no fix for [`crate::estimator::FIX_TIMEOUT_S`] while flying a mode that
//!   needs one (or LAND with a position hold) → `FS_EKF_ACTION` (1 LAND in place, 2 ALT_HOLD,
//!   3 LAND even from STABILIZE).
//! * GCS silent: no message from another system for `FS_GCS_TIMEOUT` s after one was heard →
//!   `FS_GCS_ENABLE` (0 off, 1–3 RTL, 4–5 LAND).

use crate::params::{Params, P};

/// Failsafe kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Failsafe {
    /// Battery low.
    BatteryLow,
    /// Battery critical.
    BatteryCritical,
    /// Position estimate lost.
    PositionLost,
    /// GCS/companion silent.
    GcsLost,
}

impl Failsafe {
    /// Text for STATUSTEXT.
    pub fn describe(self) -> &'static str {
        match self {
            Failsafe::BatteryLow => "Battery failsafe: low",
            Failsafe::BatteryCritical => "Battery failsafe: critical",
            Failsafe::PositionLost => "EKF failsafe: position lost",
            Failsafe::GcsLost => "GCS failsafe: link lost",
        }
    }
}

/// What to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailsafeAction {
    /// Only report.
    Warn,
    /// Switch to LAND.
    Land,
    /// Switch to RTL.
    Rtl,
    /// Switch to ALT_HOLD.
    AltHold,
}

/// Inputs of one failsafe check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailsafeInputs {
    /// Now, µs.
    pub now_us: u64,
    /// Battery voltage (raw), V.
    pub battery_v: f64,
    /// Consumed charge, mAh.
    pub consumed_mah: f64,
    /// Armed.
    pub armed: bool,
    /// The position estimate is usable.
    pub position_ok: bool,
    /// The mode uses the position estimate.
    pub mode_needs_position: bool,
    /// The mode is STABILIZE (manual).
    pub mode_is_manual: bool,
    /// Last message from another MAVLink system, µs.
    pub last_gcs_us: Option<u64>,
}

/// Failsafe state machine.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FailsafeState {
    volt_filt: Option<f64>,
    low_since_us: Option<u64>,
    crit_since_us: Option<u64>,
    active: Vec<Failsafe>,
}

impl FailsafeState {
    /// Filtered battery voltage, V (the raw value before the first sample).
    pub fn battery_voltage(&self) -> Option<f64> {
        self.volt_filt
    }

    /// Currently active failsafes.
    pub fn active(&self) -> &[Failsafe] {
        &self.active
    }

    /// Whether `f` is active.
    pub fn is_active(&self, f: Failsafe) -> bool {
        self.active.contains(&f)
    }

    /// Clear the conditions that reset on disarm (battery failsafes stay).
    pub fn on_disarm(&mut self) {
        self.active
            .retain(|f| matches!(f, Failsafe::BatteryLow | Failsafe::BatteryCritical));
    }

    /// One check; returns newly triggered failsafes with their action.
    pub fn update(
        &mut self,
        p: &Params,
        i: &FailsafeInputs,
        dt: f64,
    ) -> Vec<(Failsafe, FailsafeAction)> {
        let mut new = Vec::new();
        if i.battery_v.is_finite() && i.battery_v > 0.0 {
            let a = crate::control::filter::lowpass_alpha(1.0, dt);
            let v = self.volt_filt.get_or_insert(i.battery_v);
            *v += a * (i.battery_v - *v);
        }
        let v = self.volt_filt.unwrap_or(f64::INFINITY);
        let timer_us = (p.v(P::BATT_LOW_TIMER) * 1e6) as u64;
        let remaining = p.v(P::BATT_CAPACITY) - i.consumed_mah;
        let low_mah = p.v(P::BATT_LOW_MAH) > 0.0
            && p.v(P::BATT_CAPACITY) > 0.0
            && remaining < p.v(P::BATT_LOW_MAH);
        let low_v = timed(
            &mut self.low_since_us,
            v < p.v(P::BATT_LOW_VOLT),
            i.now_us,
            timer_us,
        );
        let crit_v = timed(
            &mut self.crit_since_us,
            v < p.v(P::BATT_CRT_VOLT),
            i.now_us,
            timer_us,
        );
        let batt_action = |x: f64| match x.round() as i64 {
            1 => FailsafeAction::Land,
            2 => FailsafeAction::Rtl,
            _ => FailsafeAction::Warn,
        };
        if crit_v && !self.is_active(Failsafe::BatteryCritical) {
            self.active.push(Failsafe::BatteryCritical);
            new.push((
                Failsafe::BatteryCritical,
                batt_action(p.v(P::BATT_FS_CRT_ACT)),
            ));
        }
        if (low_v || low_mah) && !self.is_active(Failsafe::BatteryLow) {
            self.active.push(Failsafe::BatteryLow);
            new.push((Failsafe::BatteryLow, batt_action(p.v(P::BATT_FS_LOW_ACT))));
        }
        // position
        let ekf_action = p.v(P::FS_EKF_ACTION).round() as i64;
        let pos_lost = i.armed
            && !i.position_ok
            && (i.mode_needs_position || (ekf_action == 3 && i.mode_is_manual));
        if pos_lost && !self.is_active(Failsafe::PositionLost) {
            self.active.push(Failsafe::PositionLost);
            let act = if ekf_action == 2 {
                FailsafeAction::AltHold
            } else {
                FailsafeAction::Land
            };
            new.push((Failsafe::PositionLost, act));
        } else if i.position_ok {
            self.active.retain(|f| *f != Failsafe::PositionLost);
        }
        // GCS
        let gcs_en = p.v(P::FS_GCS_ENABLE).round() as i64;
        let silent = i
            .last_gcs_us
            .is_some_and(|t| i.now_us.saturating_sub(t) as f64 * 1e-6 > p.v(P::FS_GCS_TIMEOUT));
        if i.armed && gcs_en > 0 && silent {
            if !self.is_active(Failsafe::GcsLost) {
                self.active.push(Failsafe::GcsLost);
                let act = if gcs_en >= 4 {
                    FailsafeAction::Land
                } else {
                    FailsafeAction::Rtl
                };
                new.push((Failsafe::GcsLost, act));
            }
        } else if !silent {
            self.active.retain(|f| *f != Failsafe::GcsLost);
        }
        new
    }
}

fn timed(since: &mut Option<u64>, cond: bool, now: u64, need_us: u64) -> bool {
    if cond {
        let t0 = *since.get_or_insert(now);
        now.saturating_sub(t0) >= need_us
    } else {
        *since = None;
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(now_us: u64, v: f64) -> FailsafeInputs {
        FailsafeInputs {
            now_us,
            battery_v: v,
            consumed_mah: 0.0,
            armed: true,
            position_ok: true,
            mode_needs_position: true,
            mode_is_manual: false,
            last_gcs_us: None,
        }
    }

    #[test]
    fn low_voltage_must_persist_for_the_timer() {
        let p = Params::defaults();
        let mut fs = FailsafeState::default();
        let dt = 0.0025;
        let mut fired_at = None;
        for k in 0..(400 * 20) {
            let t = k as u64 * 2500;
            let v = if k < 400 { 12.0 } else { 10.0 };
            let new = fs.update(&p, &inputs(t, v), dt);
            if new
                .iter()
                .any(|(f, a)| *f == Failsafe::BatteryLow && *a == FailsafeAction::Land)
            {
                fired_at = Some(t as f64 * 1e-6);
            }
        }
        let t = fired_at.expect("low-battery failsafe");
        // the 1 Hz filter crosses 10.5 V ≈ 0.23 s after the drop, then 10 s of timer
        assert!(t > 11.0 && t < 11.5, "{t}");
    }

    #[test]
    fn gcs_failsafe_only_after_contact_and_when_enabled() {
        let mut p = Params::defaults();
        let mut fs = FailsafeState::default();
        let mut i = inputs(60_000_000, 12.0);
        assert!(fs.update(&p, &i, 0.0025).is_empty());
        i.last_gcs_us = Some(0);
        assert!(fs.update(&p, &i, 0.0025).is_empty(), "disabled by default");
        p.set("FS_GCS_ENABLE", 5.0).unwrap();
        let new = fs.update(&p, &i, 0.0025);
        assert_eq!(new, vec![(Failsafe::GcsLost, FailsafeAction::Land)]);
    }
}
