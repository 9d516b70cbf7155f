//! The clearance judge: the exact distance between the vehicle's shape at a pose and every
//! obstacle and drop-off of the scene.
//!
//! The vehicle's shape, built from the airframe ([`super::airframe::Layout`]): the central
//! body box, four arm tubes (capsules of [`ARM_RADIUS_M`] from the hub to each motor), the
//! four propeller discs (cylinders of the propeller radius at the prop height, as the rotor
//! colliders) and four gear legs ending in their feet (capsules of the foot radius). The
//! obstacles are the scene's obstacle colliders, the same shapes the physics uses
//! ([`super::colliders::static_colliders`]). A pit is the empty volume it cuts out of the
//! ground: a box of its footprint from its floor up to ground level; a vehicle standing in a
//! pit overlaps it (distance 0), one beside it is measured to its rim.
//!
//! Every distance is one parry distance query per vehicle part and obstacle (GJK on the
//! convex pairs, the mesh's bounding-volume tree for a mesh): no rays, no sampling, so a
//! table top at any height, a thin pole or a pit wall is measured exactly. The query runs
//! in single precision about the vehicle's position (shapes are moved there first), so
//! distances are good to a few micrometres anywhere in the scene.

use glam::{DQuat, DVec3};
use rapier3d::parry::query;
use rapier3d::parry::shape::{Capsule, Cuboid, Cylinder, SharedShape};
use rapier3d::prelude::Pose;

use crate::scene::{object_id, Scene};

use super::airframe::{
    AirframeParams, Layout, ARM_RADIUS_M, GEAR_FOOT_RADIUS_M, ROTOR_DISC_HALF_HEIGHT_M,
};
use super::colliders::{self, ShapeError};

/// A part of the vehicle's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    /// The central body box (electronics stack, battery, Kinect).
    Body,
    /// Arm tube of motor index 0..3.
    Arm(u8),
    /// Propeller disc of motor index 0..3.
    Propeller(u8),
    /// Landing-gear leg and foot 0..3.
    Leg(u8),
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Part::Body => write!(f, "body"),
            Part::Arm(i) => write!(f, "arm {}", i + 1),
            Part::Propeller(i) => write!(f, "propeller {}", i + 1),
            Part::Leg(i) => write!(f, "gear leg {}", i + 1),
        }
    }
}

/// What the nearest distance was measured to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Nearest {
    /// Obstacle index (0-based, file order).
    Obstacle(usize),
    /// Pit index (0-based, file order).
    Pit(usize),
}

impl Nearest {
    /// Its name for reports: the obstacle's or pit's name, else `obstacle N` / `pit N`.
    pub fn name(&self, scene: &Scene) -> String {
        match *self {
            Nearest::Obstacle(i) if i < scene.obstacles.len() => scene.obstacle_name(i),
            Nearest::Obstacle(i) => format!("obstacle {i}"),
            Nearest::Pit(i) => scene
                .pits
                .get(i)
                .and_then(|p| p.name.clone())
                .unwrap_or_else(|| format!("pit {i}")),
        }
    }
}

/// The smallest distance between the vehicle and the scene's obstacles and pits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Distance between the nearest vehicle part and the nearest obstacle or pit volume, m
    /// (0 when they touch or overlap).
    pub distance_m: f64,
    /// The vehicle part it was measured from.
    pub part: Part,
    /// What it was measured to.
    pub nearest: Nearest,
}

/// A shape placed in some frame: translation, rotation, shape.
#[derive(Clone)]
struct Placed {
    at: DVec3,
    rotation: DQuat,
    shape: SharedShape,
}

/// The vehicle shape and the obstacle shapes of one scene, ready to be queried at any pose.
#[derive(Clone)]
pub struct ClearanceJudge {
    vehicle: Vec<(Part, Placed)>,
    obstacles: Vec<(Nearest, Placed)>,
}

