//! The reference airframe (thesis chapter 2, table 2.2): parameters, mass layout and geometry.
//!
//! # Frames and motor layout
//! Body frame FLU (x forward, y left, z up) with its origin at the centre of mass. Motor
//! numbering, position and spin follow ArduCopter quad-X (`AP_MotorsMatrix`); index 0..3 is
//! motor 1..4. With arm length L = rotor_to_rotor / 2 (0.31 m):
//!
//! | index | motor | position (x, y)    | spin | yaw reaction torque |
//! |-------|-------|--------------------|------|---------------------|
//! | 0     | 1 FR  | (+L/√2, −L/√2)     | CCW  | τz = −k·T           |
//! | 1     | 2 BL  | (−L/√2, +L/√2)     | CCW  | τz = −k·T           |
//! | 2     | 3 FL  | (+L/√2, +L/√2)     | CW   | τz = +k·T           |
//! | 3     | 4 BR  | (−L/√2, −L/√2)     | CW   | τz = +k·T           |
//!
//! # Mass layout assumed for the inertia (table 2.2, 2400 g)
//! Positions are in a frame-centre coordinate system (origin at the centre of the frame
//! plate, z up) and then shifted to the centre of mass. Every component is placed mirror
//! symmetric about the body xz and yz planes, so the inertia tensor is diagonal.
//!
//! | component                          | mass g | model                                   | centre (m)          |
//! |------------------------------------|--------|-----------------------------------------|---------------------|
//! | frame hub plate                    | 250    | box 0.18 × 0.18 × 0.02                  | (0, 0, 0)           |
//! | frame arms (4 × 60)                | 240    | slender rods, r = 0.05 … L, diagonals   | z = 0               |
//! | motors (4 × 62)                    | 248    | solid cylinders r 0.014, h 0.03         | arm tips, z = 0.025 |
//! | props (4 × 10)                     | 40     | spinning 10" rods (disc-averaged)       | arm tips, z = 0.05  |
//! | ESCs (4 × 20)                      | 80     | points                                  | r = 0.16, z = −0.005|
//! | APM + receiver + monitor + telemetry | 115  | box 0.07 × 0.045 × 0.02                 | (0, 0, 0.02)        |
//! | battery (3S 4000 mAh)              | 415    | box 0.14 × 0.045 × 0.03                 | (0, 0, −0.025)      |
//! | FitPC2                             | 412    | box 0.115 × 0.101 × 0.027               | (0, 0, −0.0535)     |
//! | Kinect (facing down, long axis y)  | 450    | box 0.07 × 0.28 × 0.04                  | (0, 0, −0.087)      |
//! | sonar                              | 10     | point                                   | (0, 0, −0.107)      |
//! | camera + gimbal                    | 50     | box 0.05³                               | (0.10, 0, −0.04)    |
//! | downlink transmitter               | 90     | box 0.06 × 0.04 × 0.02                  | (−0.0556, 0, −0.04) |
//!
//! (The camera and the downlink transmitter balance each other about the y axis.) The inertia
//! about the centre of mass is the sum of each part's own inertia plus the parallel-axis term.
//! When `mass_kg` differs from 2.4 kg the layout inertia is scaled by `mass_kg / 2.4`;
//! `inertia_kg_m2` overrides it entirely.
//!
//! # Geometry of the colliders
//! Central body box over the electronics stack (from the Kinect's bottom to the avionics top),
//! four rotor discs (thin cylinders of the prop radius at the prop height) and four gear feet
//! (balls of radius 0.01 m) at the end of `gear_leg_length_m` legs below the frame plate's
//! underside, at the corners of a `gear_foot_spread_m` square.

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

use super::drag::DragParams;
use super::validate::{self, ParamError};

/// Standard gravity, m/s².
pub const GRAVITY_MPS2: f64 = 9.80665;

/// Mass of the table 2.2 airframe, kg.
pub const REFERENCE_MASS_KG: f64 = 2.4;

/// Radius of a landing-gear foot ball, m.
pub const GEAR_FOOT_RADIUS_M: f64 = 0.01;

