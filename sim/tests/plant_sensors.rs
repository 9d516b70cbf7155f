//! Sensors against truth: exact with zero noise, configured σ with noise, seeded streams,
//! position-fix latency and dropouts.

use glam::DVec3;
use sim::plant::{Plant, PlantConfig};
use sim::scene::Scene;
use sim::sensors::{SensorSample, SensorSuite, SensorsConfig};

fn plant_at(height_m: f64) -> Plant {
    let c = PlantConfig {
        start_position_m: [0.0, 0.0, height_m],
        ..PlantConfig::default()
    };
    Plant::new(&Scene::default(), &c, 1).unwrap()
}

/// Steps the plant at 1200 Hz and samples the sensors every third step (400 Hz).
fn fly(
    plant: &mut Plant,
    sensors: &mut SensorSuite,
    act: [f64; 4],
    samples: usize,
) -> Vec<SensorSample> {
    (0..samples)
        .map(|_| {
            for _ in 0..3 {
                plant.step(act);
            }
            sensors.sample(plant)
        })
        .collect()
}

fn std_dev(xs: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = xs.clone().count() as f64;
    let mean = xs.clone().sum::<f64>() / n;
    (xs.map(|x| (x - mean) * (x - mean)).sum::<f64>() / n).sqrt()
}

#[test]
fn zero_noise_reproduces_truth() {
    let mut cfg = SensorsConfig::ideal();
    cfg.rangefinder.rate_hz = 400.0;
    cfg.baro.rate_hz = 400.0;
    let mut s = SensorSuite::new(&cfg, 5).unwrap();
    let mut plant = plant_at(3.0);
    // Roll and pitch the vehicle with differential thrust while it falls.
    for k in 0..400 {
        for _ in 0..3 {
            plant.step([0.6, 0.64, 0.63, 0.6]);
        }
        let sample = s.sample(&plant);
        let t = plant.truth();
        assert_eq!(sample.imu.gyro_rps, t.angular_velocity_body_rps);
        assert_eq!(sample.imu.accel_mps2, t.specific_force_body_mps2);
        let baro = sample.baro.expect("baro at 400 Hz");
        assert_eq!(baro.altitude_m, t.position_m.z);
        let up = t.attitude * DVec3::Z;
        let expect = t.position_m.z / up.z;
        if (0.15..=6.0).contains(&expect) {
            let r = sample.rangefinder.expect("in range");
            assert!(
                (r - expect).abs() < 1e-4 * expect.max(1.0),
                "step {k}: {r} vs {expect}"
            );
        }
        assert_eq!(sample.battery.voltage_v, plant.battery().voltage_v);
    }
    let tilt = (plant.truth().attitude * DVec3::Z).z.acos().to_degrees();
    assert!(tilt > 5.0, "the check covered a tilted vehicle: {tilt}°");
}

#[test]
fn rangefinder_range_limits() {
    let mut s = SensorSuite::new(&SensorsConfig::ideal(), 5).unwrap();
    // Resting: the centre of mass is ≈ 0.13 m up, below the 0.15 m minimum.
    let plant = plant_at(0.0);
    assert_eq!(s.sample(&plant).rangefinder, None);
    let plant = plant_at(8.0);
    let mut s = SensorSuite::new(&SensorsConfig::ideal(), 5).unwrap();
    assert_eq!(s.sample(&plant).rangefinder, None);
    let plant = plant_at(2.0);
    let mut s = SensorSuite::new(&SensorsConfig::ideal(), 5).unwrap();
    let r = s.sample(&plant).rangefinder.expect("in range");
    assert!((r - plant.truth().position_m.z).abs() < 1e-4);
}