impl std::fmt::Debug for ClearanceJudge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClearanceJudge")
            .field("vehicle_parts", &self.vehicle.len())
            .field("obstacles", &self.obstacles.len())
            .finish()
    }
}

fn capsule(a: DVec3, b: DVec3, radius: f64) -> Placed {
    Placed {
        at: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
        shape: SharedShape::new(Capsule::new(a.as_vec3(), b.as_vec3(), radius as f32)),
    }
}

/// The vehicle's parts in body axes about its centre of mass.
fn vehicle_parts(airframe: &AirframeParams, layout: &Layout) -> Vec<(Part, Placed)> {
    let mut out = Vec::with_capacity(13);
    out.push((
        Part::Body,
        Placed {
            at: layout.body_box_center_m,
            rotation: DQuat::IDENTITY,
            shape: SharedShape::new(Cuboid::new(layout.body_box_half_m.as_vec3())),
        },
    ));
    for (i, [a, b]) in layout.arm_segments_m.iter().enumerate() {
        out.push((Part::Arm(i as u8), capsule(*a, *b, ARM_RADIUS_M)));
    }
    // parry's cylinder axis is local y; the discs lie in the body xy plane.
    let y_to_z = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    for (i, r) in layout.rotor_positions_m.iter().enumerate() {
        out.push((
            Part::Propeller(i as u8),
            Placed {
                at: *r,
                rotation: y_to_z,
                shape: SharedShape::new(Cylinder::new(
                    ROTOR_DISC_HALF_HEIGHT_M as f32,
                    airframe.prop_radius_m() as f32,
                )),
            },
        ));
    }
    for (i, [top, foot]) in layout.gear_legs_m.iter().enumerate() {
        out.push((Part::Leg(i as u8), capsule(*top, *foot, GEAR_FOOT_RADIUS_M)));
    }
    out
}

impl ClearanceJudge {
    /// The judge of the vehicle `airframe` in `scene`. Errors: an obstacle shape that cannot
    /// be built (the plant refuses the same scene).
    pub fn new(scene: &Scene, airframe: &AirframeParams) -> Result<ClearanceJudge, ShapeError> {
        let layout = Layout::new(airframe);
        let mut obstacles = Vec::with_capacity(scene.obstacles.len() + scene.pits.len());
        for c in colliders::static_colliders(scene)? {
            let Err(id) = colliders::decode_tag(c.user_data) else {
                continue;
            };
            let Some(index) = object_id::obstacle_index(id) else {
                continue;
            };
            let pose = c.position();
            obstacles.push((
                Nearest::Obstacle(index),
                Placed {
                    at: pose.translation.as_dvec3(),
                    rotation: pose.rotation.as_dquat(),
                    shape: c.shared_shape().clone(),
                },
            ));
        }
        for (index, pit) in scene.pits.iter().enumerate() {
            let half = DVec3::new(0.5 * pit.size_m[0], 0.5 * pit.size_m[1], 0.5 * pit.depth_m);
            obstacles.push((
                Nearest::Pit(index),
                Placed {
                    at: DVec3::new(pit.center_m[0], pit.center_m[1], -half.z),
                    rotation: DQuat::from_rotation_z(pit.yaw_deg.to_radians()),
                    shape: SharedShape::new(Cuboid::new(half.as_vec3())),
                },
            ));
        }
        Ok(ClearanceJudge {
            vehicle: vehicle_parts(airframe, &layout),
            obstacles,
        })
    }