/// Half thickness of a rotor disc collider, m.
pub const ROTOR_DISC_HALF_HEIGHT_M: f64 = 0.005;

/// Radius of an arm tube as the clearance judge models it, m (a 16 mm aluminium tube).
pub const ARM_RADIUS_M: f64 = 0.008;
/// Where an arm tube leaves the hub, distance from the frame centre, m (the mass layout's
/// arm rods start there too).
const ARM_ROOT_M: f64 = 0.05;

/// Frame-centre height of the frame plate's underside, m.
const FRAME_UNDERSIDE_Z: f64 = -0.01;
/// Frame-centre height of the prop plane, m.
const PROP_Z: f64 = 0.05;
/// Frame-centre z range of the electronics stack (Kinect bottom to avionics top), m.
const STACK_Z: (f64, f64) = (-0.107, 0.03);
/// Half extents in x and y of the central body box, m.
const BODY_HALF_XY: (f64, f64) = (0.13, 0.14);

/// Spin direction of a propeller seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Spin {
    /// Counter-clockwise seen from above: reaction torque −z (clockwise) on the body.
    Ccw,
    /// Clockwise seen from above: reaction torque +z on the body.
    Cw,
}

impl Spin {
    /// Sign of the yaw reaction torque per unit thrust: −1 for CCW, +1 for CW.
    pub fn yaw_sign(self) -> f64 {
        match self {
            Spin::Ccw => -1.0,
            Spin::Cw => 1.0,
        }
    }
}

/// ArduCopter quad-X spin directions for motor indices 0..3 (motors 1..4).
pub const MOTOR_SPIN: [Spin; 4] = [Spin::Ccw, Spin::Ccw, Spin::Cw, Spin::Cw];

/// Unit (x, y) direction of each motor from the frame centre (body FLU), index 0..3.
pub const MOTOR_DIRECTION_XY: [[f64; 2]; 4] = [
    [
        std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
    ],
    [
        -std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ],
    [
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ],
    [
        -std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
    ],
];

/// Physical parameters of the quadcopter. `Default` is the thesis airframe.
///
/// ```
/// let a = sim::plant::AirframeParams::default();
/// assert_eq!(a.mass_kg, 2.4);
/// assert!(a.validate("airframe").is_ok());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AirframeParams {
    /// All-up mass, kg (table 2.2: 2.4).
    pub mass_kg: f64,
    /// Distance between opposite rotor axes, m (0.62).
    pub rotor_to_rotor_m: f64,
    /// Maximum static thrust of one rotor at the nominal voltage, grams-force (970).
    pub max_thrust_per_rotor_g: f64,
    /// First-order lag time constant of a motor's actuator state, s (0.04).
    pub motor_time_constant_s: f64,
    /// `MOT_THST_EXPO`: thrust ∝ (1 − e)·a + e·a², e in [0, 1] (0.65).
    pub thrust_expo: f64,
    /// Battery voltage at which `max_thrust_per_rotor_g` is produced, V (11.1).
    pub nominal_voltage_v: f64,
    /// Yaw reaction torque per newton of thrust, N·m/N (0.016).
    pub yaw_torque_per_thrust_m: f64,
    /// Propeller diameter, m (0.254: the thesis's 10"×4.5" propellers, section 2.1 — the
    /// 850 KV motor with the 10" prop gives the 970 g of `max_thrust_per_rotor_g`). At most the
    /// arm length; the rotor discs, the rotor power and the landing disc use its half.
    pub prop_diameter_m: f64,
    /// Retired key: the propeller is given by its diameter, `prop_diameter_m`. A file that
    /// still sets `prop_radius_m` is refused with a message saying so (never read as a size).
    #[serde(default, rename = "prop_radius_m", skip_serializing)]
    pub retired_prop_radius_m: Option<f64>,
    /// Landing-gear leg length below the frame plate, m (0.13).
    pub gear_leg_length_m: f64,
    /// Side of the square the four gear feet stand on, m (0.24).
    pub gear_foot_spread_m: f64,
    /// Coulomb friction coefficient of the gear feet (combined with the surface's by average).
    pub gear_friction: f64,
    /// Principal inertia [Ixx, Iyy, Izz] in kg·m²; `None` = computed from the table 2.2 layout.
    pub inertia_kg_m2: Option<[f64; 3]>,
    /// Body drag coefficients.
    pub drag: DragParams,
    /// Rotor figure of merit used for the electrical power of a rotor (0.6).
    pub rotor_figure_of_merit: f64,
    /// Motor + ESC efficiency from battery power to shaft power (0.75).
    pub drive_efficiency: f64,
    /// Constant electrical load of the avionics, FitPC and Kinect, W (20).
    pub avionics_power_w: f64,
    /// Air density, kg/m³ (1.225).
    pub air_density_kg_m3: f64,
}

