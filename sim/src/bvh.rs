//! A small bounding-volume hierarchy over axis-aligned boxes, built once per scene.
//!
//! The static geometry is queried per pixel by the CPU depth renderer and per physics step by
//! the plant; a linear scan over the obstacles made both cost grow with the scene. This tree
//! answers the same questions in about log(n) box tests:
//!
//! - [`Bvh::cast`]: the boxes a ray segment passes through, nearest node first, with a bound
//!   the caller shrinks as it finds hits (everything entered beyond the bound is skipped);
//! - [`Bvh::for_each`] / [`Bvh::any`]: the boxes a convex test accepts (a view frustum, a
//!   sphere), for any test that accepts a box whenever it accepts a box inside it.
//!
//! The tree only prunes: a caller that tests each item exactly as a linear scan would gets the
//! linear scan's answer. Nodes bound their children exactly (min/max of the children's corners,
//! no rounding), so a monotone test never rejects a node holding an item it accepts.
//!
//! Built top down, splitting each node at the median item (by box centre along the longest
//! axis of the centres; ties by item index), so the depth is at most ⌈log₂ n⌉ and the build
//! is deterministic.

use glam::DVec3;

/// An axis-aligned box `lo ≤ p ≤ hi` (closed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub lo: DVec3,
    /// Maximum corner.
    pub hi: DVec3,
}

impl Aabb {
    /// The smallest box holding both.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The box grown by `pad` on every side.
    pub fn padded(&self, pad: f64) -> Aabb {
        Aabb {
            lo: self.lo - DVec3::splat(pad),
            hi: self.hi + DVec3::splat(pad),
        }
    }

    /// Centre of the box.
    pub fn center(&self) -> DVec3 {
        0.5 * (self.lo + self.hi)
    }

    /// Squared distance from `p` to the box (0 inside).
    #[inline]
    pub fn distance_squared(&self, p: DVec3) -> f64 {
        (self.lo - p)
            .max(p - self.hi)
            .max(DVec3::ZERO)
            .length_squared()
    }

    /// The parameter interval `[t0, t1] ∩ [t_min, t_max]` over which `o + t·d` lies in the box
    /// (slab test; an axis with `d = 0` is a containment test), as its entry `t0`, or `None`
    /// when the segment misses the box. `inv_d` is `1 / d` per component.
    #[inline]
    pub fn ray_entry(
        &self,
        o: DVec3,
        d: DVec3,
        inv_d: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<f64> {
        let mut t0 = t_min;
        let mut t1 = t_max;
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < self.lo[a] || o[a] > self.hi[a] {
                    return None;
                }
                continue;
            }
            let ta = (self.lo[a] - o[a]) * inv_d[a];
            let tb = (self.hi[a] - o[a]) * inv_d[a];
            let (near, far) = if ta <= tb { (ta, tb) } else { (tb, ta) };
            if near > t0 {
                t0 = near;
            }
            if far < t1 {
                t1 = far;
            }
            if t0 > t1 {
                return None;
            }
        }
        Some(t0)
    }
}

#[derive(Debug, Clone)]
struct Node {
    bounds: Aabb,
    /// Leaf: index of the first item in `Bvh::items`; inner: index of the first child (the
    /// second is `first + 1`).
    first: u32,
    /// Items in a leaf; 0 for an inner node.
    count: u32,
}

/// Items per leaf at most.
const LEAF_SIZE: usize = 2;
/// Traversal stack size: the depth is at most ⌈log₂ n⌉ + 1 ≤ 33 for `u32` item counts.
const STACK: usize = 64;

/// The hierarchy over a fixed list of boxes; items are their indices in that list.
#[derive(Debug, Clone, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Item indices, grouped by leaf.
    items: Vec<u32>,
    boxes: Vec<Aabb>,
}

