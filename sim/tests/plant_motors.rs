//! Motor model, thrust curve and torque signs against analytic values.

use glam::DVec3;
use sim::plant::{DragParams, Plant, PlantConfig};
use sim::scene::Scene;

const G: f64 = 9.80665;
const DT: f64 = 1.0 / 1200.0;

fn airborne(config_edit: impl FnOnce(&mut PlantConfig)) -> Plant {
    let mut config = PlantConfig {
        start_position_m: [0.0, 0.0, 200.0],
        ..PlantConfig::default()
    };
    config.airframe.drag = DragParams::none();
    config_edit(&mut config);
    Plant::new(&Scene::default(), &config, 5).unwrap()
}

/// Solves e·a² + (1 − e)·a = T / (T_max·(V/11.1)²) for a.
fn hover_actuator(thrust_n: f64, voltage_v: f64, expo: f64) -> f64 {
    let t_max = 0.970 * G * (voltage_v / 11.1).powi(2);
    let k = thrust_n / t_max;
    (-(1.0 - expo) + ((1.0 - expo).powi(2) + 4.0 * expo * k).sqrt()) / (2.0 * expo)
}

fn run(plant: &mut Plant, act: [f64; 4], steps: usize) {
    for _ in 0..steps {
        plant.step(act);
    }
}

#[test]
fn open_loop_hover_balances_weight() {
    let mut plant = airborne(|_| {});
    let weight_share = 2.4 * 9.81 / 4.0;
    let mut a = hover_actuator(2.4 * G / 4.0, plant.battery().voltage_v, 0.65);
    // The loaded voltage depends on the hover current: re-solve at the voltage under load.
    for _ in 0..3 {
        run(&mut plant, [a; 4], 600);
        a = hover_actuator(2.4 * G / 4.0, plant.battery().voltage_v, 0.65);
    }
    run(&mut plant, [a; 4], 600);
    for t in plant.truth().thrusts_n {
        assert!((t - weight_share).abs() < 0.02 * weight_share, "thrust {t}");
    }
    let v0 = plant.truth().velocity_mps.z;
    run(&mut plant, [a; 4], 120);
    let accel = (plant.truth().velocity_mps.z - v0) / 0.1;
    assert!(accel.abs() < 0.05, "vertical acceleration {accel}");
    assert!((plant.truth().specific_force_body_mps2.z - G).abs() < 0.05);
    // 2.4 kg on 4 × 970 g rotors with the pack sagging under ≈ 30 A: a heavy hover.
    assert!((0.5..0.8).contains(&a), "hover actuator {a}");
}

#[test]
fn motor_lag_reaches_63_percent_after_one_time_constant() {
    let tau = 0.04;
    let mut plant = airborne(|c| {
        c.airframe.thrust_expo = 0.0;
        c.airframe.motor_time_constant_s = tau;
        c.battery.internal_resistance_ohm = 0.0;
    });
    run(&mut plant, [0.3; 4], 1200);
    let t0 = plant.truth().thrusts_n[0];
    let steps = (tau / DT).round() as usize;
    run(&mut plant, [0.6; 4], steps);
    let t_tau = plant.truth().thrusts_n[0];
    let v = plant.battery().voltage_v;
    let t_final = 0.970 * G * 0.6 * (v / 11.1).powi(2);
    let frac = (t_tau - t0) / (t_final - t0);
    let expect = 1.0 - (-1.0f64).exp();
    assert!((frac - expect).abs() < 0.05 * expect, "fraction {frac}");
    run(&mut plant, [0.6; 4], 1200);
    let v = plant.battery().voltage_v;
    let t_final = 0.970 * G * 0.6 * (v / 11.1).powi(2);
    assert!((plant.truth().thrusts_n[0] - t_final).abs() < 1e-4 * t_final);
}

fn rate_after(delta: [f64; 4], steps: usize) -> (Plant, DVec3) {
    let mut plant = airborne(|_| {});
    let a = hover_actuator(2.4 * G / 4.0, plant.battery().voltage_v, 0.65);
    run(&mut plant, [a; 4], 600);
    let act = [a + delta[0], a + delta[1], a + delta[2], a + delta[3]];
    run(&mut plant, act, steps);
    let w = plant.truth().angular_velocity_body_rps;
    (plant, w)
}

#[test]
fn raising_the_ccw_pair_yaws_clockwise() {
    let (plant, w) = rate_after([0.05, 0.05, 0.0, 0.0], 240);
    assert!(w.z < -0.05, "yaw rate {w}");
    assert!(
        w.x.abs() < 0.05 * w.z.abs() && w.y.abs() < 0.05 * w.z.abs(),
        "{w}"
    );
    // Heading decreases (clockwise from above).
    let nose = plant.truth().attitude * DVec3::X;
    assert!(nose.y < 0.0, "{nose}");
}

#[test]
fn raising_the_left_motors_rolls_about_plus_x() {
    let (plant, w) = rate_after([0.0, 0.02, 0.02, 0.0], 60);
    assert!(w.x > 0.0, "{w}");
    assert!(w.y.abs() < 0.02 * w.x.abs(), "{w}");
    let left = plant.truth().attitude * DVec3::Y;
    assert!(left.z > 0.0, "left side rises: {left}");
    // Magnitude: ΔT per motor from the truth thrusts, lever L/√2, Ixx from the layout.
    let t = plant.truth().thrusts_n;
    let d_t = 0.5 * ((t[1] + t[2]) - (t[0] + t[3]));
    let arm = 0.31 * std::f64::consts::FRAC_1_SQRT_2;
    let ixx = plant.layout().inertia_kg_m2.x;
    // The thrust difference builds up through the motor lag, so the rate is bounded by the
    // settled torque × time.
    let bound = 2.0 * d_t * arm / ixx * 0.05;
    assert!(w.x > 0.3 * bound && w.x < bound, "{} vs bound {bound}", w.x);
}

#[test]
fn raising_the_rear_motors_pitches_nose_down() {
    let (plant, w) = rate_after([0.0, 0.02, 0.0, 0.02], 60);
    assert!(w.y > 0.0, "{w}");
    assert!(w.x.abs() < 0.02 * w.y.abs(), "{w}");
    let nose = plant.truth().attitude * DVec3::X;
    assert!(nose.z < 0.0, "nose moves down: {nose}");
}

#[test]
fn nan_commands_act_as_zero() {
    let mut a = airborne(|_| {});
    let mut b = airborne(|_| {});
    for _ in 0..120 {
        a.step([f64::NAN, -1.0, 0.0, 0.0]);
        b.step([0.0; 4]);
    }
    assert_eq!(a.truth(), b.truth());
}