impl Default for AirframeParams {
    fn default() -> Self {
        AirframeParams {
            mass_kg: REFERENCE_MASS_KG,
            rotor_to_rotor_m: 0.62,
            max_thrust_per_rotor_g: 970.0,
            motor_time_constant_s: 0.04,
            thrust_expo: 0.65,
            nominal_voltage_v: 11.1,
            yaw_torque_per_thrust_m: 0.016,
            prop_diameter_m: 0.254,
            retired_prop_radius_m: None,
            gear_leg_length_m: 0.13,
            gear_foot_spread_m: 0.24,
            gear_friction: 0.9,
            inertia_kg_m2: None,
            drag: DragParams::default(),
            rotor_figure_of_merit: 0.6,
            drive_efficiency: 0.75,
            avionics_power_w: 20.0,
            air_density_kg_m3: 1.225,
        }
    }
}

impl AirframeParams {
    /// Checks every field; `prefix` is prepended to the field name in the error.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        validate::positive(prefix, "mass_kg", self.mass_kg)?;
        validate::in_range(prefix, "mass_kg", self.mass_kg, 0.01, 1000.0)?;
        validate::in_range(prefix, "rotor_to_rotor_m", self.rotor_to_rotor_m, 0.1, 5.0)?;
        validate::in_range(
            prefix,
            "max_thrust_per_rotor_g",
            self.max_thrust_per_rotor_g,
            1.0,
            1e6,
        )?;
        validate::in_range(
            prefix,
            "motor_time_constant_s",
            self.motor_time_constant_s,
            0.0,
            10.0,
        )?;
        validate::in_range(prefix, "thrust_expo", self.thrust_expo, 0.0, 1.0)?;
        validate::in_range(
            prefix,
            "nominal_voltage_v",
            self.nominal_voltage_v,
            1.0,
            100.0,
        )?;
        validate::in_range(
            prefix,
            "yaw_torque_per_thrust_m",
            self.yaw_torque_per_thrust_m,
            0.0,
            1.0,
        )?;
        if let Some(r) = self.retired_prop_radius_m {
            return Err(ParamError::new(
                validate::join(prefix, "prop_radius_m"),
                format!(
                    "replaced by prop_diameter_m (the propeller's diameter, twice this radius): \
                     write prop_diameter_m = {}",
                    2.0 * r
                ),
            ));
        }
        validate::within(
            prefix,
            "prop_diameter_m",
            &crate::limits::Range::above(
                0.0,
                self.arm_length_m(),
                "m (at most the arm length, rotor_to_rotor_m / 2)",
            ),
            self.prop_diameter_m,
        )?;
        validate::in_range(
            prefix,
            "gear_leg_length_m",
            self.gear_leg_length_m,
            0.1,
            2.0,
        )?;
        validate::in_range(
            prefix,
            "gear_foot_spread_m",
            self.gear_foot_spread_m,
            0.02,
            5.0,
        )?;
        validate::in_range(prefix, "gear_friction", self.gear_friction, 0.0, 10.0)?;
        if let Some(i) = self.inertia_kg_m2 {
            for v in i {
                validate::in_range(prefix, "inertia_kg_m2", v, 1e-5, 1e4)?;
            }
        }
        let drag_prefix = if prefix.is_empty() {
            "drag".to_string()
        } else {
            format!("{prefix}.drag")
        };
        self.drag.validate(&drag_prefix)?;
        validate::in_range(
            prefix,
            "rotor_figure_of_merit",
            self.rotor_figure_of_merit,
            0.05,
            1.0,
        )?;
        validate::in_range(prefix, "drive_efficiency", self.drive_efficiency, 0.05, 1.0)?;
        validate::in_range(prefix, "avionics_power_w", self.avionics_power_w, 0.0, 1e4)?;
        validate::in_range(
            prefix,
            "air_density_kg_m3",
            self.air_density_kg_m3,
            0.01,
            10.0,
        )?;
        Ok(())
    }

    /// Arm length L (frame centre to motor axis), m.
    pub fn arm_length_m(&self) -> f64 {
        0.5 * self.rotor_to_rotor_m
    }

    /// Propeller radius, m (half of `prop_diameter_m`).
    pub fn prop_radius_m(&self) -> f64 {
        0.5 * self.prop_diameter_m
    }

    /// How far the propeller tips reach from the frame centre, m: arm length plus propeller
    /// radius (0.31 + 0.127 = 0.437 m for the thesis airframe).
    pub fn tip_reach_m(&self) -> f64 {
        self.arm_length_m() + self.prop_radius_m()
    }

    /// Maximum thrust of one rotor at the nominal voltage, N.
    pub fn max_thrust_n(&self) -> f64 {
        self.max_thrust_per_rotor_g * 1e-3 * GRAVITY_MPS2
    }
}

