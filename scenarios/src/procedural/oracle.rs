//! The ground-truth oracle: from the world's footprints, is there a disc of radius `r`
//! whose centre lies in the search area and which touches no obstacle or pit, and where are
//! the largest clear discs?
//!
//! **Exact geometry.** The admissible centres are the search disc minus every footprint
//! dilated by `r`. That closed set is non-empty iff one of finitely many candidate points is
//! admissible: every intersection of two boundary curves (the search circle; per disc
//! footprint the circle of radius R + r; per polygon the edges offset outward by `r` and the
//! circles of radius `r` about its vertices) plus points on each curve (the offset edges'
//! ends, four points of each circle) — a component of the set is bounded by pieces of these
//! curves, and either two pieces meet at a candidate or one whole curve bounds it. Each
//! candidate is tested with closed-form distances ([`Footprint::distance_to_point`]); a
//! candidate counts when it is within [`TOLERANCE_M`] of admissible, so the answer is exact
//! up to 1e-7 m of radius (floating-point rounding of the intersections).
//!
//! **The largest disc** is the supremum of the radii for which the test succeeds: found by
//! bisection on `r` to [`RADIUS_RESOLUTION_M`], with a centre that attains it (within the
//! resolution). The few other discs reported are the candidates of the decision radius with
//! the most clearance, at least two radii apart: good spots, not a ranking of all of them.

use super::footprint::Footprint;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A candidate counts as admissible when it is this close to being so, metres.
pub const TOLERANCE_M: f64 = 1e-7;

/// The bisection for the largest disc stops at this width, metres.
pub const RADIUS_RESOLUTION_M: f64 = 1e-5;

/// How many discs [`Oracle::discs`] lists at most.
pub const DISCS_LISTED: usize = 3;

/// A disc on the ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiscAt {
    /// Centre, world [x, y] metres.
    pub center_m: [f64; 2],
    /// Radius: the distance to the nearest footprint, metres.
    pub radius_m: f64,
}

/// Where the vehicle may put the centre of its landing disc: a disc of centres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchArea {
    /// Centre, world [x, y] metres.
    pub center_m: [f64; 2],
    /// Radius, metres.
    pub radius_m: f64,
}

/// The oracle over one world.
#[derive(Debug, Clone)]
pub struct Oracle {
    footprints: Vec<Footprint>,
    /// Per footprint, a circle that holds it (centre, radius): `|p − centre| − radius` is a
    /// lower bound of the distance from `p`, which spares the exact distance to far ones.
    bounds: Vec<(DVec2, f64)>,
    area: SearchArea,
}

/// A lower bound counts as "far enough" only this far above the limit, metres, so that
/// rounding in the bound can never pass a point the exact distance would fail: the answers
/// are those of the exact distances alone.
const BOUND_MARGIN_M: f64 = 1e-9;

/// A circle holding footprint `f`: (centre, radius).
fn bounding_circle(f: &Footprint) -> (DVec2, f64) {
    match f {
        Footprint::Disc { center, radius } => (*center, *radius),
        Footprint::Polygon(v) => {
            let c = v.iter().copied().sum::<DVec2>() / v.len().max(1) as f64;
            let r = v.iter().map(|p| p.distance(c)).fold(0.0, f64::max);
            (c, r)
        }
    }
}

/// A boundary curve of the admissible set.
#[derive(Debug, Clone, Copy)]
enum Curve {
    Circle(DVec2, f64),
    Segment(DVec2, DVec2),
}

impl Curve {
    fn bounds(&self) -> (DVec2, DVec2) {
        match *self {
            Curve::Circle(c, r) => (c - DVec2::splat(r), c + DVec2::splat(r)),
            Curve::Segment(a, b) => (a.min(b), a.max(b)),
        }
    }

    fn samples(&self, out: &mut Vec<DVec2>) {
        match *self {
            Curve::Circle(c, r) => {
                for d in [DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y] {
                    out.push(c + r * d);
                }
            }
            Curve::Segment(a, b) => {
                out.push(a);
                out.push(b);
            }
        }
    }
}

