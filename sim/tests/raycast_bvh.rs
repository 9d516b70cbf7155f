//! The ray caster's hierarchy and the CPU renderer's per-row culling only skip work: on random
//! scenes of every primitive kind, every cast and every rendered pixel equals, bit for bit,
//! testing every obstacle in file order. Plus GPU/CPU agreement over hundreds of obstacles.

mod kinect_common;

use glam::{DMat3, DQuat, DVec3};
use kinect_common::{att, cpu, gpu, shot, Agreement};
use proptest::prelude::*;
use sim::kinect::camera::{CameraPose, Intrinsics};
use sim::kinect::cpu::CpuRenderer;
use sim::kinect::raycast::RayScene;
use sim::kinect::render::RenderOutput;
use sim::kinect::KinectConfig;
use sim::scene::{object_id, scattered_obstacles, Material, Obstacle, Scene, Shape};

fn v3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

fn rpy() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        Just([0.0; 3]),
        [-180.0..180.0f64, -90.0..90.0f64, -180.0..180.0f64],
        // Quarter turns: faces exactly axis-aligned, boxes touching, equal depths.
        (0..4i32, 0..4i32, 0..4i32).prop_map(|(a, b, c)| [
            90.0 * a as f64,
            90.0 * b as f64,
            90.0 * c as f64
        ]),
    ]
}

fn size() -> impl Strategy<Value = f64> {
    0.05..2.0f64
}

/// Every kind of primitive, anywhere in a 6 m cube, any orientation.
fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (v3(3.0), [size(), size(), size()], rpy()).prop_map(|(c, s, r)| Shape::Box {
            center_m: c,
            size_m: s,
            rpy_deg: r,
        }),
        (v3(3.0), size(), size(), rpy()).prop_map(|(c, radius_m, length_m, r)| {
            Shape::Cylinder {
                center_m: c,
                radius_m,
                length_m,
                rpy_deg: r,
            }
        }),
        (v3(3.0), size(), size(), rpy()).prop_map(|(c, radius_m, height_m, r)| Shape::Cone {
            center_m: c,
            radius_m,
            height_m,
            rpy_deg: r,
        }),
        (v3(3.0), [size(), size(), size()], rpy()).prop_map(|(c, s, r)| Shape::Ramp {
            center_m: c,
            size_m: s,
            rpy_deg: r,
        }),
        (v3(3.0), prop::collection::vec(v3(0.8), 4), rpy()).prop_map(|(c, v, r)| {
            Shape::Mesh {
                center_m: c,
                vertices_m: v,
                triangles: vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
                rpy_deg: r,
            }
        }),
    ]
}

/// Up to 60 obstacles, some of them exact copies of earlier ones (equal depths: the tie
/// between them must go the same way).
fn scene() -> impl Strategy<Value = Scene> {
    (
        prop::collection::vec(shape(), 0..60),
        prop::collection::vec(any::<prop::sample::Index>(), 0..4),
    )
        .prop_map(|(shapes, copies)| {
            let mut obstacles: Vec<Obstacle> = shapes
                .into_iter()
                .map(|shape| Obstacle {
                    name: None,
                    material: Material::Diffuse,
                    shape,
                })
                .collect();
            if !obstacles.is_empty() {
                for c in copies {
                    let o = obstacles[c.index(obstacles.len())].clone();
                    obstacles.push(o);
                }
            }
            Scene {
                obstacles,
                ..Scene::default()
            }
        })
}

