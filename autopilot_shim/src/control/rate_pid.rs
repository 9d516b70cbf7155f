//! A rate PID per axis, as ArduPilot's `AC_PID`: target, error and derivative filters,
//! feed-forward, and an integrator that is clamped to IMAX and only unwinds while the output
//! is saturated.

use super::filter::lowpass_alpha;

/// Gains and filter cut-offs of one [`RatePid`] (the `ATC_RAT_xxx_*` parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain.
    pub p: f64,
    /// Integral gain (per second).
    pub i: f64,
    /// Derivative gain (seconds).
    pub d: f64,
    /// Feed-forward gain on the filtered target.
    pub ff: f64,
    /// Integrator magnitude limit.
    pub imax: f64,
    /// Target filter cut-off, Hz (0 = off).
    pub fltt_hz: f64,
    /// Error filter cut-off, Hz (0 = off).
    pub flte_hz: f64,
    /// Derivative filter cut-off, Hz (0 = off).
    pub fltd_hz: f64,
}

/// State of one PID loop.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RatePid {
    target: f64,
    error: f64,
    derivative: f64,
    integrator: f64,
    initialised: bool,
}

impl RatePid {
    /// One update: returns P + I + D + FF for `target` and `measurement` after `dt` seconds.
    ///
    /// `limit` says the actuator saturated last loop: the integrator may then only shrink.
    pub fn update(
        &mut self,
        g: &PidGains,
        target: f64,
        measurement: f64,
        dt: f64,
        limit: bool,
    ) -> f64 {
        if !target.is_finite() || !measurement.is_finite() || dt <= 0.0 {
            return self.integrator;
        }
        if !self.initialised {
            self.target = target;
            self.error = target - measurement;
            self.derivative = 0.0;
            self.initialised = true;
        } else {
            let last_error = self.error;
            self.target += lowpass_alpha(g.fltt_hz, dt) * (target - self.target);
            self.error += lowpass_alpha(g.flte_hz, dt) * ((self.target - measurement) - self.error);
            let d_new = (self.error - last_error) / dt;
            self.derivative += lowpass_alpha(g.fltd_hz, dt) * (d_new - self.derivative);
        }
        let di = self.error * g.i * dt;
        if !limit || (self.integrator > 0.0 && di < 0.0) || (self.integrator < 0.0 && di > 0.0) {
            self.integrator = (self.integrator + di).clamp(-g.imax, g.imax);
        }
        self.error * g.p + self.integrator + self.derivative * g.d + self.target * g.ff
    }

    /// Current integrator.
    pub fn integrator(&self) -> f64 {
        self.integrator
    }

    /// Decay the integrator towards zero (used on the ground, as `relax_attitude_controllers`).
    pub fn relax(&mut self, factor: f64) {
        self.integrator *= factor.clamp(0.0, 1.0);
    }

    /// Forget all state (filters restart from the next sample).
    pub fn reset(&mut self) {
        *self = RatePid::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> PidGains {
        PidGains {
            p: 0.1,
            i: 0.2,
            d: 0.0,
            ff: 0.0,
            imax: 0.5,
            fltt_hz: 0.0,
            flte_hz: 0.0,
            fltd_hz: 0.0,
        }
    }

    #[test]
    fn constant_error_gives_p_plus_ramping_i() {
        let g = gains();
        let mut pid = RatePid::default();
        let dt = 0.0025;
        let mut out = 0.0;
        for _ in 0..400 {
            out = pid.update(&g, 1.0, 0.0, dt, false);
        }
        // after 1 s: P = 0.1, I = 0.2·1·1 s
        assert!((out - 0.3).abs() < 1e-9, "{out}");
    }

    #[test]
    fn integrator_is_clamped_and_frozen_when_limited() {
        let g = gains();
        let mut pid = RatePid::default();
        for _ in 0..40_000 {
            pid.update(&g, 1.0, 0.0, 0.0025, false);
        }
        assert!((pid.integrator() - 0.5).abs() < 1e-12);
        let mut frozen = RatePid::default();
        for _ in 0..400 {
            frozen.update(&g, 1.0, 0.0, 0.0025, true);
        }
        assert_eq!(frozen.integrator(), 0.0);
    }

    #[test]
    fn derivative_of_a_ramp_is_its_slope() {
        let g = PidGains {
            p: 0.0,
            i: 0.0,
            d: 1.0,
            ..gains()
        };
        let mut pid = RatePid::default();
        let dt = 0.0025;
        let mut out = 0.0;
        for k in 0..100 {
            out = pid.update(&g, 0.0, -(k as f64) * dt * 2.0, dt, false);
        }
        assert!((out - 2.0).abs() < 1e-9, "{out}");
    }
}