fn circle_circle(c1: DVec2, r1: f64, c2: DVec2, r2: f64, out: &mut Vec<DVec2>) {
    let d = c1.distance(c2);
    if d == 0.0 || d > r1 + r2 + TOLERANCE_M || d < (r1 - r2).abs() - TOLERANCE_M {
        return;
    }
    let a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d);
    let h = (r1 * r1 - a * a).max(0.0).sqrt();
    let u = (c2 - c1) / d;
    let m = c1 + a * u;
    out.push(m + h * u.perp());
    out.push(m - h * u.perp());
}

fn circle_segment(c: DVec2, r: f64, a: DVec2, b: DVec2, out: &mut Vec<DVec2>) {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 == 0.0 {
        return;
    }
    // |a + t ab - c|² = r²
    let f = a - c;
    let bq = f.dot(ab);
    let cq = f.length_squared() - r * r;
    let disc = bq * bq - len2 * cq;
    if disc < -TOLERANCE_M * len2 {
        return;
    }
    let s = disc.max(0.0).sqrt();
    for t in [(-bq - s) / len2, (-bq + s) / len2] {
        if (-1e-12..=1.0 + 1e-12).contains(&t) {
            out.push(a + t.clamp(0.0, 1.0) * ab);
        }
    }
}

fn segment_segment(a: DVec2, b: DVec2, c: DVec2, d: DVec2, out: &mut Vec<DVec2>) {
    let r = b - a;
    let s = d - c;
    let den = r.perp_dot(s);
    if den.abs() < 1e-15 {
        return;
    }
    let t = (c - a).perp_dot(s) / den;
    let u = (c - a).perp_dot(r) / den;
    if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
        out.push(a + t * r);
    }
}

fn intersect(p: &Curve, q: &Curve, out: &mut Vec<DVec2>) {
    match (*p, *q) {
        (Curve::Circle(c1, r1), Curve::Circle(c2, r2)) => circle_circle(c1, r1, c2, r2, out),
        (Curve::Circle(c, r), Curve::Segment(a, b))
        | (Curve::Segment(a, b), Curve::Circle(c, r)) => circle_segment(c, r, a, b, out),
        (Curve::Segment(a, b), Curve::Segment(c, d)) => segment_segment(a, b, c, d, out),
    }
}

fn overlap(p: (DVec2, DVec2), q: (DVec2, DVec2)) -> bool {
    let e = TOLERANCE_M;
    p.0.x <= q.1.x + e && q.0.x <= p.1.x + e && p.0.y <= q.1.y + e && q.0.y <= p.1.y + e
}

impl Oracle {
    /// The oracle of `footprints` (see [`Footprint::of_scene`]) for centres in `area`.
    pub fn new(footprints: Vec<Footprint>, area: SearchArea) -> Oracle {
        let bounds = footprints.iter().map(bounding_circle).collect();
        Oracle {
            footprints,
            bounds,
            area,
        }
    }

    /// The search area.
    pub fn area(&self) -> SearchArea {
        self.area
    }

    /// Distance from `p` to the nearest footprint (infinite without any).
    pub fn clearance(&self, p: DVec2) -> f64 {
        let mut nearest = f64::INFINITY;
        for (f, (c, r)) in self.footprints.iter().zip(&self.bounds) {
            if p.distance(*c) - r < nearest + BOUND_MARGIN_M {
                nearest = nearest.min(f.distance_to_point(p));
            }
        }
        nearest
    }

    fn center(&self) -> DVec2 {
        DVec2::from_array(self.area.center_m)
    }

