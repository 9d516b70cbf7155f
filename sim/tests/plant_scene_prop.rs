//! Property test: any scene that passes `Scene::validate` builds a plant (or a named error)
//! and steps without panicking or producing NaN.

use proptest::prelude::*;
use sim::plant::{Plant, PlantConfig};
use sim::scene::{Ground, Material, Obstacle, Pit, Scene, Shape};

fn size() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![4 => 0.05f64..3.0, 1 => 1e-6f64..0.05, 1 => 3.0f64..50.0]
}

fn coord() -> impl Strategy<Value = f64> + Clone {
    -6.0f64..6.0
}

fn rpy() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-360.0f64..360.0)
}

fn shape() -> impl Strategy<Value = Shape> {
    let center = prop::array::uniform3(coord());
    prop_oneof![
        (center.clone(), prop::array::uniform3(size()), rpy()).prop_map(|(c, s, r)| Shape::Box {
            center_m: c,
            size_m: s,
            rpy_deg: r
        }),
        (center.clone(), size(), size(), rpy()).prop_map(|(c, a, l, r)| Shape::Cylinder {
            center_m: c,
            radius_m: a,
            length_m: l,
            rpy_deg: r
        }),
        (center.clone(), size(), size(), rpy()).prop_map(|(c, a, h, r)| Shape::Cone {
            center_m: c,
            radius_m: a,
            height_m: h,
            rpy_deg: r
        }),
        (center.clone(), prop::array::uniform3(size()), rpy()).prop_map(|(c, s, r)| {
            Shape::Ramp {
                center_m: c,
                size_m: s,
                rpy_deg: r,
            }
        }),
        (
            center,
            prop::collection::vec(prop::array::uniform3(-2.0f64..2.0), 3..8),
            prop::collection::vec(prop::array::uniform3(0u32..8), 1..8),
            rpy()
        )
            .prop_map(|(c, v, t, r)| Shape::Mesh {
                center_m: c,
                vertices_m: v,
                triangles: t,
                rpy_deg: r
            }),
    ]
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        prop::collection::vec(shape(), 0..5),
        prop::collection::vec(
            (
                prop::array::uniform2(coord()),
                prop::array::uniform2(size()),
                size(),
                -90.0f64..90.0,
            ),
            0..3,
        ),
        prop_oneof![3 => Just(0.0), 1 => 0.0f64..44.0],
        0.0f64..360.0,
    )
        .prop_map(|(shapes, pits, slope, dir)| Scene {
            ground: Ground {
                slope_deg: slope,
                slope_direction_deg: dir,
                ..Ground::default()
            },
            obstacles: shapes
                .into_iter()
                .map(|shape| Obstacle {
                    name: None,
                    material: Material::Diffuse,
                    shape,
                })
                .collect(),
            pits: if slope == 0.0 {
                pits.into_iter()
                    .map(|(c, s, d, y)| Pit {
                        name: None,
                        center_m: c,
                        size_m: s,
                        depth_m: d,
                        yaw_deg: y,
                    })
                    .collect()
            } else {
                Vec::new()
            },
            sun_patches: Vec::new(),
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn valid_scenes_build_and_step(s in scene(), x in coord(), y in coord(), z in 0.0f64..3.0) {
        prop_assume!(s.validate().is_ok());
        let c = PlantConfig { start_position_m: [x, y, z], ..PlantConfig::default() };
        match Plant::new(&s, &c, 1) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(mut plant) => {
                for k in 0..400 {
                    plant.step(if k < 200 { [0.9, 0.8, 0.85, 0.8] } else { [0.0; 4] });
                    let t = plant.truth();
                    prop_assert!(t.position_m.is_finite() && t.attitude.is_finite());
                }
                let t = plant.truth();
                let hit = plant.ray_cast(t.position_m, t.attitude * glam::DVec3::NEG_Z, 50.0);
                if let Some((d, _)) = hit {
                    prop_assert!(d.is_finite() && d >= 0.0);
                }
            }
        }
    }
}