fn same_hit(a: Option<sim::kinect::ray::Hit>, b: Option<sim::kinect::ray::Hit>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => {
            a.t.to_bits() == b.t.to_bits()
                && a.id == b.id
                && a.normal.to_array().map(f64::to_bits) == b.normal.to_array().map(f64::to_bits)
        }
        _ => false,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Random rays, half of them aimed at an obstacle's centre: the hierarchy's nearest hit
    /// is the file-order scan's, bit for bit in t, id and normal.
    #[test]
    fn hierarchy_cast_equals_the_linear_scan(
        scene in scene(),
        rays in prop::collection::vec((v3(8.0), v3(1.0), any::<prop::sample::Index>(), 0.1..120.0f64, any::<bool>()), 64),
    ) {
        let rs = RayScene::new(&scene);
        for (o, jitter, target, t_max, aimed) in rays {
            let o = DVec3::from_array(o);
            let mut d = DVec3::from_array(jitter);
            if aimed && !scene.obstacles.is_empty() {
                let shape = &scene.obstacles[target.index(scene.obstacles.len())].shape;
                let c = DVec3::from_array(shape.center());
                // Straight at the centre: it lies inside every solid primitive (a mesh's
                // `center_m` is only its vertices' origin), so with t_max >= 1 the ray
                // must hit something.
                let exact = rs.cast_obstacles(o, c - o, t_max);
                prop_assert!(same_hit(exact, rs.cast_obstacles_linear(o, c - o, t_max)));
                if t_max >= 1.0 && !matches!(shape, Shape::Mesh { .. }) && (c - o).length() > 1e-3 {
                    prop_assert!(exact.is_some(), "a ray through a solid's centre missed: o = {o}, c = {c}");
                }
                d = c - o + 0.2 * d;
            }
            if d.length_squared() < 1e-6 {
                continue;
            }
            let fast = rs.cast_obstacles(o, d, t_max);
            let slow = rs.cast_obstacles_linear(o, d, t_max);
            prop_assert!(same_hit(fast, slow), "o = {o}, d = {d}, t_max = {t_max}: {fast:?} vs {slow:?}");
            // Axis-aligned rays (zero direction components) take the slab test's other branch.
            let axis = DVec3::new(0.0, 0.0, -d.z.signum());
            prop_assert!(same_hit(rs.cast_obstacles(o, axis, t_max), rs.cast_obstacles_linear(o, axis, t_max)));
        }
    }

    /// A small camera anywhere above or among the obstacles, any attitude: the culled render
    /// (camera and projector views) equals the render testing every obstacle per pixel.
    #[test]
    fn culled_render_equals_the_reference_render(
        scene in scene(),
        pos in (-3.0..3.0f64, -3.0..3.0f64, 0.2..6.0f64),
        q in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
    ) {
        let q = DQuat::from_xyzw(q.0, q.1, q.2, q.3);
        prop_assume!(q.length() > 0.1);
        let pose = CameraPose { position_m: DVec3::new(pos.0, pos.1, pos.2), orientation: q.normalize() };
        let k = Intrinsics { fx: 58.0, fy: 58.0, cx: 39.5, cy: 29.5 };
        let r = CpuRenderer::new(&scene);
        let mut fast = RenderOutput::default();
        let mut slow = RenderOutput::default();
        fast.resize(80, 60, true);
        slow.resize(80, 60, true);
        r.render(&pose, &k, Some(0.075), &mut fast);
        r.render_reference(&pose, &k, Some(0.075), &mut slow);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        prop_assert_eq!(&fast.id, &slow.id);
        prop_assert_eq!(bits(&fast.z_m), bits(&slow.z_m));
        prop_assert_eq!(bits(&fast.cos_incidence), bits(&slow.cos_incidence));
        prop_assert_eq!(bits(&fast.projector_z_m), bits(&slow.projector_z_m));
    }
}

/// 400 obstacles over a 5 m square, dozens of them in view: the GPU and CPU renderers still
/// agree on ≥ 99 % of the pixels, in depth and in object id.
#[test]
fn gpu_and_cpu_agree_over_hundreds_of_obstacles() {
    let scene = Scene {
        obstacles: scattered_obstacles(400, 17, [0.0, 0.0], 0.0, 2.5),
        ..Scene::default()
    };
    scene.validate().unwrap();
    let cfg = KinectConfig::ideal();
    let mut g = gpu(&scene, &cfg, 1);
    let mut c = cpu(&scene, &cfg, 1);
    for (pos, q) in [
        (DVec3::new(0.0, 0.0, 2.5), att(0.0, 0.0, 0.0)),
        (DVec3::new(0.6, -0.4, 1.8), att(10.0, -15.0, 35.0)),
    ] {
        let on_gpu = shot(&mut g, pos, q);
        let on_cpu = shot(&mut c, pos, q);
        let mut seen: Vec<u16> = on_cpu
            .1
            .iter()
            .copied()
            .filter(|&id| object_id::obstacle_index(id).is_some())
            .collect();
        seen.sort_unstable();
        seen.dedup();
        assert!(seen.len() >= 50, "obstacles in view: {}", seen.len());
        let a = Agreement::of(&on_gpu, &on_cpu);
        eprintln!(
            "{} obstacles in view: depth agreement {:.4}, id agreement {:.4}",
            seen.len(),
            a.depth_fraction(),
            a.id_fraction()
        );
        assert!(a.valid_in_both > a.pixels * 9 / 10);
        a.assert_at_least(0.99);
    }
}

#[test]
fn frustum_keeps_what_its_rays_hit() {
    // A row of pixels seen straight down, and a box under its middle pixel only.
    let k = Intrinsics {
        fx: 100.0,
        fy: 100.0,
        cx: 50.0,
        cy: 50.0,
    };
    let rot = DMat3::from_diagonal(DVec3::new(1.0, -1.0, -1.0));
    let o = DVec3::new(0.0, 0.0, 2.0);
    let f = sim::kinect::raycast::Frustum::of_pixels(o, rot, &k, (40.0, 60.0), (50.0, 50.0), 2.0);
    let b = |lo: [f64; 3], hi: [f64; 3]| sim::bvh::Aabb {
        lo: DVec3::from_array(lo),
        hi: DVec3::from_array(hi),
    };
    assert!(f.meets(&b([-0.01, -0.01, 0.0], [0.01, 0.01, 0.1])));
    // Off the row, beside it, and below the far plane (under the ground).
    assert!(!f.meets(&b([-0.01, 0.05, 0.0], [0.01, 0.1, 0.1])));
    assert!(!f.meets(&b([0.5, -0.01, 0.0], [0.6, 0.01, 0.1])));
    assert!(!f.meets(&b([-0.01, -0.01, -0.5], [0.01, 0.01, -0.1])));
}
