//! First-order low-pass filters as ArduPilot's `LowPassFilter` (cut-off in Hz, fixed dt).

use std::f64::consts::PI;

/// Smoothing factor of a first-order low-pass with cut-off `hz` at time step `dt`
/// (`dt / (dt + 1/(2π f))`); 1 when the filter is off (`hz ≤ 0`).
pub fn lowpass_alpha(hz: f64, dt: f64) -> f64 {
    if hz <= 0.0 || dt <= 0.0 {
        1.0
    } else {
        let rc = 1.0 / (2.0 * PI * hz);
        dt / (dt + rc)
    }
}

/// A scalar first-order low-pass filter.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LowPass {
    value: f64,
    initialised: bool,
}

impl LowPass {
    /// Feed `x`; the first sample initialises the state.
    pub fn apply(&mut self, x: f64, hz: f64, dt: f64) -> f64 {
        if !self.initialised {
            self.value = x;
            self.initialised = true;
        } else {
            self.value += lowpass_alpha(hz, dt) * (x - self.value);
        }
        self.value
    }

    /// Current output.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Force the state to `x`.
    pub fn reset(&mut self, x: f64) {
        self.value = x;
        self.initialised = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_reaches_63_percent_after_one_time_constant() {
        let (hz, dt) = (2.0, 1.0 / 4000.0);
        let tau = 1.0 / (2.0 * PI * hz);
        let mut f = LowPass::default();
        f.apply(0.0, hz, dt);
        let steps = (tau / dt).round() as usize;
        let mut y = 0.0;
        for _ in 0..steps {
            y = f.apply(1.0, hz, dt);
        }
        assert!((y - (1.0 - (-1.0f64).exp())).abs() < 0.01, "{y}");
    }
}