    /// Whether `p` may be the centre of a clear disc of radius `r` (within [`TOLERANCE_M`]).
    pub fn admissible(&self, p: DVec2, r: f64) -> bool {
        let need = r - TOLERANCE_M;
        p.distance(self.center()) <= self.area.radius_m + TOLERANCE_M
            && self
                .footprints
                .iter()
                .zip(&self.bounds)
                .all(|(f, (c, bound))| {
                    p.distance(*c) - bound >= need + BOUND_MARGIN_M
                        || f.distance_to_point(p) >= need
                })
    }

    /// Every candidate centre for radius `r` (see the module documentation).
    fn candidates(&self, r: f64) -> Vec<DVec2> {
        let c = self.center();
        let reach = self.area.radius_m + r;
        let mut curves = vec![Curve::Circle(c, self.area.radius_m)];
        for f in &self.footprints {
            // A footprint farther than the search radius plus r limits no admissible centre.
            if f.distance_to_point(c) > reach {
                continue;
            }
            match f {
                Footprint::Disc { center, radius } => {
                    curves.push(Curve::Circle(*center, radius + r))
                }
                Footprint::Polygon(v) => {
                    for (a, b) in super::footprint::edges(v) {
                        let e = b - a;
                        let len = e.length();
                        if len == 0.0 {
                            continue;
                        }
                        let n = DVec2::new(e.y, -e.x) / len;
                        curves.push(Curve::Segment(a + r * n, b + r * n));
                        curves.push(Curve::Circle(a, r));
                    }
                }
            }
        }
        let bounds: Vec<_> = curves.iter().map(Curve::bounds).collect();
        let mut out = Vec::new();
        for (i, p) in curves.iter().enumerate() {
            p.samples(&mut out);
            for (j, q) in curves.iter().enumerate().skip(i + 1) {
                if overlap(bounds[i], bounds[j]) {
                    intersect(p, q, &mut out);
                }
            }
        }
        out
    }

    /// A centre of a clear disc of radius `r` in the search area, if there is one.
    pub fn find(&self, r: f64) -> Option<DVec2> {
        self.candidates(r)
            .into_iter()
            .find(|p| self.admissible(*p, r))
    }

    /// Whether a clear disc of radius `r` exists.
    pub fn exists(&self, r: f64) -> bool {
        self.find(r).is_some()
    }

    /// The largest clear disc with its centre in the search area: `None` when no centre is
    /// [`RADIUS_RESOLUTION_M`] off every footprint; radius infinite when the world has no footprint.
    pub fn largest(&self) -> Option<DiscAt> {
        let c = self.center();
        let mut hi = self.area.radius_m + self.clearance(c);
        if !hi.is_finite() {
            return Some(DiscAt {
                center_m: self.area.center_m,
                radius_m: f64::INFINITY,
            });
        }
        // A centre must be at least the resolution off every footprint to count at all.
        let mut best = self.find(RADIUS_RESOLUTION_M)?;
        let mut lo = RADIUS_RESOLUTION_M;
        hi += RADIUS_RESOLUTION_M;
        while hi - lo > RADIUS_RESOLUTION_M {
            let mid = 0.5 * (lo + hi);
            match self.find(mid) {
                Some(p) => {
                    lo = mid;
                    best = p;
                }
                None => hi = mid,
            }
        }
        Some(DiscAt {
            center_m: best.to_array(),
            radius_m: self.clearance(best),
        })
    }

