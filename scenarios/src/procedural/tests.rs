//! Tests of the procedural worlds: the resolver's promises and the oracle against a
//! brute-force grid.

use super::footprint::Footprint;
use super::oracle::{Oracle, SearchArea};
use super::random::{resolve, RandomTable, Region, Zone};
use super::OracleSetup;
use crate::format;
use glam::DVec2;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn table(count: [u32; 2], size: [f64; 2], gap: f64, region: Region) -> RandomTable {
    RandomTable {
        name: None,
        kinds: super::random::KindWeights {
            box_: 2.0,
            cylinder: 1.0,
            cone: 1.0,
            pit: 1.0,
            sun_patch: 1.0,
        },
        count,
        size_m: size,
        size_y_m: None,
        height_m: [0.05, 1.0],
        yaw_deg: [-180.0, 180.0],
        materials: Default::default(),
        irradiance_w_m2: [100.0, 900.0],
        region,
        gap_m: gap,
        keep_clear: vec![Zone {
            center_m: [0.5, 0.5],
            radius_m: 0.6,
        }],
        keep_clear_start_m: Some(0.8),
        clear_disc: Some(super::random::ClearDisc {
            radius_m: 0.5,
            region: Region::Disc {
                center_m: [0.0, 0.0],
                radius_m: 1.0,
            },
        }),
    }
}

fn library() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("procedural")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Same seed, same world bit for bit; every object inside its region, gaps and
    /// keep-clear zones respected.
    #[test]
    fn resolver_keeps_its_promises(seed in any::<u64>(), gap in 0.0f64..0.3, disc in any::<bool>()) {
        let region = if disc {
            Region::Disc { center_m: [0.0, 0.0], radius_m: 4.0 }
        } else {
            Region::Rectangle { center_m: [0.0, 0.0], size_m: [7.0, 6.0] }
        };
        let tables = vec![table([3, 8], [0.1, 0.6], gap, region)];
        let scene = sim::scene::Scene::default();
        let start = [-3.0, 0.0];
        let a = resolve(&tables, &scene, start, seed);
        let b = resolve(&tables, &scene, start, seed);
        prop_assert_eq!(format!("{a:?}"), format!("{b:?}"));
        let placed = a.expect("a roomy region fits the count");
        let world = sim::scene::Scene {
            obstacles: placed.obstacles.clone(),
            pits: placed.pits.clone(),
            ..Default::default()
        };
        let fps = Footprint::of_scene(&world);
        for (i, f) in fps.iter().enumerate() {
            for p in f.points() {
                let inside = match region {
                    Region::Disc { radius_m, .. } => p.length() + f.radius() <= radius_m + 1e-9,
                    Region::Rectangle { size_m, .. } => {
                        p.x.abs() + f.radius() <= 0.5 * size_m[0] + 1e-9
                            && p.y.abs() + f.radius() <= 0.5 * size_m[1] + 1e-9
                    }
                };
                prop_assert!(inside, "object {i} leaves the region");
            }
            for g in &fps[i + 1..] {
                prop_assert!(f.distance(g) >= gap - 1e-9, "gap {} < {gap}", f.distance(g));
            }
            prop_assert!(f.distance_to_point(DVec2::new(0.5, 0.5)) >= 0.6 - 1e-9);
            prop_assert!(f.distance_to_point(DVec2::from_array(start)) >= 0.8 - 1e-9);
            for z in &placed.clear_discs {
                prop_assert!(f.distance_to_point(DVec2::from_array(z.center_m)) >= z.radius_m - 1e-9);
            }
        }
        prop_assert_eq!(placed.clear_discs.len(), 1);
        let o = placed.obstacles.len() + placed.pits.len() + placed.sun_patches.len();
        prop_assert!((3..=8).contains(&o));
    }

    /// The oracle against a brute-force grid of step h: whatever the grid finds, the oracle
    /// finds; whatever the oracle finds, the grid finds once it may be more permissive by the
    /// grid's half-diagonal (in radius and in the search area).
    #[test]
    fn oracle_agrees_with_a_fine_grid(seed in any::<u64>(), r in 0.2f64..0.7) {
        let tables = vec![RandomTable {
            keep_clear: Vec::new(),
            keep_clear_start_m: None,
            clear_disc: None,
            kinds: super::random::KindWeights { box_: 2.0, cylinder: 1.0, cone: 0.0, pit: 1.0, sun_patch: 0.0 },
            ..table([4, 10], [0.2, 1.0], 0.0, Region::Rectangle { center_m: [0.0, 0.0], size_m: [4.0, 4.0] })
        }];
        let placed = resolve(&tables, &sim::scene::Scene::default(), [9.0, 9.0], seed).unwrap();
        let world = sim::scene::Scene { obstacles: placed.obstacles, pits: placed.pits, ..Default::default() };
        let area = SearchArea { center_m: [0.0, 0.0], radius_m: 1.2 };
        let o = Oracle::new(Footprint::of_scene(&world), area);
        let h = 0.01;
        let slack = h * std::f64::consts::FRAC_1_SQRT_2;
        let mut strict = false;
        let mut loose = false;
        let mut grid_best: f64 = 0.0;
        let n = (area.radius_m / h).ceil() as i64 + 1;
        for i in -n..=n {
            for j in -n..=n {
                let p = DVec2::new(i as f64 * h, j as f64 * h);
                let c = o.clearance(p);
                if p.length() <= area.radius_m {
                    strict |= c >= r;
                    grid_best = grid_best.max(c);
                }
                if p.length() <= area.radius_m + slack {
                    loose |= c >= r - slack;
                }
            }
        }
        let exists = o.exists(r);
        prop_assert!(!strict || exists, "the grid found a disc the oracle missed");
        prop_assert!(!exists || loose, "the oracle found a disc no grid point comes close to");
        let largest = o.largest().map_or(0.0, |d| d.radius_m);
        prop_assert!(largest >= grid_best - 1e-4, "largest {largest} < grid {grid_best}");
        // The grid point nearest the best centre may lie outside the area: up to a step away.
        prop_assert!(largest <= grid_best + 2.0 * h, "largest {largest} ≫ grid {grid_best}");
    }
}

