//! The parameter table: every tunable with its ArduCopter name, default, unit and range.
//!
//! Values are in ArduCopter's own units (centidegrees, cm/s, …) so that a `.parm` file from
//! a real vehicle means the same thing here; the code converts to SI where it reads them.

/// Metadata of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamInfo {
    /// ArduCopter name, at most 16 characters.
    pub name: &'static str,
    /// Default value.
    pub default: f64,
    /// Unit as ArduPilot documents it ("" for dimensionless).
    pub unit: &'static str,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// One-line description.
    pub description: &'static str,
}

macro_rules! param_table {
    ($( $id:ident = ($def:expr, $unit:literal, $min:expr, $max:expr, $desc:literal) ),* $(,)?) => {
        /// Index of a parameter in [`TABLE`]; the variant name is the ArduCopter name.
        #[allow(non_camel_case_types, missing_docs)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(usize)]
        pub enum P { $( $id ),* }

        /// All parameters, in the order of [`P`].
        pub static TABLE: &[ParamInfo] = &[
            $( ParamInfo { name: stringify!($id), default: $def, unit: $unit, min: $min,
                           max: $max, description: $desc } ),*
        ];
    };
}

param_table! {
    // --- attitude controller (AC_AttitudeControl) ---
    ATC_INPUT_TC = (0.15, "s", 0.0, 1.0, "Attitude control input time constant (input shaping)"),
    ATC_ANG_RLL_P = (4.5, "", 0.0, 12.0, "Roll angle P: angle error to desired roll rate"),
    ATC_ANG_PIT_P = (4.5, "", 0.0, 12.0, "Pitch angle P: angle error to desired pitch rate"),
    ATC_ANG_YAW_P = (4.5, "", 0.0, 12.0, "Yaw angle P: angle error to desired yaw rate"),
    ATC_ANG_RLL_I = (0.0, "", 0.0, 10.0, "Roll angle I (ArduCopter 2.x STB_RLL_I): integral of the angle error added to the desired roll rate"),
    ATC_ANG_PIT_I = (0.0, "", 0.0, 10.0, "Pitch angle I (STB_PIT_I)"),
    ATC_ANG_YAW_I = (0.0, "", 0.0, 10.0, "Yaw angle I (STB_YAW_I)"),
    ATC_ANG_RLL_IMAX = (8.0, "deg/s", 0.0, 90.0, "Roll angle I limit, as a rate (STB_RLL_IMAX / 100)"),
    ATC_ANG_PIT_IMAX = (8.0, "deg/s", 0.0, 90.0, "Pitch angle I limit (STB_PIT_IMAX / 100)"),
    ATC_ANG_YAW_IMAX = (8.0, "deg/s", 0.0, 90.0, "Yaw angle I limit (STB_YAW_IMAX / 100)"),
    ATC_ACCEL_R_MAX = (110000.0, "cdeg/s/s", 0.0, 180000.0, "Roll acceleration limit of input shaping"),
    ATC_ACCEL_P_MAX = (110000.0, "cdeg/s/s", 0.0, 180000.0, "Pitch acceleration limit of input shaping"),
    ATC_ACCEL_Y_MAX = (27000.0, "cdeg/s/s", 0.0, 72000.0, "Yaw acceleration limit of input shaping"),
    ATC_RATE_FF_ENAB = (1.0, "", 0.0, 1.0, "Use input shaping and rate feed-forward (1) or step the target (0)"),
    ATC_RAT_RLL_P = (0.135, "", 0.0, 1.0, "Roll rate P"),
    ATC_RAT_RLL_I = (0.135, "", 0.0, 2.0, "Roll rate I"),
    ATC_RAT_RLL_D = (0.0036, "", 0.0, 0.05, "Roll rate D"),
    ATC_RAT_RLL_FF = (0.0, "", 0.0, 0.5, "Roll rate feed-forward"),
    ATC_RAT_RLL_IMAX = (0.5, "", 0.0, 1.0, "Roll rate integrator limit"),
    ATC_RAT_RLL_FLTT = (20.0, "Hz", 0.0, 200.0, "Roll rate target filter (0 = off)"),
    ATC_RAT_RLL_FLTE = (0.0, "Hz", 0.0, 200.0, "Roll rate error filter (0 = off)"),
    ATC_RAT_RLL_FLTD = (20.0, "Hz", 0.0, 200.0, "Roll rate derivative filter (0 = off)"),
    ATC_RAT_PIT_P = (0.135, "", 0.0, 1.0, "Pitch rate P"),
    ATC_RAT_PIT_I = (0.135, "", 0.0, 2.0, "Pitch rate I"),
    ATC_RAT_PIT_D = (0.0036, "", 0.0, 0.05, "Pitch rate D"),
    ATC_RAT_PIT_FF = (0.0, "", 0.0, 0.5, "Pitch rate feed-forward"),
    ATC_RAT_PIT_IMAX = (0.5, "", 0.0, 1.0, "Pitch rate integrator limit"),
    ATC_RAT_PIT_FLTT = (20.0, "Hz", 0.0, 200.0, "Pitch rate target filter (0 = off)"),
    ATC_RAT_PIT_FLTE = (0.0, "Hz", 0.0, 200.0, "Pitch rate error filter (0 = off)"),
    ATC_RAT_PIT_FLTD = (20.0, "Hz", 0.0, 200.0, "Pitch rate derivative filter (0 = off)"),
    ATC_RAT_YAW_P = (0.18, "", 0.0, 2.5, "Yaw rate P"),
    ATC_RAT_YAW_I = (0.018, "", 0.0, 1.0, "Yaw rate I"),
    ATC_RAT_YAW_D = (0.0, "", 0.0, 0.05, "Yaw rate D"),
    ATC_RAT_YAW_FF = (0.0, "", 0.0, 0.5, "Yaw rate feed-forward"),
    ATC_RAT_YAW_IMAX = (0.5, "", 0.0, 1.0, "Yaw rate integrator limit"),
    ATC_RAT_YAW_FLTT = (20.0, "Hz", 0.0, 200.0, "Yaw rate target filter (0 = off)"),
    ATC_RAT_YAW_FLTE = (2.5, "Hz", 0.0, 200.0, "Yaw rate error filter (0 = off)"),
    ATC_RAT_YAW_FLTD = (0.0, "Hz", 0.0, 200.0, "Yaw rate derivative filter (0 = off)"),
    ANGLE_MAX = (3000.0, "cdeg", 1000.0, 8000.0, "Maximum lean angle in all modes"),
    // --- motors (AP_Motors) ---
    MOT_THST_EXPO = (0.65, "", -1.0, 1.0, "Thrust curve expo: thrust ~ (1-e)a + e a^2"),
    MOT_THST_HOVER = (0.35, "", 0.125, 0.6875, "Hover thrust (0..1 of full thrust); learned in flight"),
    MOT_HOVER_LEARN = (2.0, "", 0.0, 2.0, "Hover thrust learning: 0 off, 1 learn, 2 learn and save"),
    MOT_SPIN_ARM = (0.10, "", 0.0, 0.2, "Actuator when armed and idle"),
    MOT_SPIN_MIN = (0.15, "", 0.0, 0.3, "Lowest actuator in flight"),
    MOT_SPIN_MAX = (0.95, "", 0.9, 1.0, "Highest actuator"),
    MOT_BAT_VOLT_MAX = (12.6, "V", 0.0, 100.0, "Battery voltage of full thrust for compensation (0 = off)"),
    MOT_BAT_VOLT_MIN = (9.9, "V", 0.0, 100.0, "Lowest voltage used by compensation"),
    MOT_YAW_HEADROOM = (200.0, "PWM", 0.0, 500.0, "Throttle range kept for yaw (of 1000)"),
    ATC_TORQUE_SCL = (1.0, "", 0.05, 20.0, "Multiplier on rate-PID outputs for this airframe (see control::airframe)"),
    // --- position controller (AC_PosControl) ---
    PSC_POSXY_P = (1.0, "", 0.0, 2.0, "Horizontal position P: error to velocity"),
    PSC_VELXY_P = (2.0, "", 0.0, 6.0, "Horizontal velocity P: error to acceleration"),
    PSC_VELXY_I = (1.0, "", 0.0, 3.0, "Horizontal velocity I"),
    PSC_VELXY_D = (0.5, "", 0.0, 2.0, "Horizontal velocity D"),
    PSC_VELXY_IMAX = (1000.0, "cm/s/s", 0.0, 4500.0, "Horizontal velocity integrator limit"),
    PSC_VELXY_FLTE = (5.0, "Hz", 0.0, 100.0, "Horizontal velocity error filter"),
    PSC_VELXY_FLTD = (5.0, "Hz", 0.0, 100.0, "Horizontal velocity derivative filter"),
    PSC_POSZ_P = (1.0, "", 0.0, 3.0, "Vertical position P: error to climb rate"),
    PSC_VELZ_P = (5.0, "", 0.0, 8.0, "Vertical velocity P: error to acceleration"),
    PSC_VELZ_I = (0.0, "", 0.0, 10.0, "Vertical velocity I"),
    PSC_ACCZ_P = (0.5, "", 0.0, 1.5, "Vertical acceleration P: error (cm/s/s) to throttle (permille)"),
    PSC_ACCZ_I = (1.0, "", 0.0, 3.0, "Vertical acceleration I"),
    PSC_ACCZ_D = (0.0, "", 0.0, 0.4, "Vertical acceleration D"),
    PSC_ACCZ_IMAX = (800.0, "d%", 0.0, 1000.0, "Vertical acceleration integrator limit (permille)"),
    PSC_ACCZ_FLTE = (20.0, "Hz", 0.0, 100.0, "Vertical acceleration error filter"),
    WPNAV_SPEED = (1000.0, "cm/s", 20.0, 2000.0, "Horizontal speed of GUIDED/RTL legs"),
    WPNAV_SPEED_UP = (250.0, "cm/s", 10.0, 1000.0, "Climb speed of GUIDED/RTL"),
    WPNAV_SPEED_DN = (150.0, "cm/s", 10.0, 500.0, "Descent speed of GUIDED/RTL"),
    WPNAV_ACCEL = (250.0, "cm/s/s", 50.0, 500.0, "Horizontal acceleration of GUIDED/RTL legs"),
    WPNAV_ACCEL_Z = (100.0, "cm/s/s", 50.0, 500.0, "Vertical acceleration of GUIDED/RTL/LAND"),
    LOIT_SPEED = (1250.0, "cm/s", 20.0, 3500.0, "LOITER maximum horizontal speed"),
    LOIT_ACC_MAX = (500.0, "cm/s/s", 100.0, 981.0, "LOITER maximum acceleration"),
    PILOT_SPEED_UP = (250.0, "cm/s", 50.0, 500.0, "ALT_HOLD/LOITER maximum climb rate"),
    PILOT_SPEED_DN = (0.0, "cm/s", 0.0, 500.0, "ALT_HOLD/LOITER maximum descent rate (0 = PILOT_SPEED_UP)"),
    PILOT_ACCEL_Z = (250.0, "cm/s/s", 50.0, 500.0, "Pilot vertical acceleration"),
    PILOT_Y_RATE = (202.5, "deg/s", 1.0, 500.0, "Yaw rate at full yaw stick"),
    THR_DZ = (100.0, "PWM", 0.0, 300.0, "Throttle dead zone around mid stick (of 1000)"),
    // --- modes ---
    LAND_SPEED = (50.0, "cm/s", 30.0, 200.0, "Final descent speed of LAND"),
    LAND_SPEED_HIGH = (0.0, "cm/s", 0.0, 500.0, "Descent speed above LAND_ALT_LOW (0 = WPNAV_SPEED_DN)"),
    LAND_ALT_LOW = (1000.0, "cm", 100.0, 10000.0, "Altitude below which LAND slows to LAND_SPEED"),
    RTL_ALT = (1500.0, "cm", 200.0, 300000.0, "RTL return altitude"),
    RTL_SPEED = (0.0, "cm/s", 0.0, 2000.0, "RTL horizontal speed (0 = WPNAV_SPEED)"),
    RTL_LOIT_TIME = (5000.0, "ms", 0.0, 60000.0, "Loiter time above home before the RTL descent"),
    RTL_ALT_FINAL = (0.0, "cm", 0.0, 1000.0, "Final RTL altitude (0 = land)"),
    WPNAV_RADIUS = (200.0, "cm", 5.0, 1000.0, "AUTO: a waypoint is reached within this distance"),
    AUTO_OPTIONS = (0.0, "", 0.0, 7.0, "AUTO options: bit 0 allow arming in AUTO, bit 1 take off without raising the throttle"),
    GUID_TIMEOUT = (3.0, "s", 0.1, 5.0, "GUIDED velocity target timeout: stop if no update"),
    DISARM_DELAY = (10.0, "s", 0.0, 127.0, "Auto-disarm after this long landed and idle (0 = off)"),
    // --- arming and failsafes ---
    ARMING_CHECK = (1.0, "", 0.0, 1.0, "Pre-arm checks: 1 all, 0 none"),
    BATT_ARM_VOLT = (10.5, "V", 0.0, 100.0, "Minimum voltage to arm"),
    BATT_CAPACITY = (4000.0, "mAh", 0.0, 100000.0, "Battery capacity"),
    BATT_LOW_VOLT = (10.5, "V", 0.0, 100.0, "Low battery voltage (0 = off)"),
    BATT_LOW_MAH = (800.0, "mAh", 0.0, 100000.0, "Low battery remaining capacity (0 = off)"),
    BATT_LOW_TIMER = (10.0, "s", 0.0, 120.0, "Time below BATT_LOW_VOLT before the failsafe"),
    BATT_FS_LOW_ACT = (1.0, "", 0.0, 2.0, "Low battery action: 0 warn, 1 LAND, 2 RTL"),
    BATT_CRT_VOLT = (9.9, "V", 0.0, 100.0, "Critical battery voltage (0 = off)"),
    BATT_FS_CRT_ACT = (1.0, "", 0.0, 2.0, "Critical battery action: 0 warn, 1 LAND, 2 RTL"),
    FS_EKF_ACTION = (1.0, "", 1.0, 3.0, "Position lost action: 1 LAND, 2 ALT_HOLD, 3 LAND even in STABILIZE"),
    FS_GCS_ENABLE = (0.0, "", 0.0, 5.0, "GCS/companion silent action: 0 off, 1-3 RTL, 4-5 LAND"),
    FS_GCS_TIMEOUT = (5.0, "s", 2.0, 120.0, "GCS/companion silence before the failsafe"),
    SYSID_THISMAV = (1.0, "", 1.0, 255.0, "MAVLink system id of this vehicle"),
    // --- estimator (this autopilot's own; ArduPilot's EKF3 has other knobs) ---
    EST_ATT_TC = (2.0, "s", 0.1, 60.0, "Attitude complementary filter: time constant of the accel correction"),
    EST_POS_TC = (1.0, "s", 0.05, 20.0, "Horizontal position filter time constant"),
    EST_ALT_TC = (1.0, "s", 0.05, 20.0, "Vertical position filter time constant"),
}

impl P {
    /// Metadata of this parameter.
    pub fn info(self) -> &'static ParamInfo {
        &TABLE[self as usize]
    }
}
