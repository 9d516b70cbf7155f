//! A 3S LiPo: open-circuit voltage from state of charge, ohmic sag under current, and
//! capacity drain.
//!
//! V_loaded = OCV(soc) − I·R, with the load given as electrical power P (motors + avionics):
//! I = P / V_loaded, so V solves V² − OCV·V + P·R = 0, V = (OCV + √(OCV² − 4PR)) / 2 (when
//! the discriminant goes negative the pack cannot deliver P and V collapses to OCV/2).
//! consumed_mAh integrates I; soc = 1 − consumed / capacity (clamped at 0). OCV per cell is
//! a piecewise-linear LiPo discharge curve, 4.20 V full to 3.30 V empty.
//!
//! ```
//! let p = sim::plant::BatteryParams::default();
//! assert!((sim::plant::battery::open_circuit_voltage(&p, 1.0) - 12.6).abs() < 1e-12);
//! ```

use serde::{Deserialize, Serialize};

use super::validate::{self, ParamError};

/// Battery parameters. `Default` is the thesis's 3S 4000 mAh pack.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatteryParams {
    /// Cells in series (3).
    pub cells: u32,
    /// Capacity, mAh (4000).
    pub capacity_mah: f64,
    /// Pack internal resistance including wiring, Ω (0.03).
    pub internal_resistance_ohm: f64,
    /// State of charge at the start, 0..1 (1 = full).
    pub initial_charge_fraction: f64,
}

impl Default for BatteryParams {
    fn default() -> Self {
        BatteryParams {
            cells: 3,
            capacity_mah: 4000.0,
            internal_resistance_ohm: 0.03,
            initial_charge_fraction: 1.0,
        }
    }
}

impl BatteryParams {
    /// Checks every field; `prefix` is prepended to the field name.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        if !(1..=14).contains(&self.cells) {
            return Err(ParamError::new(
                format!("{prefix}.cells"),
                "expected 1 to 14 cells",
            ));
        }
        validate::in_range(prefix, "capacity_mah", self.capacity_mah, 1.0, 1e7)?;
        validate::in_range(
            prefix,
            "internal_resistance_ohm",
            self.internal_resistance_ohm,
            0.0,
            10.0,
        )?;
        validate::in_range(
            prefix,
            "initial_charge_fraction",
            self.initial_charge_fraction,
            0.0,
            1.0,
        )
    }
}

/// LiPo open-circuit cell voltage at state of charge 0, 0.05, 0.1, …, 1.0 (0.1 steps after
/// 0.1).
const OCV_TABLE: [(f64, f64); 12] = [
    (0.0, 3.30),
    (0.05, 3.55),
    (0.1, 3.65),
    (0.2, 3.72),
    (0.3, 3.76),
    (0.4, 3.79),
    (0.5, 3.82),
    (0.6, 3.86),
    (0.7, 3.92),
    (0.8, 4.00),
    (0.9, 4.08),
    (1.0, 4.20),
];

/// Open-circuit pack voltage at state of charge `soc` (clamped to [0, 1]).
pub fn open_circuit_voltage(p: &BatteryParams, soc: f64) -> f64 {
    let s = if soc.is_nan() {
        0.0
    } else {
        soc.clamp(0.0, 1.0)
    };
    let mut cell = OCV_TABLE[OCV_TABLE.len() - 1].1;
    for w in OCV_TABLE.windows(2) {
        let ((s0, v0), (s1, v1)) = (w[0], w[1]);
        if s <= s1 {
            cell = v0 + (v1 - v0) * (s - s0) / (s1 - s0);
            break;
        }
    }
    cell * p.cells as f64
}

/// What the battery is doing now.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatteryState {
    /// Terminal voltage under the present load, V.
    pub voltage_v: f64,
    /// Current drawn, A.
    pub current_a: f64,
    /// Charge drawn since the start, mAh.
    pub consumed_mah: f64,
    /// Remaining charge as a fraction of capacity, 0..1.
    pub remaining_fraction: f64,
    /// Open-circuit voltage at the present state of charge, V.
    pub open_circuit_voltage_v: f64,
}

/// The battery model.
#[derive(Debug, Clone)]
pub struct Battery {
    params: BatteryParams,
    consumed_mah: f64,
    state: BatteryState,
}

impl Battery {
    /// A battery at its initial charge, unloaded.
    pub fn new(params: &BatteryParams) -> Battery {
        let consumed_mah = (1.0 - params.initial_charge_fraction) * params.capacity_mah;
        let mut b = Battery {
            params: params.clone(),
            consumed_mah,
            state: BatteryState {
                voltage_v: 0.0,
                current_a: 0.0,
                consumed_mah: 0.0,
                remaining_fraction: 0.0,
                open_circuit_voltage_v: 0.0,
            },
        };
        b.solve(0.0);
        b
    }

    fn soc(&self) -> f64 {
        (1.0 - self.consumed_mah / self.params.capacity_mah).max(0.0)
    }

    fn solve(&mut self, power_w: f64) {
        let soc = self.soc();
        let ocv = open_circuit_voltage(&self.params, soc);
        let r = self.params.internal_resistance_ohm;
        let p = power_w.max(0.0);
        let disc = ocv * ocv - 4.0 * p * r;
        let v = if disc >= 0.0 {
            0.5 * (ocv + disc.sqrt())
        } else {
            0.5 * ocv
        };
        let i = if v > 0.0 { p / v } else { 0.0 };
        self.state = BatteryState {
            voltage_v: v,
            current_a: i,
            consumed_mah: self.consumed_mah
                - (1.0 - self.params.initial_charge_fraction) * self.params.capacity_mah,
            remaining_fraction: soc,
            open_circuit_voltage_v: ocv,
        };
    }

    /// Draws electrical power `power_w` for `dt` seconds: solves the loaded voltage and
    /// current, then drains the charge.
    #[inline]
    pub fn update(&mut self, power_w: f64, dt: f64) {
        self.solve(power_w);
        self.consumed_mah += self.state.current_a * dt / 3.6;
        self.state.consumed_mah = self.consumed_mah
            - (1.0 - self.params.initial_charge_fraction) * self.params.capacity_mah;
        self.state.remaining_fraction = self.soc();
    }

    /// The present state.
    pub fn state(&self) -> BatteryState {
        self.state
    }
}

/// Electrical power drawn by one rotor producing thrust `t` N: momentum-theory induced
/// power T^1.5 / √(2ρA), divided by the figure of merit and the drive efficiency.
#[inline]
pub fn rotor_power_w(t: f64, prop_radius_m: f64, rho: f64, fom: f64, eff: f64) -> f64 {
    let area = std::f64::consts::PI * prop_radius_m * prop_radius_m;
    let t = t.max(0.0);
    t * t.sqrt() / ((2.0 * rho * area).sqrt() * fom * eff)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ocv_is_monotonic() {
        let p = BatteryParams::default();
        let mut last = 0.0;
        for i in 0..=100 {
            let v = open_circuit_voltage(&p, i as f64 / 100.0);
            assert!(v >= last);
            last = v;
        }
        assert!((open_circuit_voltage(&p, 0.0) - 9.9).abs() < 1e-12);
    }

    #[test]
    fn hover_power_is_plausible() {
        // 2.4 kg on four 10" props: a few hundred watts (≈ 7 g/W).
        let t = 2.4 * 9.80665 / 4.0;
        let p = 4.0 * rotor_power_w(t, 0.127, 1.225, 0.6, 0.75);
        assert!((250.0..450.0).contains(&p), "{p}");
    }
}