    /// Up to [`DISCS_LISTED`] clear discs of at least radius `r`: the largest one first, then
    /// the candidates for `r` with the most clearance, each at least `2 r` from those listed.
    /// `largest` is the world's [`Oracle::largest`] disc, which the caller has already found.
    pub fn discs(&self, largest: Option<DiscAt>, r: f64) -> Vec<DiscAt> {
        let Some(first) = largest.filter(|d| d.radius_m >= r - TOLERANCE_M) else {
            return Vec::new();
        };
        let mut scored: Vec<(f64, DVec2)> = self
            .candidates(r)
            .into_iter()
            .filter(|p| self.admissible(*p, r))
            .map(|p| (self.clearance(p), p))
            .collect();
        scored.sort_by(|a, b| {
            b.0.total_cmp(&a.0)
                .then(a.1.x.total_cmp(&b.1.x))
                .then(a.1.y.total_cmp(&b.1.y))
        });
        let mut out = vec![first];
        for (d, p) in scored {
            if out.len() >= DISCS_LISTED {
                break;
            }
            if out
                .iter()
                .all(|o| DVec2::from_array(o.center_m).distance(p) >= 2.0 * r)
            {
                out.push(DiscAt {
                    center_m: p.to_array(),
                    radius_m: d,
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(r: f64) -> SearchArea {
        SearchArea {
            center_m: [0.0, 0.0],
            radius_m: r,
        }
    }

    #[test]
    fn a_single_box_has_the_known_largest_disc() {
        // A 2 m square centred at the search centre, search radius 1.5: the best centre is on
        // the search circle, 0.5 m from the square's side, or at a corner diagonal:
        // at (1.5/√2, 1.5/√2) the distance to the corner (1, 1) is 1.5 - √2 ≈ 0.0858; on the
        // axis (1.5, 0) it is 0.5. So the largest disc has radius 0.5.
        let f = vec![Footprint::rectangle(DVec2::ZERO, DVec2::new(2.0, 2.0), 0.0)];
        let o = Oracle::new(f, area(1.5));
        let d = o.largest().unwrap();
        assert!(
            (d.radius_m - 0.5).abs() < 2.0 * RADIUS_RESOLUTION_M,
            "{d:?}"
        );
        assert!(o.exists(0.5 - 1e-6));
        assert!(!o.exists(0.5 + 1e-4));
    }

    #[test]
    fn a_covered_search_area_has_no_disc() {
        let f = vec![Footprint::Disc {
            center: DVec2::ZERO,
            radius: 3.0,
        }];
        let o = Oracle::new(f, area(2.0));
        assert!(o.largest().is_none());
        assert!(!o.exists(0.1));
    }

    #[test]
    fn an_empty_world_is_clear_everywhere() {
        let o = Oracle::new(Vec::new(), area(1.0));
        assert!(o.exists(100.0));
        assert_eq!(o.largest().unwrap().radius_m, f64::INFINITY);
    }

    proptest::proptest! {
        /// The bounding-circle shortcut changes no answer: clearance and admissibility equal,
        /// bit for bit, those from every footprint's exact distance.
        #[test]
        fn the_bound_shortcut_gives_the_exact_answers(
            shapes in proptest::collection::vec(
                (-3.0f64..3.0, -3.0f64..3.0, 0.01f64..1.5, 0.01f64..1.5, -180.0f64..180.0, proptest::bool::ANY),
                0..12,
            ),
            points in proptest::collection::vec((-4.0f64..4.0, -4.0f64..4.0, 0.0f64..1.0), 1..40),
        ) {
            let footprints: Vec<Footprint> = shapes
                .iter()
                .map(|&(x, y, a, b, yaw, disc)| {
                    if disc {
                        Footprint::Disc { center: DVec2::new(x, y), radius: a }
                    } else {
                        Footprint::rectangle(DVec2::new(x, y), DVec2::new(a, b), yaw)
                    }
                })
                .collect();
            let o = Oracle::new(footprints.clone(), area(2.0));
            for &(x, y, r) in &points {
                let p = DVec2::new(x, y);
                let exact = footprints
                    .iter()
                    .map(|f| f.distance_to_point(p))
                    .fold(f64::INFINITY, f64::min);
                proptest::prop_assert_eq!(o.clearance(p).to_bits(), exact.to_bits());
                let admissible = p.distance(DVec2::ZERO) <= 2.0 + TOLERANCE_M
                    && footprints.iter().all(|f| f.distance_to_point(p) >= r - TOLERANCE_M);
                proptest::prop_assert_eq!(o.admissible(p, r), admissible);
            }
        }
    }
}
