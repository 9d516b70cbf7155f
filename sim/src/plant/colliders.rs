//! Rapier colliders built from the scene description and the airframe layout, and the tags
//! (`user_data`) that tell contacts and ray hits apart.
//!
//! Static geometry:
//! - ground: a half-space whose boundary is the (possibly sloped) ground plane. It was a
//!   2 km cuboid: tilted by a slope, its bounding box reached ~17 m up, every vehicle part
//!   stayed paired with it in the narrow phase, and a rotor disc 18 cm above a 1° slope was
//!   once reported touching it (procedural `garden`, seed 130); parry computes contacts
//!   with a half-space by its own routine, and that world lands;
//! - pits (level ground only): the ground half-space stays whole, and a contact-modification hook
//!   ([`PitHook`]) drops ground contacts inside a pit footprint; each pit adds its floor (a
//!   cuboid whose top is at −depth) and four wall cuboids around the footprint, tagged
//!   [`object_id::DROP_OFF`];
//! - obstacles: box → cuboid; cylinder / cone → parry cylinder / cone, whose axis is local Y,
//!   rotated by Rx(90°) onto the scene's local Z; ramp → convex hull of its 6 vertices;
//!   mesh → trimesh. `rpy_deg` is applied with [`crate::scene::rotation_from_rpy_deg`].
//!
//! Vehicle colliders (massless; the body's mass properties come from the layout): the
//! central body box, four rotor discs and four gear-foot balls with friction.

use glam::{DMat3, DQuat, DVec3, Quat, Vec3};
use rapier3d::prelude::*;

use crate::scene::{self, object_id, Pit, Scene, Shape};

use super::airframe::{AirframeParams, Layout, GEAR_FOOT_RADIUS_M, ROTOR_DISC_HALF_HEIGHT_M};

/// Which part of the vehicle a collider is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehiclePart {
    /// The central body box.
    Body,
    /// Rotor disc of motor index 0..3.
    Rotor(u8),
    /// Landing-gear foot 0..3.
    GearFoot(u8),
}

const VEHICLE_FLAG: u128 = 1 << 64;

/// Tag of a static collider: its scene object id.
pub fn static_tag(object: u16) -> u128 {
    object as u128
}

/// Tag of a vehicle collider.
pub fn vehicle_tag(part: VehiclePart) -> u128 {
    let code: u128 = match part {
        VehiclePart::Body => 0,
        VehiclePart::Rotor(i) => 1 + i as u128,
        VehiclePart::GearFoot(i) => 5 + i as u128,
    };
    VEHICLE_FLAG | code
}

/// Decodes a tag: `Ok(part)` for a vehicle collider, `Err(object id)` for static geometry.
pub fn decode_tag(tag: u128) -> Result<VehiclePart, u16> {
    if tag & VEHICLE_FLAG != 0 {
        let code = (tag & 0xFF) as u8;
        Ok(match code {
            0 => VehiclePart::Body,
            1..=4 => VehiclePart::Rotor(code - 1),
            _ => VehiclePart::GearFoot(code.saturating_sub(5).min(3)),
        })
    } else {
        Err((tag & 0xFFFF) as u16)
    }
}

/// Converts an f64 vector to rapier's f32.
#[inline]
pub fn v32(v: DVec3) -> Vec3 {
    v.as_vec3()
}

/// Converts an f64 quaternion to rapier's f32.
#[inline]
pub fn q32(q: DQuat) -> Quat {
    q.as_quat()
}

fn quat_from_rows(r: [[f64; 3]; 3]) -> DQuat {
    let m = DMat3::from_cols(
        DVec3::new(r[0][0], r[1][0], r[2][0]),
        DVec3::new(r[0][1], r[1][1], r[2][1]),
        DVec3::new(r[0][2], r[1][2], r[2][2]),
    );
    DQuat::from_mat3(&m).normalize()
}

