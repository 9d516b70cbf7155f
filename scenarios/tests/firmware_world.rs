//! The sensor values the firmware backends send, held to the plant's truth: exactly with
//! ideal sensors, within the configured noise with the scenario's noise — at rest on the
//! ground and in flight under a constant command.

use autopilot_shim::mavlink::streams::GeoOrigin;
use glam::DVec3;
use scenarios::backend::world::FirmwareWorld;
use scenarios::backend::{ardupilot_json, frames, px4};
use sim::plant::motors::actuator_for_normalised_thrust;
use sim::plant::AirframeParams;
use std::path::Path;

const ACCEL_NOISE: f64 = 0.03;
const GYRO_NOISE: f64 = 0.003;

fn world(sensors: &str, start_height_m: f64) -> FirmwareWorld {
    let source = format!(
        "[vehicle]\nstart_position_m = [0, 0, {start_height_m}]\n{sensors}\n[expect]\ntime_limit_s = 100\n"
    );
    let scenario = scenarios::format::parse_world(Path::new("firmware.toml"), &source)
        .expect("test scenario parses");
    FirmwareWorld::new(&scenario, 5, GeoOrigin::default(), None).expect("world builds")
}

fn noisy() -> String {
    format!(
        "[sensors.imu]\ngyro_noise_rps = {GYRO_NOISE}\ngyro_bias_walk_rps_per_sqrt_s = 0\n\
         accel_noise_mps2 = {ACCEL_NOISE}\naccel_bias_walk_mps2_per_sqrt_s = 0\n"
    )
}

fn vec3(v: &serde_json::Value) -> DVec3 {
    let a: Vec<f64> = v
        .as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect();
    DVec3::new(a[0], a[1], a[2])
}

/// The residuals (sent − truth) of accelerometer and gyro over `frames` frames of `motors`,
/// checking position, velocity and attitude are the truth on the way.
fn residuals(w: &mut FirmwareWorld, motors: [f64; 4], frames_n: usize) -> (Vec<DVec3>, Vec<DVec3>) {
    let (mut acc, mut gyr) = (Vec::new(), Vec::new());
    for _ in 0..frames_n {
        w.advance(motors, true, 1);
        let line = ardupilot_json::state_json(w);
        assert!(line.starts_with('\n') && line.ends_with('\n'));
        let j: serde_json::Value = serde_json::from_str(line.trim()).expect("valid JSON");
        let t = w.plant().truth();
        // (serde_json's float parsing is not exactly round-trip: equal to 1e-12.)
        assert!((vec3(&j["position"]) - frames::ned(t.position_m)).length() < 1e-12);
        assert!((vec3(&j["velocity"]) - frames::ned(t.velocity_mps)).length() < 1e-12);
        let a = vec3(&j["imu"]["accel_body"]);
        let g = vec3(&j["imu"]["gyro"]);
        acc.push(a - frames::body_frd(t.specific_force_body_mps2));
        gyr.push(g - frames::body_frd(t.angular_velocity_body_rps));
        // PX4 gets the same sample, in f32.
        let s = px4::hil_sensor(w, 0);
        assert!((f64::from(s.zacc) - a.z).abs() < 1e-5);
        assert!((f64::from(s.xgyro) - g.x).abs() < 1e-6);
    }
    (acc, gyr)
}

fn assert_within_noise(r: &[DVec3], sigma: f64, what: &str) {
    let n = r.len() as f64;
    let mean = r.iter().copied().sum::<DVec3>() / n;
    let var = r.iter().map(|e| (*e - mean) * (*e - mean)).sum::<DVec3>() / n;
    for (axis, (m, v)) in [(mean.x, var.x), (mean.y, var.y), (mean.z, var.z)]
        .into_iter()
        .enumerate()
    {
        assert!(
            m.abs() < 5.0 * sigma / n.sqrt(),
            "{what} axis {axis}: mean residual {m}"
        );
        let sd = v.sqrt();
        assert!(
            (0.8 * sigma..1.2 * sigma).contains(&sd),
            "{what} axis {axis}: residual spread {sd}, configured {sigma}"
        );
    }
    assert!(
        r.iter().all(|e| e.abs().max_element() < 6.0 * sigma),
        "{what}: an outlier beyond 6σ"
    );
}

#[test]
fn ideal_sensors_send_the_truth_exactly() {
    let mut w = world("[sensors]\nideal = true\n", 0.0);
    let (acc, gyr) = residuals(&mut w, [0.0; 4], 200);
    assert!(acc.iter().chain(&gyr).all(|e| e.length() < 1e-12));
    let j: serde_json::Value = serde_json::from_str(ardupilot_json::state_json(&w).trim()).unwrap();
    let az = vec3(&j["imu"]["accel_body"]).z;
    // (the contact solver leaves the resting plant a few 1e-4 m/s² off 1 g)
    assert!((az + 9.80665).abs() < 1e-3, "at rest, accel z {az}");
}

#[test]
fn at_rest_the_noise_is_the_configured_noise() {
    let mut w = world(&noisy(), 0.0);
    let (acc, gyr) = residuals(&mut w, [0.0; 4], 2000);
    assert_within_noise(&acc, ACCEL_NOISE, "accelerometer at rest");
    assert_within_noise(&gyr, GYRO_NOISE, "gyro at rest");
}

#[test]
fn in_flight_under_a_constant_command_the_noise_is_the_configured_noise() {
    let p = AirframeParams::default();
    let hover = actuator_for_normalised_thrust(
        p.mass_kg / (4.0 * p.max_thrust_per_rotor_g * 1e-3),
        p.thrust_expo,
    );
    let mut w = world(&noisy(), 5.0);
    let (acc, gyr) = residuals(&mut w, [hover; 4], 1200);
    let t = w.plant().truth();
    assert!(!t.on_ground, "still flying after 1 s");
    // Thrust carries the vehicle: the accelerometer reads about 1 g up (−z in FRD).
    assert!(frames::body_frd(t.specific_force_body_mps2).z < -8.0);
    assert_within_noise(&acc, ACCEL_NOISE, "accelerometer in flight");
    assert_within_noise(&gyr, GYRO_NOISE, "gyro in flight");
}

#[test]
fn the_magnetometer_reads_the_dipole_in_body_axes() {
    let w = world("", 0.0);
    let b = w.magnetic_field_frd_gauss();
    let ned = scenarios::backend::magnetic::field_ned_gauss(-35.363261, 149.165230, 584.0);
    // Level with the nose east (landsim yaw 0): body x is east, body y south, z down.
    assert!(
        (b - DVec3::new(ned.y, -ned.x, ned.z)).length() < 1e-3,
        "{b:?} vs {ned:?}"
    );
}
