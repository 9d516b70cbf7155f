//! Footprints: what an obstacle or pit covers on the ground, as a convex polygon or a disc,
//! with exact (closed-form) distances. The resolver keeps gaps with them and the oracle finds
//! clear discs among them.

use glam::DVec2;
use sim::scene::{Obstacle, Pit, Scene, Shape};

/// Sides of the polygon that stands in for a tilted circle (a cylinder or cone not standing
/// upright); it is circumscribed, so it covers the true outline.
const CIRCLE_SIDES: usize = 32;

/// The ground outline of one obstacle or pit.
#[derive(Debug, Clone, PartialEq)]
pub enum Footprint {
    /// A convex polygon, counter-clockwise, at least three vertices.
    Polygon(Vec<DVec2>),
    /// A disc.
    Disc {
        /// Centre, world metres.
        center: DVec2,
        /// Radius, metres.
        radius: f64,
    },
}

impl Footprint {
    /// The footprint of an obstacle: its vertical projection onto the ground. Exact for
    /// boxes, ramps and upright cylinders and cones (any yaw); a tilted cylinder or cone is
    /// covered by a circumscribed polygon, a mesh by the convex hull of its vertices (both
    /// cover the true outline, so they can only make the oracle stricter).
    pub fn of_obstacle(o: &Obstacle) -> Footprint {
        let shape = &o.shape;
        let c = shape.center();
        let r = shape.rotation();
        let world = |p: [f64; 3]| -> DVec2 {
            DVec2::new(
                c[0] + r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2],
                c[1] + r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2],
            )
        };
        // Whether the local z axis is vertical (roll and pitch leave it upright).
        let upright = (r[2][2] - 1.0).abs() < 1e-12;
        match shape {
            Shape::Box { size_m, .. } | Shape::Ramp { size_m, .. } => {
                let h = size_m.map(|s| 0.5 * s);
                let mut pts = Vec::with_capacity(8);
                for sx in [-1.0, 1.0] {
                    for sy in [-1.0, 1.0] {
                        for sz in [-1.0, 1.0] {
                            pts.push(world([sx * h[0], sy * h[1], sz * h[2]]));
                        }
                    }
                }
                Footprint::Polygon(convex_hull(pts))
            }
            Shape::Cylinder { radius_m, .. } | Shape::Cone { radius_m, .. } if upright => {
                Footprint::Disc {
                    center: DVec2::new(c[0], c[1]),
                    radius: *radius_m,
                }
            }
            Shape::Cylinder {
                radius_m, length_m, ..
            } => {
                let mut pts = rim(*radius_m, -0.5 * length_m);
                pts.extend(rim(*radius_m, 0.5 * length_m));
                Footprint::Polygon(convex_hull(pts.into_iter().map(world).collect()))
            }
            Shape::Cone {
                radius_m, height_m, ..
            } => {
                let mut pts = rim(*radius_m, -0.5 * height_m);
                pts.push([0.0, 0.0, 0.5 * height_m]);
                Footprint::Polygon(convex_hull(pts.into_iter().map(world).collect()))
            }
            Shape::Mesh { vertices_m, .. } => {
                let pts: Vec<DVec2> = vertices_m.iter().map(|v| world(*v)).collect();
                Footprint::Polygon(convex_hull(pts))
            }
        }
    }

    /// The footprint of a pit: its rectangle.
    pub fn of_pit(p: &Pit) -> Footprint {
        Footprint::rectangle(
            DVec2::from_array(p.center_m),
            DVec2::from_array(p.size_m),
            p.yaw_deg,
        )
    }

    /// A rectangle of full extents `size` centred at `center`, turned by `yaw_deg`.
    pub fn rectangle(center: DVec2, size: DVec2, yaw_deg: f64) -> Footprint {
        let (s, c) = yaw_deg.to_radians().sin_cos();
        let h = 0.5 * size;
        let pts = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(a, b)| {
                let (x, y) = (a * h.x, b * h.y);
                center + DVec2::new(c * x - s * y, s * x + c * y)
            })
            .to_vec();
        Footprint::Polygon(convex_hull(pts))
    }

    /// Every footprint of a scene: obstacles in file order, then pits.
    pub fn of_scene(scene: &Scene) -> Vec<Footprint> {
        scene
            .obstacles
            .iter()
            .map(Footprint::of_obstacle)
            .chain(scene.pits.iter().map(Footprint::of_pit))
            .collect()
    }

    /// Distance from `p` to the footprint (0 inside it).
    pub fn distance_to_point(&self, p: DVec2) -> f64 {
        match self {
            Footprint::Disc { center, radius } => (p.distance(*center) - radius).max(0.0),
            Footprint::Polygon(v) => {
                if polygon_contains(v, p) {
                    return 0.0;
                }
                edges(v)
                    .map(|(a, b)| point_segment_distance(p, a, b))
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// Distance between two footprints (0 when they touch or overlap).
    pub fn distance(&self, other: &Footprint) -> f64 {
        match (self, other) {
            (Footprint::Disc { center, radius }, f) | (f, Footprint::Disc { center, radius }) => {
                (f.distance_to_point(*center) - radius).max(0.0)
            }
            (Footprint::Polygon(a), Footprint::Polygon(b)) => {
                if polygon_contains(a, b[0]) || polygon_contains(b, a[0]) {
                    return 0.0;
                }
                let mut d = f64::INFINITY;
                for (p, q) in edges(a) {
                    for (r, s) in edges(b) {
                        d = d.min(segment_distance(p, q, r, s));
                    }
                }
                d
            }
        }
    }

    /// The points a region check needs: a polygon's vertices, or the disc's centre with its
    /// radius (see [`Footprint::radius`]).
    pub fn points(&self) -> Vec<DVec2> {
        match self {
            Footprint::Polygon(v) => v.clone(),
            Footprint::Disc { center, .. } => vec![*center],
        }
    }

    /// 0 for a polygon, the radius of a disc: [`Footprint::points`] grown by this covers it.
    pub fn radius(&self) -> f64 {
        match self {
            Footprint::Polygon(_) => 0.0,
            Footprint::Disc { radius, .. } => *radius,
        }
    }
}

/// `CIRCLE_SIDES` points of a polygon circumscribing the circle of `radius` at height `z`.
fn rim(radius: f64, z: f64) -> Vec<[f64; 3]> {
    let grow = 1.0 / (std::f64::consts::PI / CIRCLE_SIDES as f64).cos();
    (0..CIRCLE_SIDES)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CIRCLE_SIDES as f64;
            [radius * grow * a.cos(), radius * grow * a.sin(), z]
        })
        .collect()
}

