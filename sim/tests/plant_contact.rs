//! Contacts with obstacles and pits, the start-pose check, and ray casts against analytic
//! geometry.

use glam::DVec3;
use sim::plant::{CrashReason, DragParams, Plant, PlantConfig, PlantError, VehiclePart};
use sim::scene::{object_id, Ground, Material, Obstacle, Pit, Scene, Shape};

fn obstacle(name: &str, shape: Shape) -> Obstacle {
    Obstacle {
        name: Some(name.into()),
        material: Material::Diffuse,
        shape,
    }
}

fn desk_scene() -> Scene {
    Scene {
        obstacles: vec![obstacle(
            "desk",
            Shape::Box {
                center_m: [0.0, 0.0, 0.25],
                size_m: [1.2, 1.2, 0.5],
                rpy_deg: [0.0; 3],
            },
        )],
        ..Scene::default()
    }
}

fn config_at(p: [f64; 3]) -> PlantConfig {
    let mut c = PlantConfig {
        start_position_m: p,
        ..PlantConfig::default()
    };
    c.airframe.drag = DragParams::none();
    c
}

#[test]
fn dropped_onto_a_box_touches_down_on_the_obstacle() {
    // Gear 0.8 m above the ground = 0.3 m above the desk top.
    let mut plant = Plant::new(&desk_scene(), &config_at([0.0, 0.0, 0.8]), 1).unwrap();
    for _ in 0..1200 {
        plant.step([0.0; 4]);
    }
    let td = plant.touchdowns().first().expect("touchdown").clone();
    assert!(td.on_obstacle);
    assert_eq!(td.object, object_id::obstacle(0));
    assert!(
        (td.contact_point_m[2] - 0.5).abs() < 0.02,
        "{:?}",
        td.contact_point_m
    );
    let v = (2.0 * 9.80665 * 0.3f64).sqrt();
    assert!(
        (td.vertical_speed_mps - v).abs() < 0.05 * v,
        "{} vs {v}",
        td.vertical_speed_mps
    );
    assert!(plant.crash().is_none(), "{:?}", plant.crash());
    let rest = plant.layout().com_height_above_feet_m();
    assert!((plant.truth().position_m.z - (0.5 + rest)).abs() < 5e-3);
}

#[test]
fn rotor_hitting_the_side_of_a_box_is_a_crash() {
    let wall = Scene {
        obstacles: vec![obstacle(
            "wall",
            Shape::Box {
                center_m: [0.8, 0.0, 2.0],
                size_m: [0.4, 4.0, 4.0],
                rpy_deg: [0.0; 3],
            },
        )],
        ..Scene::default()
    };
    // A 12 m/s wind pushes the hovering vehicle towards the wall face at x = 0.6.
    let mut c = config_at([0.0, 0.0, 1.5]);
    c.airframe.drag = DragParams::default();
    c.wind.mean_enu_mps = [12.0, 0.0, 0.0];
    let mut plant = Plant::new(&wall, &c, 1).unwrap();
    for _ in 0..2400 {
        plant.step([0.7; 4]);
        if plant.crash().is_some() {
            break;
        }
    }
    let crash = plant.crash().expect("crash").clone();
    assert_eq!(crash.object, object_id::obstacle(0));
    match crash.reason {
        CrashReason::BodyContact {
            part: VehiclePart::Rotor(i),
        } => assert!(i == 0 || i == 2, "a front rotor hits first, got {i}"),
        other => panic!("unexpected {other:?}"),
    }
    // The rotor tips reach L/√2 + R = 0.346 m ahead of the centre of mass.
    let x = crash.position_m[0];
    assert!((x - (0.6 - 0.346)).abs() < 0.02, "x at contact {x}");
}