/// One part of the mass layout: mass, centre (frame-centre coordinates) and own inertia
/// about its centre.
#[derive(Debug, Clone, Copy)]
struct Part {
    mass: f64,
    center: DVec3,
    inertia: DMat3,
}

fn box_part(mass_g: f64, center: [f64; 3], size: [f64; 3]) -> Part {
    let m = mass_g * 1e-3;
    let [a, b, c] = size;
    Part {
        mass: m,
        center: DVec3::from(center),
        inertia: DMat3::from_diagonal(DVec3::new(
            m * (b * b + c * c) / 12.0,
            m * (a * a + c * c) / 12.0,
            m * (a * a + b * b) / 12.0,
        )),
    }
}

fn point_part(mass_g: f64, center: DVec3) -> Part {
    Part {
        mass: mass_g * 1e-3,
        center,
        inertia: DMat3::ZERO,
    }
}

/// Slender rod of length `len` along unit `axis`: I = m·l²/12 · (1 − u·uᵀ).
fn rod_part(mass_g: f64, center: DVec3, axis: DVec3, len: f64) -> Part {
    let m = mass_g * 1e-3;
    let u = axis.normalize();
    let outer = DMat3::from_cols(u * u.x, u * u.y, u * u.z);
    Part {
        mass: m,
        center,
        inertia: (DMat3::IDENTITY - outer) * (m * len * len / 12.0),
    }
}

/// Parallel-axis term m·(|d|²·1 − d·dᵀ).
fn parallel_axis(mass: f64, d: DVec3) -> DMat3 {
    let outer = DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    (DMat3::IDENTITY * d.length_squared() - outer) * mass
}

/// Mass properties and collider geometry derived from [`AirframeParams`].
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Centre of mass in frame-centre coordinates (origin at the frame plate centre), m.
    pub com_in_frame_m: DVec3,
    /// Full inertia tensor about the centre of mass of the table 2.2 layout, body axes, kg·m².
    pub layout_inertia_kg_m2: DMat3,
    /// Principal inertia actually used [Ixx, Iyy, Izz], kg·m².
    pub inertia_kg_m2: DVec3,
    /// Rotor hub positions relative to the centre of mass (body FLU), m, index 0..3.
    pub rotor_positions_m: [DVec3; 4],
    /// Gear foot ball centres relative to the centre of mass, m.
    pub gear_feet_m: [DVec3; 4],
    /// Centre of the central body box relative to the centre of mass, m.
    pub body_box_center_m: DVec3,
    /// Half extents of the central body box, m.
    pub body_box_half_m: DVec3,
    /// Axis of each arm tube (radius [`ARM_RADIUS_M`]) from the hub to the motor, relative to
    /// the centre of mass, m, index 0..3. Not a collider (the rotor discs above the arm tips
    /// and the body box take the contacts); the clearance judge measures it.
    pub arm_segments_m: [[DVec3; 2]; 4],
    /// Axis of each landing-gear leg (radius [`GEAR_FOOT_RADIUS_M`]) from the frame plate's
    /// underside to its foot's centre, relative to the centre of mass, m. Not a collider
    /// (the foot is); the clearance judge measures it.
    pub gear_legs_m: [[DVec3; 2]; 4],
}

