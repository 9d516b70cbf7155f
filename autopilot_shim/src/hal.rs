//! Hardware abstraction: what the sensors deliver each loop and what goes to the ESCs.
//!
//! These types mirror the plant's sensor suite field by field, the way a HIL rig copies
//! sensor packets into a flight controller. Frames: world ENU (z up), body FLU.

/// A position/velocity fix (a GNSS receiver or a motion-capture system).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFix {
    /// Position in metres, ENU, relative to the world origin.
    pub position_m: [f64; 3],
    /// Velocity in m/s, ENU.
    pub velocity_mps: [f64; 3],
    /// Autopilot time at which the measurement was valid (fixes arrive late).
    pub measured_at_us: u64,
}

/// Everything the autopilot reads in one 400 Hz loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorInput {
    /// Autopilot time in microseconds; the only clock the autopilot ever reads.
    pub time_us: u64,
    /// Body rates, rad/s, FLU.
    pub gyro_rps: [f64; 3],
    /// Specific force, m/s², FLU (+9.81 on z at rest, level).
    pub accel_mps2: [f64; 3],
    /// A new barometric altitude sample this tick (metres above home), if any.
    pub baro_altitude_m: Option<f64>,
    /// A new position fix this tick, if any.
    pub position_fix: Option<PositionFix>,
    /// Range along body −z in metres (valid 0.15–6 m), `None` when there is no reading.
    pub rangefinder_m: Option<f64>,
    /// Battery terminal voltage, V.
    pub battery_voltage_v: f64,
    /// Battery current, A.
    pub battery_current_a: f64,
    /// Charge drawn so far, mAh.
    pub battery_consumed_mah: f64,
}

impl SensorInput {
    /// A level vehicle at rest on the ground at the origin with a fresh fix and baro sample.
    ///
    /// Handy for tests and examples.
    pub fn at_rest(time_us: u64, battery_voltage_v: f64) -> SensorInput {
        SensorInput {
            time_us,
            gyro_rps: [0.0; 3],
            accel_mps2: [0.0, 0.0, GRAVITY_MPS2],
            baro_altitude_m: Some(0.0),
            position_fix: Some(PositionFix {
                position_m: [0.0; 3],
                velocity_mps: [0.0; 3],
                measured_at_us: time_us,
            }),
            rangefinder_m: None,
            battery_voltage_v,
            battery_current_a: 0.5,
            battery_consumed_mah: 0.0,
        }
    }
}

/// ESC commands in [0, 1]; index 0..3 = motors 1..4 in ArduCopter's quad-X order.
pub type MotorOutputs = [f64; 4];

/// Standard gravity used throughout the autopilot, m/s².
pub const GRAVITY_MPS2: f64 = 9.80665;
