//! RC_CHANNELS_OVERRIDE: ground-station sticks on channels 1–4 (roll, pitch, throttle, yaw),
//! PWM 1000–2000 µs, with ArduCopter's semantics: 0 releases a channel, `u16::MAX` leaves it
//! unchanged, and every override lapses `RC_OVERRIDE_TIME` (3 s) after the last message.
//!
//! The simulated receiver is ArduPilot SITL's with no transmitter, so a released channel
//! returns to its value ([`PilotInput::default`]: sticks centred, throttle low).

use ::mavlink::dialects::ardupilotmega::RC_CHANNELS_OVERRIDE_DATA;

use crate::modes::PilotInput;

/// How long an override holds without a new message, µs (ArduPilot's RC_OVERRIDE_TIME
/// default, 3 s).
pub const OVERRIDE_TIMEOUT_US: u64 = 3_000_000;

/// Lowest PWM accepted, µs (ArduPilot's RC_MIN default range).
pub const PWM_MIN: u16 = 800;
/// Highest PWM accepted, µs.
pub const PWM_MAX: u16 = 2200;

/// What to do with one channel's raw value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelValue {
    /// Keep whatever the channel had (`u16::MAX`).
    Unchanged,
    /// Back to the simulated receiver (0): centred, throttle low.
    Release,
    /// Override with this PWM, µs.
    Pwm(u16),
    /// Out of range: ignored like [`ChannelValue::Unchanged`].
    Invalid,
}

impl ChannelValue {
    /// Classifies a raw channel value.
    pub fn of(raw: u16) -> ChannelValue {
        match raw {
            0 => ChannelValue::Release,
            u16::MAX => ChannelValue::Unchanged,
            v if (PWM_MIN..=PWM_MAX).contains(&v) => ChannelValue::Pwm(v),
            _ => ChannelValue::Invalid,
        }
    }
}

/// PWM → stick in [−1, 1] (1500 centre, ±500 full deflection).
pub fn pwm_to_stick(pwm: u16) -> f64 {
    ((f64::from(pwm) - 1500.0) / 500.0).clamp(-1.0, 1.0)
}

/// PWM → throttle in [0, 1] (1000 low, 2000 high).
pub fn pwm_to_throttle(pwm: u16) -> f64 {
    ((f64::from(pwm) - 1000.0) / 1000.0).clamp(0.0, 1.0)
}

/// The override state: which of channels 1–4 are overridden, and since when.
#[derive(Debug, Clone, Default)]
pub struct RcOverride {
    channels: [Option<u16>; 4],
    last_us: Option<u64>,
}

impl RcOverride {
    /// No channel overridden.
    pub fn new() -> RcOverride {
        RcOverride::default()
    }

    /// Whether any channel is overridden.
    pub fn active(&self) -> bool {
        self.channels.iter().any(Option::is_some)
    }

    /// The overridden PWM of channels 1–4.
    pub fn channels(&self) -> [Option<u16>; 4] {
        self.channels
    }

    /// Applies one RC_CHANNELS_OVERRIDE received at `now_us`; returns the pilot input to
    /// hand the autopilot.
    pub fn apply(&mut self, m: &RC_CHANNELS_OVERRIDE_DATA, now_us: u64) -> PilotInput {
        let raw = [m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw];
        for (slot, r) in self.channels.iter_mut().zip(raw) {
            match ChannelValue::of(r) {
                ChannelValue::Release => *slot = None,
                ChannelValue::Pwm(v) => *slot = Some(v),
                ChannelValue::Unchanged | ChannelValue::Invalid => {}
            }
        }
        self.last_us = Some(now_us);
        self.pilot_input()
    }

    /// Releases everything once [`OVERRIDE_TIMEOUT_US`] has passed since the last message;
    /// returns the receiver's input to hand the autopilot when that happened now.
    pub fn expire(&mut self, now_us: u64) -> Option<PilotInput> {
        let last = self.last_us?;
        if now_us.saturating_sub(last) >= OVERRIDE_TIMEOUT_US && self.active() {
            self.channels = [None; 4];
            self.last_us = None;
            return Some(self.pilot_input());
        }
        None
    }

    /// The sticks the overrides amount to (the receiver's where a channel is not overridden).
    pub fn pilot_input(&self) -> PilotInput {
        let n = PilotInput::default();
        let [roll, pitch, throttle, yaw] = self.channels;
        PilotInput {
            roll: roll.map_or(n.roll, pwm_to_stick),
            pitch: pitch.map_or(n.pitch, pwm_to_stick),
            throttle: throttle.map_or(n.throttle, pwm_to_throttle),
            yaw: yaw.map_or(n.yaw, pwm_to_stick),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(ch: [u16; 4]) -> RC_CHANNELS_OVERRIDE_DATA {
        RC_CHANNELS_OVERRIDE_DATA {
            chan1_raw: ch[0],
            chan2_raw: ch[1],
            chan3_raw: ch[2],
            chan4_raw: ch[3],
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }
    }

    #[test]
    fn pwm_maps_to_sticks() {
        assert_eq!(pwm_to_stick(1500), 0.0);
        assert_eq!(pwm_to_stick(2000), 1.0);
        assert_eq!(pwm_to_stick(1250), -0.5);
        assert_eq!(pwm_to_throttle(1000), 0.0);
        assert_eq!(pwm_to_throttle(1700), 0.7);
        assert_eq!(pwm_to_throttle(2200), 1.0);
    }

    #[test]
    fn zero_releases_max_keeps_and_timeout_lapses() {
        let mut rc = RcOverride::new();
        let p = rc.apply(&msg([2000, 1500, 1200, 1000]), 0);
        assert_eq!(p.roll, 1.0);
        assert!((p.throttle - 0.2).abs() < 1e-12);
        assert_eq!(p.yaw, -1.0);
        // keep roll, release throttle
        let p = rc.apply(&msg([u16::MAX, u16::MAX, 0, u16::MAX]), 1_000_000);
        assert_eq!(p.roll, 1.0);
        assert_eq!(
            p.throttle, 0.0,
            "released: back to the receiver's throttle low"
        );
        assert_eq!(rc.expire(3_999_999), None);
        let p = rc.expire(4_000_000);
        assert_eq!(p, Some(PilotInput::default()));
        assert!(!rc.active());
        assert_eq!(rc.expire(10_000_000), None, "expires once");
    }

    #[test]
    fn out_of_range_values_are_ignored() {
        let mut rc = RcOverride::new();
        let p = rc.apply(&msg([5, 60000, 2500, 1]), 0);
        assert_eq!(p, PilotInput::default());
        assert!(!rc.active());
    }
}