impl Layout {
    /// Computes the layout of `p` (see the module docs for the assumed component placement).
    ///
    /// ```
    /// let l = sim::plant::airframe::Layout::new(&sim::plant::AirframeParams::default());
    /// assert!(l.inertia_kg_m2.z > l.inertia_kg_m2.x);
    /// ```
    pub fn new(p: &AirframeParams) -> Layout {
        let parts = reference_parts(p.arm_length_m(), p.prop_radius_m());
        let total: f64 = parts.iter().map(|q| q.mass).sum();
        let com = parts.iter().map(|q| q.center * q.mass).sum::<DVec3>() / total;
        let mut inertia = DMat3::ZERO;
        for q in &parts {
            inertia += q.inertia + parallel_axis(q.mass, q.center - com);
        }
        let used = match p.inertia_kg_m2 {
            Some(i) => DVec3::from(i),
            None => {
                DVec3::new(inertia.x_axis.x, inertia.y_axis.y, inertia.z_axis.z)
                    * (p.mass_kg / total)
            }
        };
        let arm = p.arm_length_m();
        let rotor_positions_m =
            MOTOR_DIRECTION_XY.map(|d| DVec3::new(d[0] * arm, d[1] * arm, PROP_Z) - com);
        let h = 0.5 * p.gear_foot_spread_m;
        let foot_z = FRAME_UNDERSIDE_Z - p.gear_leg_length_m + GEAR_FOOT_RADIUS_M;
        let gear_feet_m =
            [[h, -h], [-h, h], [h, h], [-h, -h]].map(|[x, y]| DVec3::new(x, y, foot_z) - com);
        let body_box_center_m = DVec3::new(0.0, 0.0, 0.5 * (STACK_Z.0 + STACK_Z.1)) - com;
        let body_box_half_m = DVec3::new(
            BODY_HALF_XY.0,
            BODY_HALF_XY.1,
            0.5 * (STACK_Z.1 - STACK_Z.0),
        );
        let arm_segments_m = MOTOR_DIRECTION_XY.map(|d| {
            let u = DVec3::new(d[0], d[1], 0.0);
            [u * ARM_ROOT_M - com, u * arm - com]
        });
        let gear_legs_m = gear_feet_m.map(|f| [DVec3::new(f.x, f.y, FRAME_UNDERSIDE_Z - com.z), f]);
        Layout {
            com_in_frame_m: com,
            arm_segments_m,
            gear_legs_m,
            layout_inertia_kg_m2: inertia,
            inertia_kg_m2: used,
            rotor_positions_m,
            gear_feet_m,
            body_box_center_m,
            body_box_half_m,
        }
    }

    /// Height of the centre of mass above the lowest point of the gear feet, m.
    pub fn com_height_above_feet_m(&self) -> f64 {
        -(self.gear_feet_m[0].z - GEAR_FOOT_RADIUS_M)
    }

    /// Radius of a sphere about the centre of mass containing every vehicle collider, m.
    pub fn bounding_radius_m(&self, prop_radius_m: f64) -> f64 {
        let rotors = self
            .rotor_positions_m
            .iter()
            .map(|r| (r.x.hypot(r.y) + prop_radius_m).hypot(r.z.abs() + ROTOR_DISC_HALF_HEIGHT_M));
        let feet = self
            .gear_feet_m
            .iter()
            .map(|f| f.length() + GEAR_FOOT_RADIUS_M);
        let c = self.body_box_center_m;
        let body = c.abs() + self.body_box_half_m;
        rotors.chain(feet).fold(body.length(), f64::max)
    }
}

