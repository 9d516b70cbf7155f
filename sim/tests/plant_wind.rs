//! Wind statistics and the drift it causes.

use glam::DVec3;
use sim::plant::wind::Wind;
use sim::plant::{Plant, PlantConfig, WindParams};
use sim::rng::{stream, stream_rng};
use sim::scene::Scene;

#[test]
fn gusts_have_the_configured_mean_sigma_and_correlation() {
    let p = WindParams {
        mean_enu_mps: [4.0, -2.0, 0.0],
        gust_sigma_mps: 1.5,
        gust_sigma_vertical_mps: 0.5,
        gust_time_constant_s: 0.5,
    };
    let dt = 1.0 / 1200.0;
    let mut w = Wind::new(&p, dt, stream_rng(9, stream::WIND));
    let n = 1200 * 900;
    let lag = (p.gust_time_constant_s / dt) as usize;
    let mut hist = vec![DVec3::ZERO; lag];
    let (mut s, mut s2, mut cross) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    for k in 0..n {
        w.update();
        let v = w.velocity();
        s += v;
        let g = v - DVec3::from(p.mean_enu_mps);
        s2 += g * g;
        cross += g.x * hist[k % lag].x;
        hist[k % lag] = g;
    }
    let mean = s / n as f64;
    let std = (s2 / n as f64).powf(0.5);
    assert!(
        (mean - DVec3::from(p.mean_enu_mps)).abs().max_element() < 0.2,
        "{mean}"
    );
    assert!((std.x - 1.5).abs() < 0.15 * 1.5, "{std}");
    assert!((std.y - 1.5).abs() < 0.15 * 1.5, "{std}");
    assert!((std.z - 0.5).abs() < 0.15 * 0.5, "{std}");
    let rho = cross / n as f64 / (std.x * std.x);
    assert!(
        (rho - (-1.0f64).exp()).abs() < 0.1,
        "autocorrelation at τ: {rho}"
    );
}

#[test]
fn steady_wind_is_exactly_the_mean_and_drifts_a_falling_vehicle() {
    let mut c = PlantConfig {
        start_position_m: [0.0, 0.0, 100.0],
        ..PlantConfig::default()
    };
    c.wind.mean_enu_mps = [5.0, 0.0, 0.0];
    let mut plant = Plant::new(&Scene::default(), &c, 1).unwrap();
    for _ in 0..1200 {
        plant.step([0.6; 4]);
        assert_eq!(plant.wind_mps(), DVec3::new(5.0, 0.0, 0.0));
    }
    let v = plant.truth().velocity_mps;
    assert!(
        v.x > 0.5 && v.x < 5.0,
        "drifts downwind, slower than the wind: {v}"
    );
    assert!(v.y.abs() < 1e-9);
}