    /// The clearance of the vehicle with its centre of mass at `position` (world) and
    /// attitude `attitude` (body FLU → world ENU); `None` when the scene has no obstacle and
    /// no pit. Non-finite poses give `None` too.
    pub fn at(&self, position: DVec3, attitude: DQuat) -> Option<Clearance> {
        if !position.is_finite() || !attitude.is_finite() {
            return None;
        }
        let attitude = attitude.normalize();
        let mut best: Option<Clearance> = None;
        for (part, p) in &self.vehicle {
            // Everything is placed relative to `position`, so single precision stays exact.
            let vehicle_pose = pose(attitude * p.at, attitude * p.rotation);
            for (nearest, o) in &self.obstacles {
                let obstacle_pose = pose(o.at - position, o.rotation);
                let Ok(d) = query::distance(&vehicle_pose, &*p.shape, &obstacle_pose, &*o.shape)
                else {
                    continue;
                };
                let d = f64::from(d.distance).max(0.0);
                if best.is_none_or(|b| d < b.distance_m) {
                    best = Some(Clearance {
                        distance_m: d,
                        part: *part,
                        nearest: *nearest,
                    });
                }
            }
        }
        best
    }

    /// How many vehicle parts and obstacle volumes the judge measures between.
    pub fn counts(&self) -> (usize, usize) {
        (self.vehicle.len(), self.obstacles.len())
    }
}