/// The edges of a closed polygon, (from, to).
pub fn edges(v: &[DVec2]) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
    (0..v.len()).map(move |i| (v[i], v[(i + 1) % v.len()]))
}

fn cross(o: DVec2, a: DVec2, b: DVec2) -> f64 {
    (a - o).perp_dot(b - o)
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, without collinear points.
pub fn convex_hull(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Whether `p` lies in the convex counter-clockwise polygon `v` (boundary included).
pub fn polygon_contains(v: &[DVec2], p: DVec2) -> bool {
    v.len() >= 3 && edges(v).all(|(a, b)| cross(a, b, p) >= 0.0)
}

/// Distance from `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + t * ab)
}

/// Distance between the segments `a`–`b` and `c`–`d` (0 when they cross).
pub fn segment_distance(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    let d1 = cross(c, d, a);
    let d2 = cross(c, d, b);
    let d3 = cross(a, b, c);
    let d4 = cross(a, b, d);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_distances_are_closed_form() {
        let f = Footprint::rectangle(DVec2::ZERO, DVec2::new(2.0, 1.0), 0.0);
        assert!((f.distance_to_point(DVec2::new(3.0, 0.0)) - 2.0).abs() < 1e-12);
        assert!((f.distance_to_point(DVec2::new(4.0, 4.5)) - 5.0).abs() < 1e-12);
        assert_eq!(f.distance_to_point(DVec2::new(0.5, 0.2)), 0.0);
        let g = Footprint::Disc {
            center: DVec2::new(0.0, 3.0),
            radius: 1.0,
        };
        assert!((f.distance(&g) - 1.5).abs() < 1e-12);
        let h = Footprint::rectangle(DVec2::new(5.0, 0.0), DVec2::new(2.0, 2.0), 45.0);
        let want = 5.0 - 1.0 - 2f64.sqrt();
        assert!((f.distance(&h) - want).abs() < 1e-12, "{}", f.distance(&h));
    }

    #[test]
    fn a_yawed_box_projects_to_its_rectangle() {
        let o: Obstacle = toml::from_str(
            "kind = \"box\"\ncenter_m = [1.0, 2.0, 0.5]\nsize_m = [2.0, 1.0, 1.0]\nrpy_deg = [0.0, 0.0, 90.0]",
        )
        .unwrap();
        let Footprint::Polygon(v) = Footprint::of_obstacle(&o) else {
            panic!("a box is a polygon");
        };
        assert_eq!(v.len(), 4);
        for p in v {
            assert!(
                ((p.x - 1.0).abs() - 0.5).abs() < 1e-9 && ((p.y - 2.0).abs() - 1.0).abs() < 1e-9
            );
        }
    }
}