/// Thickness of a pit wall cuboid, m.
const PIT_WALL_M: f64 = 0.5;

/// The ground plane's orientation: the rotation taking world +z to the ground normal.
pub fn ground_rotation(scene: &Scene) -> DQuat {
    let n = DVec3::from(scene.ground.normal());
    DQuat::from_rotation_arc(DVec3::Z, n.normalize())
}

/// The error of a shape rapier cannot build (degenerate hull or mesh).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("obstacles[{index}]: {message}")]
pub struct ShapeError {
    /// Obstacle index.
    pub index: usize,
    /// What went wrong.
    pub message: String,
}

/// Builds the static colliders of `scene` (ground, pits, obstacles), each tagged with its
/// object id, with friction from `scene.ground.friction`.
pub fn static_colliders(scene: &Scene) -> Result<Vec<Collider>, ShapeError> {
    let friction = scene.ground.friction as f32;
    let mut out = Vec::new();
    let gq = ground_rotation(scene);
    out.push(
        ColliderBuilder::new(SharedShape::halfspace(Vec3::Z))
            .position(Pose::from_parts(Vec3::ZERO, q32(gq)))
            .friction(friction)
            .user_data(static_tag(object_id::GROUND))
            .active_hooks(if scene.pits.is_empty() {
                ActiveHooks::empty()
            } else {
                ActiveHooks::MODIFY_SOLVER_CONTACTS
            })
            .build(),
    );
    for pit in &scene.pits {
        out.extend(pit_colliders(pit, friction));
    }
    for (index, o) in scene.obstacles.iter().enumerate() {
        let c = obstacle_collider(&o.shape).map_err(|message| ShapeError { index, message })?;
        out.push(
            c.friction(friction)
                .user_data(static_tag(object_id::obstacle(index)))
                .build(),
        );
    }
    Ok(out)
}

fn pit_colliders(pit: &Pit, friction: f32) -> Vec<Collider> {
    let q = DQuat::from_rotation_z(pit.yaw_deg.to_radians());
    let c = DVec3::new(pit.center_m[0], pit.center_m[1], 0.0);
    let (hx, hy, d) = (0.5 * pit.size_m[0], 0.5 * pit.size_m[1], pit.depth_m);
    let w = PIT_WALL_M;
    // (local centre, half extents)
    let floor_half_t = 2.0;
    let pieces = [
        (
            DVec3::new(0.0, 0.0, -d - floor_half_t),
            DVec3::new(hx + w, hy + w, floor_half_t),
        ),
        (
            DVec3::new(hx + 0.5 * w, 0.0, -0.5 * d),
            DVec3::new(0.5 * w, hy + w, 0.5 * d),
        ),
        (
            DVec3::new(-hx - 0.5 * w, 0.0, -0.5 * d),
            DVec3::new(0.5 * w, hy + w, 0.5 * d),
        ),
        (
            DVec3::new(0.0, hy + 0.5 * w, -0.5 * d),
            DVec3::new(hx, 0.5 * w, 0.5 * d),
        ),
        (
            DVec3::new(0.0, -hy - 0.5 * w, -0.5 * d),
            DVec3::new(hx, 0.5 * w, 0.5 * d),
        ),
    ];
    pieces
        .iter()
        .map(|(p, h)| {
            ColliderBuilder::cuboid(h.x as f32, h.y as f32, h.z as f32)
                .position(Pose::from_parts(v32(c + q * *p), q32(q)))
                .friction(friction)
                .user_data(static_tag(object_id::DROP_OFF))
                .build()
        })
        .collect()
}

