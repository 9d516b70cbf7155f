use super::*;
use crate::mask::UNKNOWN;
use crate::synth::{Scene, Shape, SynthFrame};
use proptest::prelude::*;

const RADIUS: f64 = crate::config::THESIS_LANDING_DISC_RADIUS_M;

fn frame(scene: &Scene) -> SynthFrame {
    scene.render_exact(640, 480)
}

fn fuse(map: &mut TerrainMap, f: &SynthFrame, mask: &[u8], pose: &CameraPose, times: usize) {
    let view = DepthFrame::new(&f.depth, f.width, f.height, f.intrinsics).unwrap();
    for _ in 0..times {
        assert!(map.update(&view, mask, pose));
    }
}

fn class_at(map: &TerrainMap, x: f64, y: f64) -> CellClass {
    let (ix, iy) = map.cell_of(x, y).unwrap();
    map.class(ix, iy)
}

#[test]
fn a_cell_becomes_known_ground_after_three_views() {
    let pose = CameraPose::down_facing(2.0, 0.0, 0.0);
    let f = frame(&Scene::new(pose));
    let mut map = TerrainMap::new(MapConfig::default()).unwrap();
    fuse(&mut map, &f, &f.labels, &pose, 2);
    assert_eq!(class_at(&map, 0.0, 0.0), CellClass::Unknown);
    fuse(&mut map, &f, &f.labels, &pose, 1);
    assert_eq!(class_at(&map, 0.0, 0.0), CellClass::Ground);
    // Unseen cells stay unknown.
    assert_eq!(class_at(&map, 5.0, 5.0), CellClass::Unknown);
    let disc = map.best_disc(RADIUS, None, [0.0, 0.0], 10.0).unwrap();
    assert!(disc.clearance_m >= RADIUS);
    assert!(disc.center_m[0].hypot(disc.center_m[1]) < 0.1, "{disc:?}");
}

#[test]
fn an_obstacle_pushes_the_disc_away_by_at_least_its_radius() {
    let pose = CameraPose::down_facing(2.0, 0.0, 0.0);
    let scene = Scene::new(pose).with(Shape::block(0.3, 0.0, 0.2, 0.2, 0.3));
    let f = frame(&scene);
    let mut map = TerrainMap::new(MapConfig::default()).unwrap();
    fuse(&mut map, &f, &f.labels, &pose, 4);
    assert_eq!(class_at(&map, 0.3, 0.0), CellClass::Obstacle);
    let disc = map.best_disc(RADIUS, None, [0.0, 0.0], 10.0).unwrap();
    // The box spans x 0.2..0.4, y -0.1..0.1: the disc must not reach it.
    let dx = (0.2 - disc.center_m[0])
        .max(disc.center_m[0] - 0.4)
        .max(0.0);
    let dy = (disc.center_m[1].abs() - 0.1).max(0.0);
    assert!(
        dx.hypot(dy) >= RADIUS - 0.5 * map.config().cell_m,
        "{disc:?}"
    );
    let check = map.check_disc([0.3, 0.0], RADIUS);
    assert!(check.obstacle > 0);
}

#[test]
fn pixels_without_a_reading_are_unknown_not_obstacles() {
    let pose = CameraPose::down_facing(2.0, 0.0, 0.0);
    let scene = Scene::new(pose).with_hole(320.0, 240.0, 60.0);
    let f = frame(&scene);
    let mut map = TerrainMap::new(MapConfig::default()).unwrap();
    fuse(&mut map, &f, &f.labels, &pose, 5);
    assert_eq!(class_at(&map, 0.0, 0.0), CellClass::Unknown);
    assert_eq!(map.summary().obstacle_cells, 0);
    // Pixels the detector left unknown count for nothing either.
    let mut m2 = TerrainMap::new(MapConfig::default()).unwrap();
    let unknown = vec![UNKNOWN; f.labels.len()];
    fuse(&mut m2, &f, &unknown, &pose, 5);
    assert_eq!(m2.summary().ground_cells + m2.summary().obstacle_cells, 0);
}

#[test]
fn a_surface_off_the_ground_level_is_an_obstacle_even_when_the_frame_calls_it_ground() {
    for top in [0.25, 0.75] {
        let pose = CameraPose::down_facing(2.0 + top, 0.0, 0.0);
        let scene = Scene::new(pose).with(Shape::block(0.0, 0.0, 6.0, 6.0, top));
        let f = frame(&scene);
        // A single-frame detector that took the platform for the ground plane.
        let all_ground: Vec<u8> = f
            .depth
            .iter()
            .map(|&d| if d == 0 { UNKNOWN } else { GROUND })
            .collect();
        let mut map = TerrainMap::new(MapConfig::default()).unwrap();
        fuse(&mut map, &f, &all_ground, &pose, 3);
        assert_eq!(class_at(&map, 0.0, 0.0), CellClass::Obstacle, "top {top}");
        assert!(map.best_disc(RADIUS, None, [0.0, 0.0], 10.0).is_none());
        assert!(map
            .height(
                map.cell_of(0.0, 0.0).unwrap().0,
                map.cell_of(0.0, 0.0).unwrap().1
            )
            .is_some_and(|z| (z - top).abs() < 0.02));
    }
}