#[test]
fn start_inside_an_obstacle_is_refused_by_name() {
    let err = Plant::new(&desk_scene(), &config_at([0.0, 0.0, 0.0]), 1).expect_err("overlap");
    match &err {
        PlantError::StartOverlap { name, object } => {
            assert!(name.contains("desk"), "{name}");
            assert_eq!(*object, object_id::obstacle(0));
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("desk"));
    // Beside the desk is fine, and so is standing on its top (0.5 m): no touchdown then.
    assert!(Plant::new(&desk_scene(), &config_at([2.0, 0.0, 0.0]), 1).is_ok());
    let mut on_top = Plant::new(&desk_scene(), &config_at([0.0, 0.0, 0.5]), 1).unwrap();
    assert!(on_top.truth().on_ground);
    for _ in 0..600 {
        on_top.step([0.0; 4]);
    }
    assert!(on_top.touchdowns().is_empty(), "{:?}", on_top.touchdowns());
    assert!(on_top.crash().is_none());
}

#[test]
fn pit_floor_is_below_ground_level() {
    let scene = Scene {
        pits: vec![Pit {
            name: None,
            center_m: [0.0, 0.0],
            size_m: [2.0, 2.0],
            depth_m: 0.5,
            yaw_deg: 0.0,
        }],
        ..Scene::default()
    };
    let plant = Plant::new(&scene, &config_at([5.0, 0.0, 1.0]), 1).unwrap();
    let down = DVec3::NEG_Z;
    let (d, id) = plant
        .ray_cast(DVec3::new(0.3, 0.2, 1.0), down, 10.0)
        .unwrap();
    assert!((d - 1.5).abs() < 1e-4, "{d}");
    assert_eq!(id, object_id::DROP_OFF);
    let (d, id) = plant
        .ray_cast(DVec3::new(3.0, 0.0, 1.0), down, 10.0)
        .unwrap();
    assert!((d - 1.0).abs() < 1e-4);
    assert_eq!(id, object_id::GROUND);
    // A vehicle dropped into the pit lands on its floor.
    let mut plant = Plant::new(&scene, &config_at([0.0, 0.0, 0.3]), 1).unwrap();
    for _ in 0..1200 {
        plant.step([0.0; 4]);
    }
    let td = plant.touchdowns().first().expect("touchdown");
    assert_eq!(td.object, object_id::DROP_OFF);
    assert!(!td.on_obstacle);
    assert!(
        (td.contact_point_m[2] + 0.5).abs() < 0.02,
        "{:?}",
        td.contact_point_m
    );
}

#[test]
fn ray_casts_hit_each_shape_where_geometry_says() {
    let scene = Scene {
        obstacles: vec![
            // Cylinder lying along world x (pitch 90°): top at z = 0.6.
            obstacle(
                "pipe",
                Shape::Cylinder {
                    center_m: [0.0, 0.0, 0.3],
                    radius_m: 0.3,
                    length_m: 2.0,
                    rpy_deg: [0.0, 90.0, 0.0],
                },
            ),
            // Upright cone, apex at z = 1.0.
            obstacle(
                "cone",
                Shape::Cone {
                    center_m: [3.0, 0.0, 0.5],
                    radius_m: 0.5,
                    height_m: 1.0,
                    rpy_deg: [0.0; 3],
                },
            ),
            // Ramp rising along +x from z = 0 at x = 5 to z = 0.5 at x = 7.
            obstacle(
                "ramp",
                Shape::Ramp {
                    center_m: [6.0, 0.0, 0.25],
                    size_m: [2.0, 1.0, 0.5],
                    rpy_deg: [0.0; 3],
                },
            ),
            // A horizontal square of two triangles at z = 0.8.
            obstacle(
                "sheet",
                Shape::Mesh {
                    center_m: [9.0, 0.0, 0.8],
                    vertices_m: vec![
                        [-0.5, -0.5, 0.0],
                        [0.5, -0.5, 0.0],
                        [0.5, 0.5, 0.0],
                        [-0.5, 0.5, 0.0],
                    ],
                    triangles: vec![[0, 1, 2], [0, 2, 3]],
                    rpy_deg: [0.0; 3],
                },
            ),
        ],
        ..Scene::default()
    };
    let plant = Plant::new(&scene, &config_at([-5.0, 0.0, 3.0]), 1).unwrap();
    let down = DVec3::NEG_Z;
    let cases = [
        (DVec3::new(0.8, 0.0, 2.0), 1.4, object_id::obstacle(0)),
        (DVec3::new(3.0, 0.0, 3.0), 2.0, object_id::obstacle(1)),
        (
            DVec3::new(6.5, 0.0, 2.0),
            2.0 - 0.375,
            object_id::obstacle(2),
        ),
        (DVec3::new(9.2, 0.1, 2.0), 1.2, object_id::obstacle(3)),
        (DVec3::new(12.0, 0.0, 2.0), 2.0, object_id::GROUND),
    ];
    for (origin, expect, id) in cases {
        let (d, hit) = plant.ray_cast(origin, down, 10.0).expect("hit");
        assert!((d - expect).abs() < 1e-3, "{origin}: {d} vs {expect}");
        assert_eq!(hit, id, "{origin}");
    }
    // The cylinder's axis is along x: 1.2 m along x from its centre is beyond its end.
    let (_, hit) = plant
        .ray_cast(DVec3::new(1.2, 0.0, 2.0), down, 10.0)
        .unwrap();
    assert_eq!(hit, object_id::GROUND);
    // Nothing within range, and a zero direction.
    assert!(plant
        .ray_cast(DVec3::new(12.0, 0.0, 2.0), down, 1.0)
        .is_none());
    assert!(plant
        .ray_cast(DVec3::new(12.0, 0.0, 2.0), DVec3::ZERO, 5.0)
        .is_none());
}

#[test]
fn sloped_ground_ray_cast_and_resting_start() {
    let scene = Scene {
        ground: Ground {
            slope_deg: 10.0,
            slope_direction_deg: 0.0,
            ..Ground::default()
        },
        ..Scene::default()
    };
    let plant = Plant::new(&scene, &config_at([2.0, 0.0, 0.0]), 1).unwrap();
    let (d, id) = plant
        .ray_cast(DVec3::new(2.0, 0.0, 5.0), DVec3::NEG_Z, 10.0)
        .unwrap();
    let expect = 5.0 - 10f64.to_radians().tan() * 2.0;
    assert!((d - expect).abs() < 1e-3, "{d} vs {expect}");
    assert_eq!(id, object_id::GROUND);
    // Resting start on the slope: the uphill feet touch, the vehicle settles without a crash.
    let mut plant = plant;
    for _ in 0..1200 {
        plant.step([0.0; 4]);
    }
    assert!(plant.crash().is_none(), "{:?}", plant.crash());
    assert!(plant.truth().on_ground);
}