impl Bvh {
    /// Builds the tree over `boxes` (item `i` is `boxes[i]`). Boxes must not hold NaN.
    pub fn new(boxes: &[Aabb]) -> Bvh {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len()),
            items: (0..boxes.len() as u32).collect(),
            boxes: boxes.to_vec(),
        };
        if boxes.is_empty() {
            return bvh;
        }
        let centers: Vec<DVec3> = boxes.iter().map(Aabb::center).collect();
        bvh.nodes.push(Node {
            bounds: boxes[0],
            first: 0,
            count: 0,
        });
        bvh.build(0, 0, boxes.len(), &centers);
        bvh
    }

    /// Fills node `node` with items `items[start..end]`.
    fn build(&mut self, node: usize, start: usize, end: usize, centers: &[DVec3]) {
        let slice = &mut self.items[start..end];
        let bounds = slice
            .iter()
            .map(|&i| self.boxes[i as usize])
            .reduce(|a, b| a.union(&b))
            .unwrap_or(self.boxes[slice[0] as usize]);
        self.nodes[node].bounds = bounds;
        if slice.len() <= LEAF_SIZE {
            self.nodes[node].first = start as u32;
            self.nodes[node].count = slice.len() as u32;
            return;
        }
        let (mut clo, mut chi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &i in slice.iter() {
            clo = clo.min(centers[i as usize]);
            chi = chi.max(centers[i as usize]);
        }
        let ext = chi - clo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        slice.sort_unstable_by(|&a, &b| {
            centers[a as usize][axis]
                .total_cmp(&centers[b as usize][axis])
                .then(a.cmp(&b))
        });
        let mid = start + slice.len() / 2;
        let left = self.nodes.len();
        let placeholder = Node {
            bounds,
            first: 0,
            count: 0,
        };
        self.nodes.push(placeholder.clone());
        self.nodes.push(placeholder);
        self.nodes[node].first = left as u32;
        self.nodes[node].count = 0;
        self.build(left, start, mid, centers);
        self.build(left + 1, mid, end, centers);
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    /// Whether the tree holds no items.
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// The box of item `i`.
    pub fn item_box(&self, i: u32) -> &Aabb {
        &self.boxes[i as usize]
    }

    /// Visits the items whose boxes the segment `o + t·d`, `t_min ≤ t ≤ bound`, passes
    /// through, nearer nodes first. `visit(item, bound)` returns the new bound (the nearest
    /// hit so far, or `bound` unchanged); nodes and items entered beyond it are skipped.
    /// An item entered exactly at the bound is still visited (ties are the caller's to break).
    pub fn cast(
        &self,
        o: DVec3,
        d: DVec3,
        t_min: f64,
        mut bound: f64,
        mut visit: impl FnMut(u32, f64) -> f64,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let inv_d = DVec3::ONE / d;
        let Some(t_root) = self.nodes[0].bounds.ray_entry(o, d, inv_d, t_min, bound) else {
            return;
        };
        let mut stack = [(0u32, 0.0f64); STACK];
        stack[0] = (0, t_root);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (n, entry) = stack[top];
            if entry > bound {
                continue;
            }
            let node = &self.nodes[n as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for &item in &self.items[first..first + node.count as usize] {
                    if self.boxes[item as usize]
                        .ray_entry(o, d, inv_d, t_min, bound)
                        .is_some()
                    {
                        bound = visit(item, bound);
                    }
                }
                continue;
            }
            let (a, b) = (node.first, node.first + 1);
            let ta = self.nodes[a as usize]
                .bounds
                .ray_entry(o, d, inv_d, t_min, bound);
            let tb = self.nodes[b as usize]
                .bounds
                .ray_entry(o, d, inv_d, t_min, bound);
            // Push the farther child first so that the nearer one is popped next.
            let mut push = |n: u32, t: f64| {
                stack[top] = (n, t);
                top += 1;
            };
            match (ta, tb) {
                (Some(ta), Some(tb)) if ta <= tb => {
                    push(b, tb);
                    push(a, ta);
                }
                (Some(ta), Some(tb)) => {
                    push(a, ta);
                    push(b, tb);
                }
                (Some(ta), None) => push(a, ta),
                (None, Some(tb)) => push(b, tb),
                (None, None) => {}
            }
        }
    }

    /// Calls `visit(item)` for every item whose box `accepts` takes, in no particular order.
    /// `accepts` must take every box that contains a box it takes (true of any test of the
    /// form "the box meets convex region R").
    pub fn for_each(&self, accepts: impl Fn(&Aabb) -> bool, mut visit: impl FnMut(u32)) {
        self.walk(accepts, |i| {
            visit(i);
            false
        });
    }

    /// Whether `accepts` takes any item's box (same condition on `accepts` as
    /// [`Bvh::for_each`]); the same answer as testing every box in turn.
    pub fn any(&self, accepts: impl Fn(&Aabb) -> bool) -> bool {
        self.walk(accepts, |_| true)
    }

    /// Depth-first walk over the accepted items; stops when `visit` returns true (and says so).
    fn walk(&self, accepts: impl Fn(&Aabb) -> bool, mut visit: impl FnMut(u32) -> bool) -> bool {
        if self.nodes.is_empty() || !accepts(&self.nodes[0].bounds) {
            return false;
        }
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for &item in &self.items[first..first + node.count as usize] {
                    if accepts(&self.boxes[item as usize]) && visit(item) {
                        return true;
                    }
                }
                continue;
            }
            for child in [node.first + 1, node.first] {
                if accepts(&self.nodes[child as usize].bounds) {
                    stack[top] = child;
                    top += 1;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let c = DVec3::new((i % 10) as f64, (i / 10) as f64, 0.0);
                Aabb {
                    lo: c - DVec3::splat(0.25),
                    hi: c + DVec3::splat(0.25),
                }
            })
            .collect()
    }

    #[test]
    fn queries_match_a_linear_scan() {
        for n in [0, 1, 2, 3, 7, 100] {
            let boxes = grid(n);
            let bvh = Bvh::new(&boxes);
            for (k, p) in [
                DVec3::ZERO,
                DVec3::new(4.6, 3.3, 0.2),
                DVec3::new(9.0, 9.0, 1.0),
            ]
            .into_iter()
            .enumerate()
            {
                let r2 = [0.01, 0.5, 4.0][k];
                let accepts = |b: &Aabb| b.distance_squared(p) < r2;
                let mut got = Vec::new();
                bvh.for_each(accepts, |i| got.push(i));
                got.sort_unstable();
                let want: Vec<u32> = (0..n as u32)
                    .filter(|&i| accepts(&boxes[i as usize]))
                    .collect();
                assert_eq!(got, want, "n = {n}, p = {p}");
                assert_eq!(bvh.any(accepts), !want.is_empty());
            }
        }
    }

    #[test]
    fn cast_visits_the_boxes_on_the_ray_nearest_first() {
        let boxes = grid(100);
        let bvh = Bvh::new(&boxes);
        let o = DVec3::new(-1.0, 2.0, 0.0);
        let d = DVec3::X;
        let mut seen = Vec::new();
        bvh.cast(o, d, 0.0, 100.0, |i, bound| {
            seen.push(i);
            bound
        });
        seen.sort_unstable();
        assert_eq!(seen, (20..30).collect::<Vec<u32>>());
        // With the bound set at the first box visited, only boxes entered by then remain.
        let mut first = None;
        bvh.cast(o, d, 0.0, 100.0, |i, bound| {
            first.get_or_insert(i);
            bound.min(boxes[i as usize].lo.x - o.x)
        });
        assert_eq!(first, Some(20));
    }
}