#[test]
fn noise_matches_the_configured_sigma() {
    let mut cfg = SensorsConfig::ideal();
    cfg.imu.gyro_noise_rps = 0.02;
    cfg.imu.accel_noise_mps2 = 0.3;
    cfg.baro.noise_m = 0.5;
    cfg.baro.rate_hz = 400.0;
    cfg.rangefinder.noise_m = 0.05;
    cfg.rangefinder.rate_hz = 400.0;
    cfg.position_fix.position_noise_m = 0.03;
    cfg.position_fix.velocity_noise_mps = 0.07;
    cfg.position_fix.rate_hz = 400.0;
    cfg.position_fix.latency_s = 0.0;
    let mut s = SensorSuite::new(&cfg, 77).unwrap();
    // Falling from high up with the motors off: the truth is smooth and known at every
    // sample, so each residual is the sensor's noise.
    let mut plant = plant_at(1000.0);
    let n = 8000;
    let mut res: Vec<[f64; 8]> = Vec::with_capacity(n);
    for _ in 0..n {
        for _ in 0..3 {
            plant.step([0.0; 4]);
        }
        let x = s.sample(&plant);
        let t = plant.truth();
        let fix = x.position_fix.expect("a fix every sample");
        res.push([
            x.imu.gyro_rps.x - t.angular_velocity_body_rps.x,
            x.imu.gyro_rps.z - t.angular_velocity_body_rps.z,
            x.imu.accel_mps2.y - t.specific_force_body_mps2.y,
            x.imu.accel_mps2.z - t.specific_force_body_mps2.z,
            x.baro.expect("baro at 400 Hz").altitude_m - t.position_m.z,
            fix.position_m.x - t.position_m.x,
            fix.velocity_mps.z - t.velocity_mps.z,
            0.0,
        ]);
    }
    let sigmas = [0.02, 0.02, 0.3, 0.3, 0.5, 0.03, 0.07];
    let names = [
        "gyro x", "gyro z", "accel y", "accel z", "baro", "fix x", "fix vz",
    ];
    for (k, (want, name)) in sigmas.iter().zip(names).enumerate() {
        let got = std_dev(res.iter().map(|r| r[k]));
        assert!((got - want).abs() < 0.1 * want, "{name}: σ {got} vs {want}");
    }
    // Rangefinder: a slow descent from 5.5 m, against the analytic slant range.
    let mut s = SensorSuite::new(&cfg, 78).unwrap();
    let mut plant = plant_at(5.5);
    let mut ranges = Vec::new();
    for _ in 0..4000 {
        for _ in 0..3 {
            plant.step([0.62; 4]);
        }
        let t = plant.truth();
        if let Some(r) = s.sample(&plant).rangefinder {
            ranges.push(r - t.position_m.z / (t.attitude * DVec3::Z).z);
        }
        if t.position_m.z < 1.0 {
            break;
        }
    }
    assert!(ranges.len() > 800, "{}", ranges.len());
    let got = std_dev(ranges.iter().copied());
    assert!((got - 0.05).abs() < 0.1 * 0.05, "rangefinder: σ {got}");
}

#[test]
fn seeds_select_the_noise() {
    let cfg = SensorsConfig::default();
    let run = |seed| {
        let mut s = SensorSuite::new(&cfg, seed).unwrap();
        let mut plant = plant_at(1.0);
        fly(&mut plant, &mut s, [0.68; 4], 800)
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn position_fix_is_delivered_after_its_latency() {
    let mut cfg = SensorsConfig::ideal();
    cfg.position_fix.latency_s = 0.04;
    cfg.position_fix.rate_hz = 50.0;
    let mut s = SensorSuite::new(&cfg, 5).unwrap();
    let mut plant = plant_at(5.0);
    let mut history: Vec<(f64, DVec3)> = Vec::new();
    let mut delivered = 0;
    for _ in 0..800 {
        for _ in 0..3 {
            plant.step([0.6; 4]);
        }
        history.push((plant.time_s(), plant.truth().position_m));
        let sample = s.sample(&plant);
        if let Some(fix) = sample.position_fix {
            delivered += 1;
            assert!((sample.time_s - fix.measured_at_s - 0.04).abs() < 1e-9);
            let (_, p) = history
                .iter()
                .find(|(t, _)| (t - fix.measured_at_s).abs() < 1e-9)
                .expect("measured at a sample time");
            assert_eq!(fix.position_m, *p);
            // The vehicle is falling: the delivered fix lags the present position.
            assert!(fix.position_m.z > plant.truth().position_m.z);
        }
    }
    // 2 s at 50 Hz, the first 40 ms still in flight.
    assert!((98..=100).contains(&delivered), "{delivered}");
}

#[test]
fn position_fix_dropouts_match_their_probability() {
    let mut cfg = SensorsConfig::ideal();
    cfg.position_fix.dropout_probability = 0.3;
    cfg.position_fix.rate_hz = 400.0;
    cfg.position_fix.latency_s = 0.0;
    let mut s = SensorSuite::new(&cfg, 5).unwrap();
    let mut plant = plant_at(0.0);
    let n = 20_000;
    let got = fly(&mut plant, &mut s, [0.0; 4], n)
        .iter()
        .filter(|x| x.position_fix.is_some())
        .count();
    let frac = got as f64 / n as f64;
    assert!((frac - 0.7).abs() < 0.02, "{frac}");
}

#[test]
fn invalid_sensor_config_names_the_field() {
    let mut cfg = SensorsConfig::default();
    cfg.baro.noise_m = -1.0;
    let e = SensorSuite::new(&cfg, 1).expect_err("invalid");
    assert!(e.to_string().starts_with("sensors.baro.noise_m:"), "{e}");
}