/// The component list of table 2.2 (grams, frame-centre metres).
fn reference_parts(arm: f64, prop_radius: f64) -> Vec<Part> {
    let mut parts = vec![
        box_part(250.0, [0.0, 0.0, 0.0], [0.18, 0.18, 0.02]),
        box_part(115.0, [0.0, 0.0, 0.02], [0.07, 0.045, 0.02]),
        box_part(415.0, [0.0, 0.0, -0.025], [0.14, 0.045, 0.03]),
        box_part(412.0, [0.0, 0.0, -0.0535], [0.115, 0.101, 0.027]),
        box_part(450.0, [0.0, 0.0, -0.087], [0.07, 0.28, 0.04]),
        point_part(10.0, DVec3::new(0.0, 0.0, -0.107)),
        box_part(50.0, [0.10, 0.0, -0.04], [0.05, 0.05, 0.05]),
        box_part(90.0, [-0.0556, 0.0, -0.04], [0.06, 0.04, 0.02]),
    ];
    let r0 = 0.05;
    for d in MOTOR_DIRECTION_XY {
        let u = DVec3::new(d[0], d[1], 0.0);
        parts.push(rod_part(60.0, u * (0.5 * (r0 + arm)), u, arm - r0));
        let tip = DVec3::new(d[0] * arm, d[1] * arm, 0.0);
        // Motor: solid cylinder about z, r = 0.014, h = 0.03.
        let (mr, mh, mm) = (0.014, 0.03, 0.062);
        parts.push(Part {
            mass: mm,
            center: tip + DVec3::new(0.0, 0.0, 0.025),
            inertia: DMat3::from_diagonal(DVec3::new(
                mm * (3.0 * mr * mr + mh * mh) / 12.0,
                mm * (3.0 * mr * mr + mh * mh) / 12.0,
                mm * mr * mr / 2.0,
            )),
        });
        // Prop: a spinning rod of length 2R averages to a disc-like m·l²/24 in-plane.
        let (pm, l) = (0.010, 2.0 * prop_radius);
        parts.push(Part {
            mass: pm,
            center: tip + DVec3::new(0.0, 0.0, PROP_Z),
            inertia: DMat3::from_diagonal(DVec3::new(
                pm * l * l / 24.0,
                pm * l * l / 24.0,
                pm * l * l / 12.0,
            )),
        });
        parts.push(point_part(20.0, u * 0.16 + DVec3::new(0.0, 0.0, -0.005)));
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_mass_is_table_2_2() {
        let parts = reference_parts(0.31, 0.127);
        let total: f64 = parts.iter().map(|p| p.mass).sum();
        assert!((total - 2.4).abs() < 1e-9, "{total}");
    }

    #[test]
    fn com_is_on_the_z_axis_below_the_plate() {
        let l = Layout::new(&AirframeParams::default());
        assert!(l.com_in_frame_m.x.abs() < 1e-4 && l.com_in_frame_m.y.abs() < 1e-12);
        assert!(l.com_in_frame_m.z < 0.0);
    }

    #[test]
    fn products_of_inertia_vanish() {
        let l = Layout::new(&AirframeParams::default());
        let i = l.layout_inertia_kg_m2;
        assert!(i.y_axis.x.abs() < 1e-6 && i.z_axis.x.abs() < 1e-6 && i.z_axis.y.abs() < 1e-6);
    }

    #[test]
    fn rotor_positions_match_arducopter_quad_x() {
        let l = Layout::new(&AirframeParams::default());
        let c = 0.31 * std::f64::consts::FRAC_1_SQRT_2;
        let expect = [[c, -c], [-c, c], [c, c], [-c, -c]];
        for (r, e) in l.rotor_positions_m.iter().zip(expect) {
            assert!((r.x - e[0]).abs() < 1e-3 && (r.y - e[1]).abs() < 1e-9);
        }
    }
}
