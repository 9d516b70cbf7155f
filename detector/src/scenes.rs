//! The named evaluation scenes used by the tests, the benches and the comparison table:
//! down-facing views at 2 m (chapter 4) and forward-looking views from a 0.6 m mount pitched
//! 28° down (chapter 3).

use crate::config::Attitude;
use crate::synth::{CameraPose, Scene, Shape};

/// A named scene with the attitude the camera had (for the attitude-aided method) and
/// whether the view is safe to land in.
#[derive(Debug, Clone)]
pub struct NamedScene {
    /// Short name.
    pub name: &'static str,
    /// The scene.
    pub scene: Scene,
    /// Vehicle attitude (down-facing scenes; level for forward ones).
    pub attitude: Attitude,
    /// True when an obstacle of at least 5 cm is in view.
    pub has_obstacle: bool,
}

/// Height of the down-facing camera, m.
pub const DOWN_HEIGHT_M: f64 = 2.0;

fn down(roll_deg: f64, pitch_deg: f64) -> (Scene, Attitude) {
    let att = Attitude::from_degrees(roll_deg, pitch_deg);
    (
        Scene::new(CameraPose::down_facing(
            DOWN_HEIGHT_M,
            att.roll_rad,
            att.pitch_rad,
        )),
        att,
    )
}

fn named(
    name: &'static str,
    (scene, attitude): (Scene, Attitude),
    has_obstacle: bool,
) -> NamedScene {
    NamedScene {
        name,
        scene,
        attitude,
        has_obstacle,
    }
}

/// A chair: seat at 0.45 m, four legs, a back.
fn chair(scene: Scene, x: f64, y: f64) -> Scene {
    let mut s = scene.with(Shape::Box {
        min: [x - 0.22, y - 0.22, 0.42],
        max: [x + 0.22, y + 0.22, 0.47],
    });
    for (dx, dy) in [(-0.2, -0.2), (-0.2, 0.2), (0.2, -0.2), (0.2, 0.2)] {
        s = s.with(Shape::block(x + dx, y + dy, 0.03, 0.03, 0.42));
    }
    s.with(Shape::Box {
        min: [x + 0.2, y - 0.22, 0.47],
        max: [x + 0.24, y + 0.22, 0.9],
    })
}

/// Ground-only down-facing views at roll/pitch up to ±15°.
pub fn down_ground() -> Vec<NamedScene> {
    vec![
        named("level", down(0.0, 0.0), false),
        named("pitch +15", down(0.0, 15.0), false),
        named("pitch -15", down(0.0, -15.0), false),
        named("roll +15", down(15.0, 0.0), false),
        named("roll -10 pitch +10", down(-10.0, 10.0), false),
        named("roll +12 pitch -8", down(12.0, -8.0), false),
        named("roll -15 pitch -15", down(-15.0, -15.0), false),
        {
            let (s, a) = down(5.0, 3.0);
            named(
                "level, specular holes",
                (
                    s.with_hole(200.0, 150.0, 40.0)
                        .with_hole(450.0, 330.0, 25.0),
                    a,
                ),
                false,
            )
        },
    ]
}

/// Down-facing views with obstacles (all unsafe).
pub fn down_obstacles() -> Vec<NamedScene> {
    let with = |(s, a): (Scene, Attitude), f: &dyn Fn(Scene) -> Scene| (f(s), a);
    vec![
        named(
            "desk edge",
            with(down(3.0, -4.0), &|s| {
                s.with(Shape::block(0.9, 0.0, 1.6, 3.0, 0.75))
            }),
            true,
        ),
        named(
            "cone",
            with(down(-4.0, 6.0), &|s| {
                s.with(Shape::Cone {
                    center: [0.25, -0.3],
                    radius: 0.12,
                    height: 0.3,
                })
            }),
            true,
        ),
        named(
            "crowded desk + chair",
            with(down(6.0, 5.0), &|s| {
                chair(s.with(Shape::block(-0.8, 0.6, 1.2, 0.8, 0.75)), 0.35, -0.4)
            }),
            true,
        ),
        named(
            "beam across the view",
            with(down(0.0, 8.0), &|s| {
                s.with(Shape::Box {
                    min: [-0.06, -6.0, 0.9],
                    max: [0.06, 6.0, 1.0],
                })
            }),
            true,
        ),
        named(
            "drop-off",
            with(down(-5.0, 5.0), &|s| {
                s.with(Shape::Pit {
                    min: [-6.0, -6.0],
                    max: [6.0, -0.2],
                    depth: 0.6,
                })
            }),
            true,
        ),
        named(
            "8 cm box",
            with(down(4.0, 4.0), &|s| {
                s.with(Shape::block(0.3, 0.2, 0.08, 0.08, 0.08))
            }),
            true,
        ),
        named(
            "5 cm box",
            with(down(-3.0, -5.0), &|s| {
                s.with(Shape::block(-0.2, 0.3, 0.06, 0.06, 0.05))
            }),
            true,
        ),
        named(
            "pit",
            with(down(2.0, 10.0), &|s| {
                s.with(Shape::Pit {
                    min: [-0.3, 0.2],
                    max: [0.1, 0.6],
                    depth: 0.3,
                })
            }),
            true,
        ),
        named(
            "cylinder",
            with(down(-8.0, -8.0), &|s| {
                s.with(Shape::Cylinder {
                    center: [-0.3, -0.2],
                    radius: 0.1,
                    z0: 0.0,
                    z1: 0.4,
                })
            }),
            true,
        ),
    ]
}