#[test]
fn the_no_zone_generator_has_no_disc_for_any_seed_tried() {
    let s = format::load(&library().join("no_zone.toml")).unwrap();
    for seed in 0..200 {
        let r = s.resolved(seed).unwrap();
        let o = OracleSetup::of(&r.file).unwrap();
        assert!(
            !o.oracle.exists(o.decision_radius_m),
            "seed {seed}: a {} m disc at {:?}",
            o.decision_radius_m,
            o.oracle.find(o.decision_radius_m)
        );
    }
}

#[test]
fn every_generator_loads_and_draws_for_many_seeds() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(library()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let s = format::load(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(!s.file.world.random.is_empty(), "{}", path.display());
            for seed in 0..200 {
                let r = s.resolved(seed).unwrap_or_else(|e| panic!("{e}"));
                assert!(r.file.world.random.is_empty());
                assert!(r.placed.is_some());
                // The drawn world is a valid scene with a clear start.
                r.file.world.scene().validate().unwrap();
                sim::plant::Plant::new(&r.file.world.scene(), &format::plant_config(&r.file), seed)
                    .unwrap_or_else(|e| panic!("{} seed {seed}: {e}", path.display()));
            }
            names.push(s.name);
        }
    }
    names.sort();
    assert_eq!(
        names,
        [
            "cluttered_floor",
            "garden",
            "no_zone",
            "office",
            "warehouse_aisle"
        ]
    );
}

#[test]
fn adding_a_table_changes_no_other_table_draw() {
    let region = Region::Rectangle {
        center_m: [0.0, 0.0],
        size_m: [20.0, 20.0],
    };
    let one = vec![table([3, 3], [0.1, 0.3], 0.0, region)];
    let mut two = one.clone();
    two.push(table(
        [2, 2],
        [0.1, 0.3],
        0.0,
        Region::Rectangle {
            center_m: [30.0, 0.0],
            size_m: [5.0, 5.0],
        },
    ));
    let scene = sim::scene::Scene::default();
    let a = resolve(&one, &scene, [-9.0, 0.0], 5).unwrap();
    let b = resolve(&two, &scene, [-9.0, 0.0], 5).unwrap();
    let n = a.obstacles.len();
    assert_eq!(a.obstacles[..], b.obstacles[..n]);
}

fn parse(text: &str) -> Result<format::Scenario, format::ScenarioError> {
    format::parse(Path::new("gen.toml"), text)
}

const BASE: &str = "[sensors.depth_camera]\n[companion]\n[expect]\noutcome = \"oracle\"\n";

#[test]
fn bad_tables_are_refused_with_their_line_and_field() {
    let cases = [
        (
            "count = [5, 2]\nsize_m = [0.1, 0.2]\n",
            "world.random[0].count",
            "inverted",
        ),
        (
            "count = [1, 2]\nsize_m = [0.3, 0.2]\n",
            "world.random[0].size_m",
            "inverted",
        ),
        (
            "count = [1, 2]\nsize_m = [-0.3, 0.2]\n",
            "world.random[0].size_m",
            "expected",
        ),
        (
            "count = [1, 2]\nsize_m = [0.1, nan]\n",
            "world.random[0].size_m",
            "expected",
        ),
        (
            "count = [1, 2]\nsize_m = [0.1, 0.2]\ngap_m = inf\n",
            "world.random[0].gap_m",
            "expected",
        ),
        (
            "count = [1, 2]\nsize_m = [0.1, 0.2]\nkinds = { box = -1 }\n",
            "world.random[0].kinds.box",
            "weight",
        ),
        // 200 boxes of 0.5 m with a 0.5 m gap in a 3 m square cannot fit
        (
            "count = [200, 200]\nsize_m = [0.5, 0.5]\ngap_m = 0.5\n",
            "world.random[0].count",
            "no place",
        ),
    ];
    for (body, field, word) in cases {
        let text = format!(
            "[vehicle]\nstart_position_m = [-9.0, 0.0, 0.0]\n[[world.random]]\n{body}region = {{ shape = \"rectangle\", center_m = [0.0, 0.0], size_m = [3.0, 3.0] }}\n{BASE}"
        );
        let e = parse(&text).expect_err(body);
        assert_eq!(e.field.as_deref(), Some(field), "{e}");
        assert!(e.message.contains(word), "{e}");
        let at = e.at.expect("located");
        assert!(at.line >= 3, "{e}");
    }
    let e = parse(
        "[sensors.depth_camera]\n[[mission]]\nstep = \"arm\"\n[expect]\noutcome = \"oracle\"\n",
    )
    .unwrap_err();
    assert_eq!(e.field.as_deref(), Some("expect.outcome"), "{e}");
}
