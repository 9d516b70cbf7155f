//! Free fall and touchdown against analytic values.

use sim::plant::{CrashReason, DragParams, Plant, PlantConfig};
use sim::scene::{object_id, Scene};

const G: f64 = 9.80665;

fn dropped_from(height_m: f64) -> Plant {
    let mut config = PlantConfig {
        start_position_m: [0.0, 0.0, height_m],
        ..PlantConfig::default()
    };
    config.airframe.drag = DragParams::none();
    Plant::new(&Scene::default(), &config, 11).unwrap()
}

#[test]
fn five_metre_drop_follows_free_fall_and_crashes() {
    let mut plant = dropped_from(5.0);
    let z0 = plant.truth().position_m.z;
    let mut steps = 0;
    while plant.touchdowns().is_empty() {
        plant.step([0.0; 4]);
        steps += 1;
        assert!(steps < 2400, "never touched down");
        if plant.touchdowns().is_empty() {
            let t = plant.time_s();
            let expect = z0 - 0.5 * G * t * t;
            let z = plant.truth().position_m.z;
            assert!((z - expect).abs() < 0.01, "t {t}: z {z} vs {expect}");
        }
    }
    let td = &plant.touchdowns()[0];
    let v = (2.0 * G * 5.0).sqrt();
    assert!(
        (td.vertical_speed_mps - v).abs() < 0.05 * v,
        "impact {} vs {v}",
        td.vertical_speed_mps
    );
    assert!(td.horizontal_speed_mps < 1e-3);
    assert!(td.tilt_deg < 0.5);
    assert!(!td.on_obstacle);
    assert_eq!(td.object, object_id::GROUND);
    // The fall time matches √(2h/g) to within two steps.
    let t_fall = (2.0 * 5.0 / G).sqrt();
    assert!((td.time_s - t_fall).abs() < 3.0 / 1200.0, "{}", td.time_s);
    match &plant.crash().expect("a 9.9 m/s impact is a crash").reason {
        CrashReason::HardImpact { vertical_speed_mps } => assert!(*vertical_speed_mps > 3.0),
        other => panic!("unexpected crash reason {other:?}"),
    }
}

#[test]
fn twenty_centimetre_drop_is_soft() {
    let mut plant = dropped_from(0.2);
    for _ in 0..2400 {
        plant.step([0.0; 4]);
    }
    let td = plant.touchdowns().first().expect("touched down").clone();
    let v = (2.0 * G * 0.2).sqrt();
    assert!(
        (td.vertical_speed_mps - v).abs() < 0.05 * v,
        "{}",
        td.vertical_speed_mps
    );
    assert!(plant.crash().is_none(), "{:?}", plant.crash());
    let truth = plant.truth();
    assert!(truth.on_ground);
    assert!(
        truth.velocity_mps.length() < 0.02,
        "{:?}",
        truth.velocity_mps
    );
    // Resting: the gear feet (radius 0.01 m) stand on z = 0.
    let rest = plant.layout().com_height_above_feet_m();
    assert!(
        (truth.position_m.z - rest).abs() < 5e-3,
        "{} vs {rest}",
        truth.position_m.z
    );
    // At rest an ideal accelerometer reads +g along body z.
    assert!((truth.specific_force_body_mps2.z - G).abs() < 0.05);
}

#[test]
fn resting_start_registers_no_touchdown() {
    let mut plant = dropped_from(0.0);
    for _ in 0..1200 {
        plant.step([0.0; 4]);
    }
    assert!(plant.touchdowns().is_empty(), "{:?}", plant.touchdowns());
    assert!(plant.crash().is_none());
    assert!(plant.truth().on_ground);
}

#[test]
fn a_vehicle_asleep_on_the_ground_wakes_and_takes_off() {
    let mut plant = dropped_from(0.0);
    let z_rest = plant.truth().position_m.z;
    // Disarmed, then idling (armed spin, 10 % actuator): it stays put.
    for k in 0..(6 * 1200) {
        plant.step(if k < 3 * 1200 { [0.0; 4] } else { [0.1; 4] });
    }
    assert!((plant.truth().position_m.z - z_rest).abs() < 2e-3);
    assert!(plant.truth().velocity_mps.length() < 1e-3);
    // Full throttle: thrust ≈ 2 × weight lifts it off within a second.
    for _ in 0..1200 {
        plant.step([1.0; 4]);
    }
    let t = plant.truth();
    assert!(t.position_m.z > z_rest + 1.0, "{}", t.position_m.z);
    assert!(!t.on_ground);
}

#[test]
fn rapier_takes_over_only_close_to_the_ground() {
    // Level, gear 0.3 m up: clear of the 0.1 m margin, the free-flight path steps it.
    let mut high = dropped_from(0.3);
    high.step([0.0; 4]);
    assert!(!high.stepped_by_rapier());
    // Gear 5 cm up: rapier.
    let mut low = dropped_from(0.05);
    low.step([0.0; 4]);
    assert!(low.stepped_by_rapier());
    // Falling from 0.3 m, the handover happens with the gear about 0.1 m above the ground.
    let mut handover_gear_height = None;
    for _ in 0..600 {
        high.step([0.0; 4]);
        if high.stepped_by_rapier() {
            let feet = high.layout().com_height_above_feet_m();
            handover_gear_height = Some(high.truth().position_m.z - feet);
            break;
        }
    }
    let h = handover_gear_height.expect("handed over");
    assert!((0.09..0.11).contains(&h), "{h}");
}
