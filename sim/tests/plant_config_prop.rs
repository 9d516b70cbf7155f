//! Property tests: arbitrary configuration numbers either fail validation with a named field
//! or give a plant whose steps stay finite; configuration files round-trip through TOML.

use proptest::prelude::*;
use sim::plant::{Plant, PlantConfig, PlantError};
use sim::scene::Scene;
use sim::sensors::{SensorSuite, SensorsConfig};

fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0f64..10.0,
        2 => 0.0f64..2.0,
        1 => -1e9f64..1e9,
        1 => prop::sample::select(vec![
            0.0, -0.0, 1e-300, -1e-300, 1e300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY,
        ]),
    ]
}

/// Mostly a plausible value in [lo, hi), sometimes anything.
fn field(lo: f64, hi: f64) -> BoxedStrategy<f64> {
    prop_oneof![19 => lo..hi, 1 => any_number()].boxed()
}

prop_compose! {
    fn any_config()(
        v in (
            field(0.05, 20.0), field(0.1, 3.0), field(0.01, 20.0), field(0.0, 4.0),
            field(0.0, 1.0), field(0.0, 5.0), field(0.1, 1.0), field(0.0, 5.0),
            field(0.0, 5.0), field(0.0, 5.0),
        ),
        w in (
            field(0.0, 5.0), field(0.0, 5.0), field(0.1, 20.0), field(0.0, 10.0),
            field(-20.0, 20.0), field(-20.0, 20.0), field(-5.0, 5.0), field(0.0, 5.0),
            field(0.01, 10.0), field(0.0, 50.0),
        ),
        cells in prop_oneof![9 => 3u32..4, 1 => 0u32..20],
        inertia in prop::option::of(prop::array::uniform3(field(0.1, 10.0))),
    ) -> PlantConfig {
        let v = [
            v.0, v.1, v.2, v.3, v.4, v.5, v.6, v.7, v.8, v.9, w.0, w.1, w.2, w.3, w.4, w.5, w.6,
            w.7, w.8, w.9,
        ];
        let mut c = PlantConfig::default();
        let a = &mut c.airframe;
        a.mass_kg = v[0];
        a.rotor_to_rotor_m = v[1];
        a.max_thrust_per_rotor_g = v[2] * 1000.0;
        a.motor_time_constant_s = v[3] * 0.05;
        a.thrust_expo = v[4];
        a.yaw_torque_per_thrust_m = v[5] * 0.01;
        a.gear_leg_length_m = v[6];
        a.drag.linear_n_per_mps = [v[7], v[8], v[7]];
        a.drag.quadratic_n_per_mps2 = [v[9], v[9], v[10]];
        a.drag.angular_nm_per_rps = [v[11] * 0.01; 3];
        a.inertia_kg_m2 = inertia.map(|i| i.map(|x| x * 0.01));
        c.battery.cells = cells;
        c.battery.capacity_mah = v[12] * 1000.0;
        c.battery.internal_resistance_ohm = v[13] * 0.01;
        c.wind.mean_enu_mps = [v[14], v[15], v[16]];
        c.wind.gust_sigma_mps = v[17];
        c.wind.gust_time_constant_s = v[18];
        c.start_position_m = [0.0, 0.0, v[19]];
        c
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn validates_or_steps_finitely(c in any_config(), act in prop::array::uniform4(any_number())) {
        match Plant::new(&Scene::default(), &c, 1) {
            Err(PlantError::InvalidParam(e)) => {
                prop_assert!(!e.field.is_empty());
                prop_assert!(e.to_string().starts_with(&e.field));
                prop_assert!(c.validate().is_err());
            }
            Err(other) => prop_assert!(false, "unexpected error {other}"),
            Ok(mut plant) => {
                for k in 0..600 {
                    let a = if k % 2 == 0 { act } else { [1.0, 0.0, 1.0, 0.0] };
                    plant.step(a);
                    let t = plant.truth();
                    prop_assert!(t.position_m.is_finite() && t.velocity_mps.is_finite());
                    prop_assert!(t.attitude.is_finite() && t.angular_velocity_body_rps.is_finite());
                    prop_assert!(t.specific_force_body_mps2.is_finite());
                    prop_assert!(t.thrusts_n.iter().all(|x| x.is_finite()));
                    let b = plant.battery();
                    prop_assert!(b.voltage_v.is_finite() && b.current_a.is_finite());
                }
            }
        }
    }

    #[test]
    fn sensor_configs_validate_or_sample(noise in any_number(), rate in any_number()) {
        let mut cfg = SensorsConfig::default();
        cfg.imu.gyro_noise_rps = noise;
        cfg.baro.rate_hz = rate;
        match SensorSuite::new(&cfg, 2) {
            Err(e) => prop_assert!(e.to_string().starts_with("sensors.")),
            Ok(mut s) => {
                let mut plant = Plant::new(&Scene::default(), &PlantConfig::default(), 1)
                    .map_err(|e| TestCaseError::fail(e.to_string()))?;
                for _ in 0..50 {
                    plant.step([0.0; 4]);
                    let x = s.sample(&plant);
                    prop_assert!(x.imu.gyro_rps.is_finite());
                }
            }
        }
    }
}

#[test]
fn configs_round_trip_through_toml_and_reject_unknown_fields() {
    let c = PlantConfig::default();
    let text = toml::to_string(&c).unwrap();
    let back: PlantConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, c);
    let partial: PlantConfig = toml::from_str("[airframe]\nmass_kg = 2.0\n").unwrap();
    assert_eq!(partial.airframe.mass_kg, 2.0);
    assert_eq!(partial.airframe.thrust_expo, 0.65);
    assert!(toml::from_str::<PlantConfig>("[airframe]\nmass = 2.0\n").is_err());
    let s = SensorsConfig::default();
    let back: SensorsConfig = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
    assert!(toml::from_str::<SensorsConfig>("[imu]\nnoise = 1.0\n").is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The propeller diameter is accepted exactly when it is finite, > 0 and at most the arm
    /// length; otherwise the error names the field.
    #[test]
    fn prop_diameter_is_positive_finite_and_at_most_the_arm(
        d in any_number(), rotor_to_rotor in 0.1f64..5.0,
    ) {
        let a = sim::plant::AirframeParams {
            prop_diameter_m: d,
            rotor_to_rotor_m: rotor_to_rotor,
            ..Default::default()
        };
        let ok = d.is_finite() && d > 0.0 && d <= 0.5 * rotor_to_rotor;
        match a.validate("airframe") {
            Ok(()) => {
                prop_assert!(ok, "accepted {d} with arm {}", 0.5 * rotor_to_rotor);
                prop_assert_eq!(a.prop_radius_m(), 0.5 * d);
            }
            Err(e) => {
                prop_assert!(!ok, "refused {d}: {e}");
                prop_assert_eq!(e.field.as_str(), "airframe.prop_diameter_m");
            }
        }
    }
}

#[test]
fn the_retired_prop_radius_key_is_refused_with_its_replacement() {
    let a: sim::plant::AirframeParams = toml::from_str("prop_radius_m = 0.127").unwrap();
    let e = a.validate("vehicle.airframe").unwrap_err();
    assert_eq!(e.field, "vehicle.airframe.prop_radius_m");
    assert!(e.message.contains("write prop_diameter_m = 0.254"), "{e}");
    let thesis = sim::plant::AirframeParams::default();
    assert_eq!(thesis.prop_diameter_m, 0.254);
    assert!((thesis.tip_reach_m() - 0.437).abs() < 1e-12);
}