fn pose(at: DVec3, rotation: DQuat) -> Pose {
    Pose::from_parts(at.as_vec3(), rotation.as_quat())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Material, Obstacle, Pit, Shape};

    fn thesis() -> AirframeParams {
        AirframeParams::default()
    }

    fn level() -> DQuat {
        DQuat::IDENTITY
    }

    /// The centre-of-mass height of the vehicle standing on level ground.
    fn standing_z(a: &AirframeParams) -> f64 {
        Layout::new(a).com_height_above_feet_m()
    }

    fn box_at(center: [f64; 3], size: [f64; 3]) -> Obstacle {
        Obstacle {
            name: None,
            material: Material::default(),
            shape: Shape::Box {
                center_m: center,
                size_m: size,
                rpy_deg: [0.0; 3],
            },
        }
    }

    #[test]
    fn a_box_beside_a_propeller_is_measured_to_the_tip() {
        let a = thesis();
        let l = Layout::new(&a);
        let z = standing_z(&a);
        // Propeller 3 (front left, +x +y) reaches furthest along (1, 1)/√2; a tall box whose
        // face is normal to x sees the disc's extreme x: rotor x + prop radius.
        let tip_x = l.rotor_positions_m[2].x + a.prop_radius_m();
        let gap = 0.2;
        let mut scene = Scene::default();
        scene
            .obstacles
            .push(box_at([tip_x + gap + 0.5, 0.0, 1.0], [1.0, 4.0, 2.0]));
        let judge = ClearanceJudge::new(&scene, &a).unwrap();
        let c = judge.at(DVec3::new(0.0, 0.0, z), level()).unwrap();
        assert!((c.distance_m - gap).abs() < 1e-4, "{c:?}");
        assert!(matches!(c.part, Part::Propeller(0 | 2)), "{c:?}");
        assert_eq!(c.nearest, Nearest::Obstacle(0));
    }

    /// The lowest and highest world z of propeller disc `i` of a level vehicle at `z`.
    fn disc_z(a: &AirframeParams, z: f64, i: usize) -> (f64, f64) {
        let r = Layout::new(a).rotor_positions_m[i];
        (
            z + r.z - ROTOR_DISC_HALF_HEIGHT_M,
            z + r.z + ROTOR_DISC_HALF_HEIGHT_M,
        )
    }

    #[test]
    fn a_table_top_at_0_8_m_is_seen_above_and_beside() {
        // The old judge cast rays at 0.6 and 1.0 m: a top between them was invisible.
        let a = thesis();
        let z = standing_z(&a);
        let l = Layout::new(&a);
        let mut scene = Scene::default();
        // A 3 cm top from 0.785 to 0.815 m, no legs, reaching over the vehicle's centre.
        scene
            .obstacles
            .push(box_at([1.0, 0.0, 0.8], [2.0, 2.0, 0.03]));
        let judge = ClearanceJudge::new(&scene, &a).unwrap();
        let c = judge.at(DVec3::new(0.0, 0.0, z), level()).unwrap();
        // Under it: the highest point of the vehicle is a propeller disc's top face.
        let top = (0..4)
            .map(|i| disc_z(&a, z, i).1)
            .fold(f64::NEG_INFINITY, f64::max);
        let body_top = z + l.body_box_center_m.z + l.body_box_half_m.z;
        let expected = 0.785 - top.max(body_top);
        assert!(
            (c.distance_m - expected).abs() < 1e-4,
            "{c:?} against {expected}"
        );
        // Beside it, the top's edge (x = 0) 0.3 m beyond the front tips, 0.785 m up: the
        // distance from the disc's upper outer edge to the top's lower edge.
        let tip_x = l.rotor_positions_m[0].x + a.prop_radius_m();
        let c = judge.at(DVec3::new(-tip_x - 0.3, 0.0, z), level()).unwrap();
        let expected = 0.3f64.hypot(0.785 - disc_z(&a, z, 0).1);
        assert!(
            (c.distance_m - expected).abs() < 1e-4,
            "{c:?} against {expected}"
        );
        assert!(matches!(c.part, Part::Propeller(_)), "{c:?}");
    }

    #[test]
    fn a_thin_pole_between_the_old_rays_is_measured() {
        let a = thesis();
        let z = standing_z(&a);
        let l = Layout::new(&a);
        // A horizontal 2 cm bar along y at 0.2 m (between the old 0.1 and 0.3 m rays), 0.15 m
        // beyond the front propeller tips.
        let tip_x = l.rotor_positions_m[0].x + a.prop_radius_m();
        let mut scene = Scene::default();
        scene.obstacles.push(Obstacle {
            name: Some("bar".into()),
            material: Material::default(),
            shape: Shape::Cylinder {
                center_m: [tip_x + 0.15 + 0.01, 0.0, 0.2],
                radius_m: 0.01,
                length_m: 4.0,
                rpy_deg: [90.0, 0.0, 0.0],
            },
        });
        let judge = ClearanceJudge::new(&scene, &a).unwrap();
        let c = judge.at(DVec3::new(0.0, 0.0, z), level()).unwrap();
        // Nearest: the disc's outer edge to the bar's axis, less the bar's radius.
        let (lo, hi) = disc_z(&a, z, 0);
        let dz = if 0.2 < lo {
            lo - 0.2
        } else if 0.2 > hi {
            0.2 - hi
        } else {
            0.0
        };
        let expected = (0.15f64 + 0.01).hypot(dz) - 0.01;
        assert!(
            (c.distance_m - expected).abs() < 1e-4,
            "{c:?} against {expected}"
        );
        assert_eq!(c.nearest.name(&scene), "bar");
        // A vertical 1 cm pole 2.5° off the x axis, where 5° ray steps pass either side of
        // it at 1 m: measured to the body box's corner region or a disc edge all the same.
        let mut scene = Scene::default();
        let (s, co) = 2.5f64.to_radians().sin_cos();
        let r = 1.0;
        scene.obstacles.push(Obstacle {
            name: Some("pole".into()),
            material: Material::default(),
            shape: Shape::Cylinder {
                center_m: [r * co, r * s, 1.0],
                radius_m: 0.005,
                length_m: 2.0,
                rpy_deg: [0.0; 3],
            },
        });
        let judge = ClearanceJudge::new(&scene, &a).unwrap();
        let c = judge.at(DVec3::new(0.0, 0.0, z), level()).unwrap();
        // The nearest disc: horizontal distance from its axis to the pole's, less both radii.
        let expected = l
            .rotor_positions_m
            .iter()
            .map(|p| (p.x - r * co).hypot(p.y - r * s) - a.prop_radius_m() - 0.005)
            .fold(f64::INFINITY, f64::min);
        assert!(
            (c.distance_m - expected).abs() < 1e-4,
            "{c:?} against {expected}"
        );
    }

    #[test]
    fn a_bigger_propeller_is_closer() {
        let mut scene = Scene::default();
        scene
            .obstacles
            .push(box_at([1.5, 0.0, 1.0], [1.0, 4.0, 2.0]));
        let small = thesis();
        let big = AirframeParams {
            prop_diameter_m: 0.3048,
            ..thesis()
        };
        let at = |a: &AirframeParams| {
            ClearanceJudge::new(&scene, a)
                .unwrap()
                .at(DVec3::new(0.0, 0.0, standing_z(a)), level())
                .unwrap()
                .distance_m
        };
        // 12" instead of 10": the tip is 2.54 cm further out.
        assert!((at(&small) - at(&big) - 0.0254).abs() < 1e-4);
    }

    #[test]
    fn touching_and_overlapping_read_zero() {
        let a = thesis();
        let mut scene = Scene::default();
        scene
            .obstacles
            .push(box_at([0.0, 0.0, 0.5], [0.2, 0.2, 0.2]));
        let judge = ClearanceJudge::new(&scene, &a).unwrap();
        let c = judge.at(DVec3::new(0.0, 0.0, 0.5), level()).unwrap();
        assert_eq!(c.distance_m, 0.0);
    }

    #[test]
    fn no_obstacle_no_clearance_and_bad_poses_give_none() {
        let judge = ClearanceJudge::new(&Scene::default(), &thesis()).unwrap();
        assert!(judge.at(DVec3::ZERO, level()).is_none());
        let mut scene = Scene::default();
        scene
            .obstacles
            .push(box_at([3.0, 0.0, 0.5], [1.0, 1.0, 1.0]));
        let judge = ClearanceJudge::new(&scene, &thesis()).unwrap();
        assert!(judge.at(DVec3::new(f64::NAN, 0.0, 0.0), level()).is_none());
        assert!(judge
            .at(DVec3::ZERO, DQuat::from_xyzw(f64::INFINITY, 0.0, 0.0, 1.0))
            .is_none());
        assert_eq!(judge.counts(), (13, 1));
    }

    #[test]
    fn a_pit_is_measured_to_its_rim_and_standing_in_it_reads_zero() {
        let a = thesis();
        let z = standing_z(&a);
        let mut scene = Scene::default();
        scene.pits.push(Pit {
            name: Some("trench".into()),
            center_m: [0.0, 0.0],
            size_m: [2.0, 2.0],
            depth_m: 0.5,
            yaw_deg: 0.0,
        });
        let judge = ClearanceJudge::new(&scene, &a).unwrap();
        // Inside, on the pit floor: the vehicle is in the pit's volume.
        let c = judge.at(DVec3::new(0.0, 0.0, z - 0.5), level()).unwrap();
        assert_eq!(c.distance_m, 0.0);
        assert_eq!(c.nearest, Nearest::Pit(0));
        assert_eq!(c.nearest.name(&scene), "trench");
        // Beside it on the upper ground, its centre 2 m from the pit's centre (1 m from the
        // rim at x = −1): the rim edge (x = −1, z = 0) is nearest to either a gear foot on
        // the ground or the lower outer edge of a front propeller disc.
        let l = Layout::new(&a);
        let rim = -1.0;
        let foot = l
            .gear_feet_m
            .iter()
            .map(|f| rim - (-2.0 + f.x + GEAR_FOOT_RADIUS_M));
        let prop = l.rotor_positions_m.iter().map(|r| {
            let tip_x = -2.0 + r.x + a.prop_radius_m();
            let bottom_z = z + r.z - ROTOR_DISC_HALF_HEIGHT_M;
            (rim - tip_x).hypot(bottom_z)
        });
        let expected = foot.chain(prop).fold(f64::INFINITY, f64::min);
        let c = judge.at(DVec3::new(-2.0, 0.0, z), level()).unwrap();
        assert!(
            (c.distance_m - expected).abs() < 1e-4,
            "{c:?} against {expected}"
        );
        assert!(c.distance_m > 0.5 && c.distance_m < 1.0, "{c:?}");
    }
}
