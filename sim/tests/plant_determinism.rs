//! Same seed and commands → bit-identical trajectories; the free-flight and rapier paths
//! agree.

use sim::plant::{Plant, PlantConfig, TruthState};
use sim::scene::{Material, Obstacle, Scene, Shape};

fn scene() -> Scene {
    Scene {
        obstacles: (0..21)
            .map(|i| Obstacle {
                name: None,
                material: Material::Diffuse,
                shape: Shape::Box {
                    center_m: [3.0 + (i % 7) as f64, -3.0 + (i / 7) as f64 * 3.0, 0.3],
                    size_m: [0.5, 0.5, 0.6],
                    rpy_deg: [0.0, 0.0, 10.0 * i as f64],
                },
            })
            .collect(),
        ..Scene::default()
    }
}

/// A lively but untumbling open-loop sequence: climb, then small differential commands.
fn commands(k: u64) -> [f64; 4] {
    let t = k as f64 / 1200.0;
    let base = if t < 1.0 { 0.8 } else { 0.7 } + 0.02 * (t * 1.3).sin();
    [
        base + 0.002 * (t * 7.0).sin(),
        base - 0.002 * (t * 5.0).cos(),
        base + 0.002 * (t * 3.0).sin(),
        base + 0.002 * (t * 5.0).cos(),
    ]
}

fn fly(seed: u64, rapier_everywhere: bool, steps: u64) -> Vec<TruthState> {
    fly_counting(seed, rapier_everywhere, steps).0
}

/// The trajectory and the number of steps integrated by the free-flight path.
fn fly_counting(seed: u64, rapier_everywhere: bool, steps: u64) -> (Vec<TruthState>, usize) {
    fly_from(0.0, seed, rapier_everywhere, steps)
}

fn fly_from(
    height_m: f64,
    seed: u64,
    rapier_everywhere: bool,
    steps: u64,
) -> (Vec<TruthState>, usize) {
    let mut c = PlantConfig {
        start_position_m: [0.0, 0.0, height_m],
        ..PlantConfig::default()
    };
    c.wind.mean_enu_mps = [1.0, 0.5, 0.0];
    c.wind.gust_sigma_mps = 0.8;
    c.wind.gust_sigma_vertical_mps = 0.2;
    let mut plant = Plant::new(&scene(), &c, seed).unwrap();
    plant.set_rapier_everywhere(rapier_everywhere);
    let mut free = 0;
    let states = (0..steps)
        .map(|k| {
            // Take off, fly, then cut the motors and fall back onto the ground.
            let a = if k < 3 * 1200 { commands(k) } else { [0.0; 4] };
            plant.step(a);
            if !plant.stepped_by_rapier() {
                free += 1;
            }
            plant.truth()
        })
        .collect();
    (states, free)
}

#[test]
fn same_seed_same_commands_bit_identical() {
    let a = fly(42, false, 5 * 1200);
    let b = fly(42, false, 5 * 1200);
    assert_eq!(a, b);
    let c = fly(43, false, 5 * 1200);
    assert_ne!(a, c, "the gusts differ with the seed");
}

#[test]
fn free_flight_and_rapier_paths_agree() {
    let steps = 3 * 1200;
    let (hybrid, free) = fly_from(2.0, 7, false, steps);
    let (rapier, free_r) = fly_from(2.0, 7, true, steps);
    assert_eq!(free_r, 0);
    assert_eq!(
        free, steps as usize,
        "the hybrid run stays clear of the ground"
    );
    let mut max_dp: f64 = 0.0;
    let mut max_dang: f64 = 0.0;
    for (h, r) in hybrid.iter().zip(&rapier) {
        max_dp = max_dp.max((h.position_m - r.position_m).length());
        max_dang = max_dang.max(h.attitude.angle_between(r.attitude));
    }
    let moved = (hybrid[steps as usize - 1].position_m - hybrid[0].position_m).length();
    assert!(moved > 1.0, "the flight goes somewhere: {moved}");
    eprintln!("max position difference {max_dp} m, attitude {max_dang} rad");
    // f32 rapier against the f64 integrator: ≈ 0.1 % of the distance flown.
    assert!(max_dp < 5e-3, "position difference {max_dp} m");
    assert!(max_dang < 1e-3, "attitude difference {max_dang} rad");
}

#[test]
fn both_paths_touch_down_alike() {
    // Through the handover: hover clear of the ground, cut the motors, fall back.
    let run = |rapier_everywhere: bool| {
        let mut c = PlantConfig {
            start_position_m: [0.0, 0.0, 1.5],
            ..PlantConfig::default()
        };
        c.wind.mean_enu_mps = [0.5, 0.0, 0.0];
        let mut plant = Plant::new(&Scene::default(), &c, 3).unwrap();
        plant.set_rapier_everywhere(rapier_everywhere);
        let mut free = 0;
        for k in 0..2400 {
            plant.step(if k < 600 { [0.7; 4] } else { [0.0; 4] });
            free += usize::from(!plant.stepped_by_rapier());
        }
        (plant.touchdowns().first().expect("touchdown").clone(), free)
    };
    let (h, free) = run(false);
    let (r, _) = run(true);
    assert!(
        free > 300,
        "the hybrid run used the free-flight path: {free} steps"
    );
    assert!(
        (h.time_s - r.time_s).abs() <= 2.0 / 1200.0,
        "{} vs {}",
        h.time_s,
        r.time_s
    );
    let dv = (h.vertical_speed_mps - r.vertical_speed_mps).abs();
    assert!(dv < 0.01 * r.vertical_speed_mps, "{h:?} vs {r:?}");
    let dp = (glam::DVec3::from(h.position_m) - glam::DVec3::from(r.position_m)).length();
    assert!(dp < 5e-3, "{dp}");
}

#[test]
fn plants_and_sensors_can_run_on_worker_threads() {
    // Scenarios run in parallel across seeds: both must be Send.
    fn assert_send<T: Send>(_: &T) {}
    let plant = Plant::new(&Scene::default(), &PlantConfig::default(), 1).unwrap();
    let sensors =
        sim::sensors::SensorSuite::new(&sim::sensors::SensorsConfig::default(), 1).unwrap();
    assert_send(&plant);
    assert_send(&sensors);
    let handle = std::thread::spawn(move || {
        let mut p = plant;
        p.step([0.0; 4]);
        p.tick()
    });
    assert_eq!(handle.join().unwrap(), 1);
}