#[test]
fn the_current_spot_is_kept_unless_another_is_clearly_roomier() {
    let pose = CameraPose::down_facing(2.0, 0.0, 0.0);
    let f = frame(&Scene::new(pose));
    let mut map = TerrainMap::new(MapConfig::default()).unwrap();
    fuse(&mut map, &f, &f.labels, &pose, 3);
    let best = map.best_disc(RADIUS, None, [0.0, 0.0], 10.0).unwrap();
    let near = [best.center_m[0] + 0.1, best.center_m[1]];
    let kept = map.best_disc(RADIUS, Some(near), [0.0, 0.0], 10.0).unwrap();
    assert_eq!(kept.center_m, near);
    // A spot whose disc no longer fits is dropped.
    let far = [1.0, 0.7];
    assert!(map.clearance_at(far[0], far[1]) < RADIUS);
    let moved = map.best_disc(RADIUS, Some(far), [0.0, 0.0], 10.0).unwrap();
    assert_ne!(moved.center_m, far);
}

#[test]
fn a_new_obstacle_turns_known_ground_into_obstacle_within_two_views() {
    let pose = CameraPose::down_facing(1.5, 0.0, 0.0);
    let clear = frame(&Scene::new(pose));
    let blocked = frame(&Scene::new(pose).with(Shape::block(0.0, 0.0, 0.3, 0.3, 0.4)));
    let mut map = TerrainMap::new(MapConfig::default()).unwrap();
    fuse(&mut map, &clear, &clear.labels, &pose, 10);
    assert_eq!(map.check_disc([0.0, 0.0], RADIUS).obstacle, 0);
    fuse(&mut map, &blocked, &blocked.labels, &pose, 1);
    let once = map.check_disc([0.0, 0.0], RADIUS);
    assert!(
        once.ground < once.cells,
        "no longer all ground after one view"
    );
    fuse(&mut map, &blocked, &blocked.labels, &pose, 1);
    assert!(map.check_disc([0.0, 0.0], RADIUS).obstacle > 0);
}

#[test]
fn bad_configurations_are_refused_with_the_field() {
    for (cfg, field) in [
        (
            MapConfig {
                cell_m: 0.0,
                ..MapConfig::default()
            },
            "cell_m",
        ),
        (
            MapConfig {
                half_extent_m: f64::NAN,
                ..MapConfig::default()
            },
            "half_extent_m",
        ),
        (
            MapConfig {
                pixel_stride: 0,
                ..MapConfig::default()
            },
            "pixel_stride",
        ),
    ] {
        let e = TerrainMap::new(cfg).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

#[test]
fn a_huge_area_gets_larger_cells_not_a_huge_grid() {
    let map = TerrainMap::new(MapConfig {
        half_extent_m: 1000.0,
        ..MapConfig::default()
    })
    .unwrap();
    assert!(map.dims().0 <= MAX_CELLS_PER_SIDE);
    assert!(map.config().cell_m * map.dims().0 as f64 >= 2000.0 - 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    #[test]
    fn any_frame_and_pose_fuse_without_panicking(
        depth in proptest::collection::vec(0u16..6000, 16 * 12),
        mask in proptest::collection::vec(0u8..4, 16 * 12),
        pos in proptest::array::uniform3(-20.0f64..20.0),
        roll in -1.5f64..1.5,
        pitch in -1.5f64..1.5,
    ) {
        let k = crate::frame::Intrinsics::kinect_scaled(16, 12);
        let view = DepthFrame::new(&depth, 16, 12, k).unwrap();
        let mut pose = CameraPose::down_facing(pos[2], roll, pitch);
        pose.position[0] = pos[0];
        pose.position[1] = pos[1];
        let mut map = TerrainMap::new(MapConfig { pixel_stride: 1, ..MapConfig::default() }).unwrap();
        prop_assert!(map.update(&view, &mask, &pose));
        prop_assert!(!map.update(&view, &mask[1..], &pose));
        let s = map.summary();
        prop_assert!(s.ground_cells + s.obstacle_cells + s.uncertain_cells <= s.cells[0] * s.cells[1]);
        if let Some(d) = map.best_disc(0.3, Some([0.0, 0.0]), [0.0, 0.0], 10.0) {
            prop_assert!(d.clearance_m >= 0.3);
            prop_assert_eq!(map.check_disc(d.center_m, 0.3).obstacle, 0);
        }
    }
}
