//! The landing disc follows the airframe, and the judge's touchdown report: the exact
//! clearance, and whether the touchdown stands on the scene's terrain.

use proptest::prelude::*;
use scenarios::companion::config::CompanionConfig;
use scenarios::report::outcome::{on_terrain, touchdown_clearance};
use scenarios::runner::{RunOptions, Runner};
use sim::kinect::RendererChoice;
use sim::plant::{AirframeParams, Plant, PlantConfig, Touchdown};
use sim::scene::{object_id, Pit, Scene};
use std::path::Path;

const COMPANION_SCENE: &str = r#"
[vehicle]
start_position_m = [-1.5, 0.0, 0.0]
AIRFRAME
[sensors.depth_camera]
[companion]
search_center_m = [0.0, 0.0]
"#;

fn scenario(
    airframe: &str,
) -> Result<scenarios::format::Scenario, scenarios::format::ScenarioError> {
    let text = COMPANION_SCENE.replace("AIRFRAME", airframe);
    scenarios::format::parse(Path::new("disc.toml"), &text)
}

fn disc_of(airframe: &str) -> f64 {
    let s = scenario(airframe).unwrap();
    let options = RunOptions {
        renderer: RendererChoice::Cpu,
        ..RunOptions::default()
    };
    Runner::new(&s, &options)
        .unwrap()
        .landing_disc_radius_m()
        .unwrap()
}

#[test]
fn the_thesis_disc_is_tip_reach_plus_margin_and_the_detector_default() {
    let c = CompanionConfig::default();
    let thesis = AirframeParams::default();
    let r = c.landing_disc_radius_m(&thesis);
    assert!(
        (r - (0.31 + 0.127 + c.touchdown_margin_m)).abs() < 1e-12,
        "{r}"
    );
    assert!(
        (r - detector::THESIS_LANDING_DISC_RADIUS_M).abs() < 1e-12,
        "{r}"
    );
    assert!((r - detector::DetectorConfig::default().landing_disc_radius_m).abs() < 1e-12);
    assert!((disc_of("") - r).abs() < 1e-12);
}

#[test]
fn a_bigger_airframe_in_a_scenario_gets_a_bigger_disc() {
    let thesis = disc_of("");
    // The thesis's smaller HobbyKing frame (55 cm rotor to rotor) with the same 10" props.
    let hobbyking = disc_of("[vehicle.airframe]\nrotor_to_rotor_m = 0.55\n");
    assert!(
        (hobbyking - thesis - (0.275 - 0.31)).abs() < 1e-12,
        "{hobbyking}"
    );
    // A 90 cm frame with 14" propellers.
    let big = disc_of("[vehicle.airframe]\nrotor_to_rotor_m = 0.9\nprop_diameter_m = 0.3556\n");
    assert!(
        (big - thesis - (0.45 + 0.1778 - 0.437)).abs() < 1e-12,
        "{big} vs {thesis}"
    );
    assert!(big > thesis + 0.15);
    let s = COMPANION_SCENE.replace("AIRFRAME", "") + "touchdown_margin_m = 0.2\n";
    let s = scenarios::format::parse(Path::new("disc.toml"), &s).unwrap();
    let options = RunOptions {
        renderer: RendererChoice::Cpu,
        ..RunOptions::default()
    };
    let r = Runner::new(&s, &options)
        .unwrap()
        .landing_disc_radius_m()
        .unwrap();
    assert!((r - thesis - 0.1).abs() < 1e-12, "{r}");
}

/// `x` as a TOML number (`nan`, `inf` and `-inf` are TOML's spellings).
fn toml_number(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{x:?}")
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any propeller diameter and margin either loads, with the disc they imply, or is
    /// refused naming its field and line.
    #[test]
    fn any_propeller_and_margin_loads_or_is_located(
        d in prop_oneof![0.0f64..0.4, proptest::num::f64::ANY],
        margin in prop_oneof![0.0f64..0.5, proptest::num::f64::ANY],
    ) {
        let text = COMPANION_SCENE
            .replace("AIRFRAME", &format!("[vehicle.airframe]\nprop_diameter_m = {}\n", toml_number(d)))
            + &format!("touchdown_margin_m = {}\n", toml_number(margin));
        match scenarios::format::parse(Path::new("disc.toml"), &text) {
            Ok(s) => {
                prop_assert!(d.is_finite() && d > 0.0 && d <= 0.31, "{d}");
                prop_assert!(margin.is_finite() && (0.0..=5.0).contains(&margin), "{margin}");
                let c = s.file.companion.as_ref().unwrap();
                let r = c.landing_disc_radius_m(&s.file.vehicle.airframe);
                prop_assert!((r - (0.31 + 0.5 * d + margin)).abs() < 1e-12);
            }
            Err(e) => {
                let text = e.to_string();
                let d_ok = d.is_finite() && d > 0.0 && d <= 0.31;
                if d_ok {
                    prop_assert!(text.starts_with("disc.toml:10:1"), "{text}");
                    prop_assert!(text.contains("companion.touchdown_margin_m"), "{text}");
                } else {
                    prop_assert!(text.starts_with("disc.toml:5:1"), "{text}");
                    prop_assert!(text.contains("vehicle.airframe.prop_diameter_m"), "{text}");
                }
            }
        }
    }
}

fn touchdown_at(position: [f64; 3], contact: [f64; 3], object: u16) -> Touchdown {
    Touchdown {
        time_s: 10.0,
        position_m: position,
        attitude: glam::DQuat::IDENTITY,
        contact_point_m: contact,
        vertical_speed_mps: 0.4,
        horizontal_speed_mps: 0.0,
        tilt_deg: 0.0,
        on_obstacle: false,
        object,
    }
}

#[test]
fn a_touchdown_inside_a_pit_is_off_the_terrain_and_inside_its_volume() {
    let mut scene = Scene::default();
    scene.pits.push(Pit {
        name: Some("trench".into()),
        center_m: [3.0, 0.0],
        size_m: [4.0, 4.0],
        depth_m: 0.4,
        yaw_deg: 0.0,
    });
    let plant = Plant::new(&scene, &PlantConfig::default(), 1).unwrap();
    let standing = plant.layout().com_height_above_feet_m();
    // On the trench floor, 2 m from every wall: the old judge measured 2 m to the walls.
    let inside = touchdown_at(
        [3.0, 0.0, standing - 0.4],
        [3.1, 0.1, -0.4],
        object_id::DROP_OFF,
    );
    assert!(!on_terrain(plant.scene(), &inside));
    let c = touchdown_clearance(&plant, &inside).unwrap();
    assert_eq!(c.distance_m, 0.0);
    assert_eq!(c.nearest.name(plant.scene()), "trench");
    // On the ground beside it: terrain, and the top of a pit wall outside the footprint is
    // ground level too.
    let beside = touchdown_at([0.0, 0.0, standing], [0.1, 0.1, 0.0], object_id::GROUND);
    assert!(on_terrain(plant.scene(), &beside));
    let on_wall = touchdown_at([0.7, 0.0, standing], [0.9, 0.1, 0.0], object_id::DROP_OFF);
    assert!(on_terrain(plant.scene(), &on_wall));
    let c = touchdown_clearance(&plant, &beside).unwrap();
    assert!(c.distance_m > 0.5 && c.distance_m < 1.0, "{c:?}");
    // An obstacle is never terrain.
    let on_box = touchdown_at([0.0, 0.0, 1.0], [0.1, 0.1, 0.8], object_id::obstacle(0));
    assert!(!on_terrain(plant.scene(), &on_box));
}