fn obstacle_collider(shape: &Shape) -> Result<ColliderBuilder, String> {
    let center = DVec3::from(shape.center());
    let rot = quat_from_rows(scene::rotation_from_rpy_deg(shape.rpy_deg()));
    let y_to_z = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let pose = |q: DQuat| Pose::from_parts(v32(center), q32(q));
    Ok(match shape {
        Shape::Box { size_m, .. } => ColliderBuilder::cuboid(
            (0.5 * size_m[0]) as f32,
            (0.5 * size_m[1]) as f32,
            (0.5 * size_m[2]) as f32,
        )
        .position(pose(rot)),
        Shape::Cylinder {
            radius_m, length_m, ..
        } => ColliderBuilder::cylinder((0.5 * length_m) as f32, *radius_m as f32)
            .position(pose(rot * y_to_z)),
        Shape::Cone {
            radius_m, height_m, ..
        } => ColliderBuilder::cone((0.5 * height_m) as f32, *radius_m as f32)
            .position(pose(rot * y_to_z)),
        Shape::Ramp { size_m, .. } => {
            let [x, y, z] = size_m.map(|s| (0.5 * s) as f32);
            let pts = [
                Vec3::new(-x, -y, -z),
                Vec3::new(x, -y, -z),
                Vec3::new(-x, y, -z),
                Vec3::new(x, y, -z),
                Vec3::new(x, -y, z),
                Vec3::new(x, y, z),
            ];
            ColliderBuilder::convex_hull(&pts)
                .ok_or_else(|| "ramp: degenerate convex hull".to_string())?
                .position(pose(rot))
        }
        Shape::Mesh {
            vertices_m,
            triangles,
            ..
        } => {
            let verts: Vec<Vec3> = vertices_m
                .iter()
                .map(|v| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32))
                .collect();
            ColliderBuilder::trimesh(verts, triangles.clone())
                .map_err(|e| format!("mesh: {e}"))?
                .position(pose(rot))
        }
    })
}

/// Builds the vehicle colliders (positions relative to the centre of mass), tagged.
pub fn vehicle_colliders(p: &AirframeParams, layout: &Layout) -> Vec<Collider> {
    let mut out = Vec::with_capacity(9);
    let h = layout.body_box_half_m;
    out.push(
        ColliderBuilder::cuboid(h.x as f32, h.y as f32, h.z as f32)
            .translation(v32(layout.body_box_center_m))
            .density(0.0)
            .user_data(vehicle_tag(VehiclePart::Body))
            .build(),
    );
    let y_to_z = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    for (i, r) in layout.rotor_positions_m.iter().enumerate() {
        out.push(
            ColliderBuilder::cylinder(ROTOR_DISC_HALF_HEIGHT_M as f32, p.prop_radius_m() as f32)
                .position(Pose::from_parts(v32(*r), y_to_z))
                .density(0.0)
                .user_data(vehicle_tag(VehiclePart::Rotor(i as u8)))
                .build(),
        );
    }
    for (i, f) in layout.gear_feet_m.iter().enumerate() {
        out.push(
            ColliderBuilder::ball(GEAR_FOOT_RADIUS_M as f32)
                .translation(v32(*f))
                .density(0.0)
                .friction(p.gear_friction as f32)
                .user_data(vehicle_tag(VehiclePart::GearFoot(i as u8)))
                .build(),
        );
    }
    out
}

/// Contact hook that removes ground contacts inside pit footprints (the pit "cuts" the
/// ground cuboid).
pub struct PitHook {
    /// The scene's pits.
    pub pits: Vec<Pit>,
}

impl PitHook {
    /// Whether world point (x, y) lies over a pit.
    pub fn in_pit(&self, x: f64, y: f64) -> bool {
        self.pits.iter().any(|p| p.contains(x, y))
    }
}

impl PhysicsHooks for PitHook {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let ground_is_1 =
            context.colliders[context.collider1].user_data == static_tag(object_id::GROUND);
        if let Some(m) = context.rigid_mut() {
            m.solver_contacts.retain(|c| {
                let p = if ground_is_1 { c.anchor1 } else { c.anchor2 };
                !self.in_pit(p.x as f64, p.y as f64)
            });
        }
    }
}