/// Down-facing views dominated by a surface above the floor (a platform 25 cm high, a desk or
/// a table 75 cm high) filling most or all of the view, 2 m above the floor: the largest plane
/// in view is not the ground. All unsafe.
pub fn down_elevated() -> Vec<NamedScene> {
    let with = |(s, a): (Scene, Attitude), f: &dyn Fn(Scene) -> Scene| (f(s), a);
    vec![
        named(
            "platform 25 cm, floor on one side",
            with(down(2.0, -3.0), &|s| {
                s.with(Shape::block(-0.9, 0.0, 2.4, 4.0, 0.25))
            }),
            true,
        ),
        named(
            "platform 25 cm filling the view",
            with(down(-3.0, 4.0), &|s| {
                s.with(Shape::block(0.0, 0.0, 6.0, 6.0, 0.25))
            }),
            true,
        ),
        named(
            "desk 75 cm, floor on two sides",
            with(down(4.0, 2.0), &|s| {
                s.with(Shape::block(0.3, 0.3, 2.0, 1.6, 0.75))
            }),
            true,
        ),
        named(
            "table 75 cm filling the view",
            with(down(-2.0, -5.0), &|s| {
                s.with(Shape::block(0.0, 0.0, 4.0, 4.0, 0.75))
            }),
            true,
        ),
        named(
            "step 25 cm across the view",
            with(down(0.0, 6.0), &|s| {
                s.with(Shape::Box {
                    min: [-6.0, -6.0, 0.0],
                    max: [6.0, 0.1, 0.25],
                })
            }),
            true,
        ),
    ]
}

/// Mount of the forward-looking camera: height (m), pitch down (degrees).
pub const FORWARD_MOUNT: (f64, f64) = (0.6, 28.0);

fn forward(roll_deg: f64) -> (Scene, Attitude) {
    let (h, p) = FORWARD_MOUNT;
    (
        Scene::new(CameraPose::forward_facing(
            h,
            p.to_radians(),
            roll_deg.to_radians(),
        )),
        Attitude::default(),
    )
}

/// A forward view of a room: floor, a wall 4.5 m ahead, boxes and a chair; `roll_deg` rolls
/// the camera about its optical axis.
pub fn forward_room(roll_deg: f64) -> NamedScene {
    let (s, a) = forward(roll_deg);
    let s = s
        .with(Shape::Box {
            min: [4.5, -6.0, 0.0],
            max: [4.8, 6.0, 3.0],
        })
        .with(Shape::block(1.6, 0.4, 0.3, 0.3, 0.3))
        .with(Shape::block(2.4, -0.6, 0.4, 0.6, 0.5))
        .with(Shape::Cone {
            center: [1.3, -0.3],
            radius: 0.1,
            height: 0.25,
        });
    let s = chair(s, 3.2, 0.7);
    NamedScene {
        name: "forward room",
        scene: s,
        attitude: a,
        has_obstacle: true,
    }
}

/// Forward views (chapter 3): ground only, room, room rolled.
pub fn forward_set() -> Vec<NamedScene> {
    let mut v = vec![
        named("forward ground", forward(0.0), false),
        forward_room(0.0),
    ];
    for r in [-10.0, 10.0, 20.0] {
        let mut s = forward_room(r);
        s.name = match r as i32 {
            -10 => "forward room roll -10",
            10 => "forward room roll +10",
            _ => "forward room roll +20",
        };
        v.push(s);
    }
    v
}
