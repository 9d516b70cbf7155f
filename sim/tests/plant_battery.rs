//! Battery sag and drain, and the inertia of the table 2.2 layout.

use sim::plant::airframe::Layout;
use sim::plant::battery::{open_circuit_voltage, Battery};
use sim::plant::{AirframeParams, BatteryParams, Plant, PlantConfig};
use sim::scene::Scene;

#[test]
fn voltage_sags_by_current_times_resistance() {
    let p = BatteryParams::default();
    let mut b = Battery::new(&p);
    b.update(300.0, 1e-3);
    let s = b.state();
    let ocv = open_circuit_voltage(&p, 1.0);
    assert!((ocv - 12.6).abs() < 1e-12);
    // V = OCV − I·R and P = V·I hold together.
    assert!((s.voltage_v - (ocv - s.current_a * p.internal_resistance_ohm)).abs() < 1e-6);
    assert!((s.voltage_v * s.current_a - 300.0).abs() < 1e-6);
    // Twice the load sags further.
    let mut b2 = Battery::new(&p);
    b2.update(600.0, 1e-3);
    assert!(b2.state().voltage_v < s.voltage_v - 0.5 * s.current_a * p.internal_resistance_ohm);
}

#[test]
fn consumed_charge_integrates_current() {
    let p = BatteryParams::default();
    let mut b = Battery::new(&p);
    let dt = 1.0 / 1200.0;
    let mut integral_mah = 0.0;
    for _ in 0..(600 * 1200) {
        b.update(300.0, dt);
        integral_mah += b.state().current_a * dt / 3.6;
    }
    let s = b.state();
    assert!((s.consumed_mah - integral_mah).abs() < 1e-6 * integral_mah);
    // 300 W for 10 min at ≈ 11.5 V ≈ 4.3 Ah… more than the pack: it is nearly empty.
    assert!(s.remaining_fraction < 0.1, "{}", s.remaining_fraction);
    assert!(s.open_circuit_voltage_v < 11.0);
    assert!((s.remaining_fraction - (1.0 - s.consumed_mah / 4000.0).max(0.0)).abs() < 1e-9);
}

#[test]
fn the_plant_drains_the_battery_in_flight() {
    let config = PlantConfig {
        start_position_m: [0.0, 0.0, 500.0],
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(&Scene::default(), &config, 2).unwrap();
    let idle = plant.battery();
    assert!((idle.voltage_v - 12.6).abs() < 1e-9);
    let mut integral = 0.0;
    for _ in 0..1200 {
        plant.step([0.7; 4]);
        integral += plant.battery().current_a / 1200.0 / 3.6;
    }
    let b = plant.battery();
    assert!(b.current_a > 20.0, "{}", b.current_a);
    assert!((b.voltage_v - (b.open_circuit_voltage_v - b.current_a * 0.03)).abs() < 1e-6);
    assert!((b.consumed_mah - integral).abs() < 1e-6 * integral);
}

#[test]
fn inertia_of_the_table_2_2_layout() {
    let l = Layout::new(&AirframeParams::default());
    let i = l.layout_inertia_kg_m2;
    // Symmetric tensor, diagonal for the mirror-symmetric X layout.
    assert!((i.x_axis.y - i.y_axis.x).abs() < 1e-12);
    assert!(i.x_axis.y.abs() < 1e-6 && i.x_axis.z.abs() < 1e-6 && i.y_axis.z.abs() < 1e-6);
    let d = l.inertia_kg_m2;
    assert!(d.x > 0.0 && d.y > 0.0 && d.z > 0.0);
    assert!(d.z > d.x && d.z > d.y, "{d}");
    // Lower bound: the four motors alone as points at the arm tips give 4·m·L² about z.
    assert!(d.z > 4.0 * 0.062 * 0.31 * 0.31);
    // Upper bound: all 2.4 kg at the arm tips.
    assert!(d.z < 2.4 * 0.31 * 0.31);
    // Triangle inequality of a physical inertia tensor.
    assert!(d.x + d.y >= d.z && d.x + d.z >= d.y && d.y + d.z >= d.x);
    // The centre of mass sits below the plate (battery, FitPC and Kinect hang below it).
    assert!(l.com_in_frame_m.z < -0.01, "{}", l.com_in_frame_m);
}
