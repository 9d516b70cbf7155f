//! A terrain map fused over many frames: ground / obstacle / unknown evidence and height on a
//! square grid in the world, and the landing disc chosen on it.
//!
//! Each frame's per-pixel classification (a [`crate::DetectionResult`] mask) is projected into
//! the world with the camera pose the caller estimates (a flight controller's attitude and
//! position, never ground truth). Every cell a frame sees casts one vote per frame:
//!
//! - **obstacle** when at least [`OBSTACLE_VOTE_FRACTION`] of the cell's samples are obstacle
//!   pixels *or* lie more than [`MapConfig::ground_tolerance_m`] above or below the ground
//!   level (so a table top, a platform or a pit floor that fills a whole view, and that the
//!   single-frame detector may take for the ground plane, is an obstacle here);
//! - **ground** otherwise, when the cell has ground samples.
//!
//! Pixels without a reading (holes, dropouts, beyond the range cap) and pixels the detector
//! left unknown cast no vote: they are *unknown*, never evidence of an obstacle. Votes add up
//! as log-odds, clamped so that a cell seen as an obstacle once needs a few clear views to
//! become ground again and the other way round. A cell is known ground below
//! [`GROUND_BELOW`], an obstacle above [`OBSTACLE_ABOVE`], unknown between.
//!
//! The ground level is the caller's: the height of the take-off ground in the world frame
//! (the vehicle's height above its take-off point comes from its own estimator).
//!
//! [`TerrainMap::best_disc`] returns the centre of the largest disc of known-ground cells
//! (an exact Euclidean distance transform over the grid; unknown and obstacle cells and the
//! map's border bound it), with hysteresis: the current spot is kept unless another is
//! clearly roomier.

use crate::frame::DepthFrame;
use crate::landing_point::edt_1d;
use crate::mask::{GROUND, OBSTACLE};
pub use crate::synth::CameraPose;
use thiserror::Error;

/// Log-odds added by an obstacle vote.
pub const L_OBSTACLE: f32 = 1.2;
/// Log-odds added by a ground vote.
pub const L_GROUND: f32 = -0.4;
/// Log-odds floor: a cell seen clear many times is no longer ground after one obstacle view
/// and an obstacle after two.
pub const L_MIN: f32 = -1.6;
/// Log-odds ceiling.
pub const L_MAX: f32 = 3.5;
/// A cell is known ground at or below this log-odds (three clear views of an unseen cell).
pub const GROUND_BELOW: f32 = -1.1;
/// A cell is an obstacle at or above this log-odds (one obstacle view of an unseen cell).
pub const OBSTACLE_ABOVE: f32 = 0.6;
/// A cell votes obstacle in a frame when at least this fraction of its samples are obstacle.
/// A quarter: stray obstacle pixels of noise stay below it, a pole or an edge that covers a
/// quarter of a 5 cm cell does not.
pub const OBSTACLE_VOTE_FRACTION: f64 = 0.25;
/// A new spot replaces the current one only when its disc is this much larger, m.
pub const HYSTERESIS_M: f64 = 0.1;
/// At most this many cells along a side; a larger area gets larger cells.
pub const MAX_CELLS_PER_SIDE: usize = 2048;

/// Where the map lies and how it reads frames.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MapConfig {
    /// Centre of the mapped square, world [x, y] m.
    pub center_m: [f64; 2],
    /// Half the side of the mapped square, m.
    pub half_extent_m: f64,
    /// Cell edge, m (at least; widened to keep within [`MAX_CELLS_PER_SIDE`]).
    pub cell_m: f64,
    /// Height of the take-off ground in the world frame, m.
    pub ground_z_m: f64,
    /// A reading further than this above or below the ground level is an obstacle, m.
    /// Default 0.12: under half of the lowest step the library asks to see (25 cm), and
    /// several times the height error of a 2 m view (baro and attitude estimate, a few cm).
    pub ground_tolerance_m: f64,
    /// Every `pixel_stride`-th pixel of every `pixel_stride`-th row is projected. Default 4:
    /// a 5 cm cell spans 14 pixels at 2 m with the Kinect's 580 px focal length, so each cell
    /// still gets about a dozen samples per frame, at a sixteenth of the cost.
    pub pixel_stride: usize,
    /// Readings beyond this are no reading, mm.
    pub max_depth_mm: u16,
}

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            center_m: [0.0, 0.0],
            half_extent_m: 6.0,
            cell_m: 0.05,
            ground_z_m: 0.0,
            ground_tolerance_m: 0.12,
            pixel_stride: 4,
            max_depth_mm: 5000,
        }
    }
}

/// A map configuration that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MapError {
    /// A field out of its range.
    #[error("terrain map: {field}: expected {expected}, got {got}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
        /// The value.
        got: f64,
    },
}

/// What the map says of one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CellClass {
    /// Not seen often enough (or never).
    Unknown,
    /// Known ground.
    Ground,
    /// Obstacle (or a surface off the ground level).
    Obstacle,
}

/// A landing disc on the map.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Disc {
    /// Centre, world [x, y] m.
    pub center_m: [f64; 2],
    /// Distance from the centre to the nearest cell that is not known ground (or to the
    /// map's border), m.
    pub clearance_m: f64,
}

/// The cells of a disc by class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct DiscCheck {
    /// Cells whose centre lies in the disc.
    pub cells: usize,
    /// Of them, known ground.
    pub ground: usize,
    /// Of them, obstacles.
    pub obstacle: usize,
}

impl DiscCheck {
    /// Cells neither ground nor obstacle.
    pub fn unknown(&self) -> usize {
        self.cells - self.ground - self.obstacle
    }
}

/// Counts over the whole map, for reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MapSummary {
    /// Cell edge, m.
    pub cell_m: f64,
    /// Cells along x and y.
    pub cells: [usize; 2],
    /// Centre of the map, world [x, y] m.
    pub center_m: [f64; 2],
    /// The ground level used, world z m.
    pub ground_z_m: f64,
    /// Frames fused.
    pub frames: u64,
    /// Known-ground cells.
    pub ground_cells: usize,
    /// Obstacle cells.
    pub obstacle_cells: usize,
    /// Cells with some evidence that are still unknown.
    pub uncertain_cells: usize,
    /// Known-ground area, m².
    pub ground_area_m2: f64,
    /// Obstacle area, m².
    pub obstacle_area_m2: f64,
}

/// The fused map. Reuses its buffers frame to frame.
#[derive(Debug, Clone)]
pub struct TerrainMap {
    cfg: MapConfig,
    nx: usize,
    ny: usize,
    /// World x, y of the corner of cell (0, 0).
    origin: [f64; 2],
    logodds: Vec<f32>,
    height_sum: Vec<f32>,
    height_n: Vec<u32>,
    frame_ground: Vec<u16>,
    frame_obstacle: Vec<u16>,
    touched: Vec<u32>,
    /// Squared distance, in cells, to the nearest cell that is not known ground; valid when
    /// `dist_fresh`.
    dist: Vec<f64>,
    dist_fresh: bool,
    f: Vec<f64>,
    d: Vec<f64>,
    v: Vec<usize>,
    z: Vec<f64>,
    frames: u64,
}

impl TerrainMap {
    /// An empty map (every cell unknown).
    pub fn new(cfg: MapConfig) -> Result<TerrainMap, MapError> {
        let positive = |field, got: f64| {
            if got.is_finite() && got > 0.0 {
                Ok(())
            } else {
                Err(MapError::Invalid {
                    field,
                    expected: "a finite value > 0",
                    got,
                })
            }
        };
        positive("half_extent_m", cfg.half_extent_m)?;
        positive("cell_m", cfg.cell_m)?;
        positive("ground_tolerance_m", cfg.ground_tolerance_m)?;
        for (field, got) in [
            ("center_m", cfg.center_m[0]),
            ("center_m", cfg.center_m[1]),
            ("ground_z_m", cfg.ground_z_m),
        ] {
            if !got.is_finite() {
                return Err(MapError::Invalid {
                    field,
                    expected: "a finite value",
                    got,
                });
            }
        }
        if cfg.pixel_stride == 0 {
            return Err(MapError::Invalid {
                field: "pixel_stride",
                expected: "at least 1",
                got: 0.0,
            });
        }
        let mut cfg = cfg;
        let side = 2.0 * cfg.half_extent_m;
        cfg.cell_m = cfg.cell_m.max(side / MAX_CELLS_PER_SIDE as f64);
        let n = ((side / cfg.cell_m).ceil() as usize).clamp(1, MAX_CELLS_PER_SIDE);
        let cells = n * n;
        let half = 0.5 * n as f64 * cfg.cell_m;
        Ok(TerrainMap {
            origin: [cfg.center_m[0] - half, cfg.center_m[1] - half],
            cfg,
            nx: n,
            ny: n,
            logodds: vec![0.0; cells],
            height_sum: vec![0.0; cells],
            height_n: vec![0; cells],
            frame_ground: vec![0; cells],
            frame_obstacle: vec![0; cells],
            touched: Vec::new(),
            dist: vec![0.0; cells],
            dist_fresh: false,
            f: vec![0.0; n + 1],
            d: vec![0.0; n + 1],
            v: vec![0; n + 1],
            z: vec![0.0; n + 2],
            frames: 0,
        })
    }

    /// The configuration (with the cell edge actually used).
    pub fn config(&self) -> &MapConfig {
        &self.cfg
    }

    /// Cells along x and y.
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Frames fused so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Sets the ground level (world z of the take-off ground), m. Evidence already fused
    /// stays.
    pub fn set_ground_z(&mut self, z_m: f64) {
        if z_m.is_finite() {
            self.cfg.ground_z_m = z_m;
        }
    }

    /// The cell holding world point (x, y), if it is on the map.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fx = (x - self.origin[0]) / self.cfg.cell_m;
        let fy = (y - self.origin[1]) / self.cfg.cell_m;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        (ix < self.nx && iy < self.ny).then_some((ix, iy))
    }

    /// World [x, y] of the centre of cell (ix, iy).
    pub fn cell_center(&self, ix: usize, iy: usize) -> [f64; 2] {
        [
            self.origin[0] + (ix as f64 + 0.5) * self.cfg.cell_m,
            self.origin[1] + (iy as f64 + 0.5) * self.cfg.cell_m,
        ]
    }

    /// What the map says of cell (ix, iy) (unknown off the map).
    pub fn class(&self, ix: usize, iy: usize) -> CellClass {
        if ix >= self.nx || iy >= self.ny {
            return CellClass::Unknown;
        }
        let l = self.logodds[iy * self.nx + ix];
        if l <= GROUND_BELOW {
            CellClass::Ground
        } else if l >= OBSTACLE_ABOVE {
            CellClass::Obstacle
        } else {
            CellClass::Unknown
        }
    }

    /// Mean world height of the readings in cell (ix, iy), if it had any.
    pub fn height(&self, ix: usize, iy: usize) -> Option<f64> {
        if ix >= self.nx || iy >= self.ny {
            return None;
        }
        let i = iy * self.nx + ix;
        let n = self.height_n[i];
        (n > 0).then(|| f64::from(self.height_sum[i]) / f64::from(n))
    }

    /// Fuses one frame: `mask` is the detector's classification of `frame` (row-major, same
    /// size; [`crate::mask`] classes), `pose` the camera's estimated pose in the world (ENU,
    /// z up). A mask of the wrong size is ignored (returns `false`).
    pub fn update(&mut self, frame: &DepthFrame<'_>, mask: &[u8], pose: &CameraPose) -> bool {
        let (w, h) = (frame.width(), frame.height());
        if mask.len() != w * h {
            return false;
        }
        let k = *frame.intrinsics();
        let [ax, ay, az] = pose.axes;
        let p = pose.position;
        let s = self.cfg.pixel_stride;
        let inv_cell = 1.0 / self.cfg.cell_m;
        let (gz, tol) = (self.cfg.ground_z_m, self.cfg.ground_tolerance_m);
        let max = self.cfg.max_depth_mm;
        for v in (0..h).step_by(s) {
            let yn = (v as f64 - k.cy) / k.fy;
            // World direction of (u = cx, v) per metre of depth, and its change per unit of
            // the normalised x.
            let base = [ay[0] * yn + az[0], ay[1] * yn + az[1], ay[2] * yn + az[2]];
            let drow = frame.row(v);
            let mrow = &mask[v * w..(v + 1) * w];
            for u in (0..w).step_by(s) {
                let d = drow[u];
                let m = mrow[u];
                if d == 0 || d > max || (m != GROUND && m != OBSTACLE) {
                    continue;
                }
                let xn = (u as f64 - k.cx) / k.fx;
                let zc = f64::from(d) * 1e-3;
                let wx = p[0] + zc * (ax[0] * xn + base[0]);
                let wy = p[1] + zc * (ax[1] * xn + base[1]);
                let wz = p[2] + zc * (ax[2] * xn + base[2]);
                let fx = (wx - self.origin[0]) * inv_cell;
                let fy = (wy - self.origin[1]) * inv_cell;
                if !(fx >= 0.0 && fy >= 0.0) {
                    continue;
                }
                let (ix, iy) = (fx as usize, fy as usize);
                if ix >= self.nx || iy >= self.ny {
                    continue;
                }
                let i = iy * self.nx + ix;
                if self.frame_ground[i] == 0 && self.frame_obstacle[i] == 0 {
                    self.touched.push(i as u32);
                }
                let off_level = (wz - gz).abs() > tol;
                if m == OBSTACLE || off_level {
                    self.frame_obstacle[i] = self.frame_obstacle[i].saturating_add(1);
                } else {
                    self.frame_ground[i] = self.frame_ground[i].saturating_add(1);
                }
                self.height_sum[i] += wz as f32;
                self.height_n[i] += 1;
            }
        }
        for &c in &self.touched {
            let i = c as usize;
            let (g, o) = (
                f64::from(self.frame_ground[i]),
                f64::from(self.frame_obstacle[i]),
            );
            let vote = if o >= OBSTACLE_VOTE_FRACTION * (g + o) {
                L_OBSTACLE
            } else {
                L_GROUND
            };
            self.logodds[i] = (self.logodds[i] + vote).clamp(L_MIN, L_MAX);
            self.frame_ground[i] = 0;
            self.frame_obstacle[i] = 0;
        }
        let changed = !self.touched.is_empty();
        self.touched.clear();
        if changed {
            self.dist_fresh = false;
        }
        self.frames += 1;
        true
    }

    /// Squared distances to the nearest cell that is not known ground.
    fn distances(&mut self) {
        if self.dist_fresh {
            return;
        }
        let (nx, ny) = (self.nx, self.ny);
        let big = ((nx + ny) * (nx + ny)) as f64 + 1.0;
        for (d, &l) in self.dist.iter_mut().zip(&self.logodds) {
            *d = if l <= GROUND_BELOW { big } else { 0.0 };
        }
        for x in 0..nx {
            for y in 0..ny {
                self.f[y] = self.dist[y * nx + x];
            }
            edt_1d(&self.f[..ny], &mut self.d[..ny], &mut self.v, &mut self.z);
            for y in 0..ny {
                self.dist[y * nx + x] = self.d[y];
            }
        }
        for y in 0..ny {
            self.f[..nx].copy_from_slice(&self.dist[y * nx..(y + 1) * nx]);
            edt_1d(&self.f[..nx], &mut self.d[..nx], &mut self.v, &mut self.z);
            self.dist[y * nx..(y + 1) * nx].copy_from_slice(&self.d[..nx]);
        }
        self.dist_fresh = true;
    }

    /// Clearance of cell i: to the edge of the nearest cell that is not known ground, or to
    /// the map's border (beyond it nothing is known), m.
    fn clearance_of(&self, ix: usize, iy: usize) -> f64 {
        let i = iy * self.nx + ix;
        if self.logodds[i] > GROUND_BELOW {
            return 0.0;
        }
        let c = self.cfg.cell_m;
        let to_blocked = (self.dist[i].sqrt() - 0.5) * c;
        let to_border = ((ix as f64 + 0.5).min((self.nx - ix) as f64 - 0.5))
            .min((iy as f64 + 0.5).min((self.ny - iy) as f64 - 0.5))
            * c;
        to_blocked.min(to_border).max(0.0)
    }

    /// The clearance at world point (x, y), m (0 off the map or on a cell not known ground).
    pub fn clearance_at(&mut self, x: f64, y: f64) -> f64 {
        self.distances();
        self.cell_of(x, y)
            .map_or(0.0, |(ix, iy)| self.clearance_of(ix, iy))
    }

    /// The landing spot: the centre of the largest disc of known ground at least `radius_m`
    /// in radius. Discs are compared up to twice the radius (beyond that every spot is roomy
    /// enough) and ties go to the spot nearest `prefer_m`. Only centres within `area_m` of
    /// `prefer_m` are candidates (the disc itself may reach beyond). With `current`, that spot
    /// is kept while its disc still fits unless another is at least [`HYSTERESIS_M`] roomier.
    pub fn best_disc(
        &mut self,
        radius_m: f64,
        current: Option<[f64; 2]>,
        prefer_m: [f64; 2],
        area_m: f64,
    ) -> Option<Disc> {
        self.distances();
        let cap = 2.0 * radius_m;
        let mut best: Option<(f64, f64, usize, usize)> = None;
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                if self.dist[iy * self.nx + ix] == 0.0 {
                    continue;
                }
                let clearance = self.clearance_of(ix, iy);
                if clearance < radius_m {
                    continue;
                }
                let score = clearance.min(cap);
                let [cx, cy] = self.cell_center(ix, iy);
                let near = (cx - prefer_m[0]).hypot(cy - prefer_m[1]);
                if near > area_m {
                    continue;
                }
                let better = match best {
                    None => true,
                    Some((s, n, _, _)) => score > s || (score == s && near < n),
                };
                if better {
                    best = Some((score, near, ix, iy));
                }
            }
        }
        let (score, _, ix, iy) = best?;
        let found = Disc {
            center_m: self.cell_center(ix, iy),
            clearance_m: self.clearance_of(ix, iy),
        };
        if let Some(c) =
            current.filter(|c| (c[0] - prefer_m[0]).hypot(c[1] - prefer_m[1]) <= area_m)
        {
            if let Some((cx, cy)) = self.cell_of(c[0], c[1]) {
                let kept = self.clearance_of(cx, cy);
                if kept >= radius_m && score < kept.min(cap) + HYSTERESIS_M {
                    return Some(Disc {
                        center_m: c,
                        clearance_m: kept,
                    });
                }
            }
        }
        Some(found)
    }

    /// The cells whose centres lie within `radius_m` of world point `center_m`, by class.
    pub fn check_disc(&self, center_m: [f64; 2], radius_m: f64) -> DiscCheck {
        let mut out = DiscCheck::default();
        let c = self.cfg.cell_m;
        let r2 = radius_m * radius_m;
        let lo = |v: f64, o: f64| ((v - radius_m - o) / c).floor().max(0.0) as usize;
        let hi = |v: f64, o: f64, n: usize| {
            (((v + radius_m - o) / c).ceil().max(0.0) as usize).min(n.saturating_sub(1))
        };
        let (x0, x1) = (
            lo(center_m[0], self.origin[0]),
            hi(center_m[0], self.origin[0], self.nx),
        );
        let (y0, y1) = (
            lo(center_m[1], self.origin[1]),
            hi(center_m[1], self.origin[1], self.ny),
        );
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                let [wx, wy] = self.cell_center(ix, iy);
                let (dx, dy) = (wx - center_m[0], wy - center_m[1]);
                if dx * dx + dy * dy > r2 {
                    continue;
                }
                out.cells += 1;
                match self.class(ix, iy) {
                    CellClass::Ground => out.ground += 1,
                    CellClass::Obstacle => out.obstacle += 1,
                    CellClass::Unknown => {}
                }
            }
        }
        out
    }

    /// Counts over the whole map.
    pub fn summary(&self) -> MapSummary {
        let (mut g, mut o, mut u) = (0, 0, 0);
        for (i, &l) in self.logodds.iter().enumerate() {
            if l <= GROUND_BELOW {
                g += 1;
            } else if l >= OBSTACLE_ABOVE {
                o += 1;
            } else if self.height_n[i] > 0 {
                u += 1;
            }
        }
        let a = self.cfg.cell_m * self.cfg.cell_m;
        MapSummary {
            cell_m: self.cfg.cell_m,
            cells: [self.nx, self.ny],
            center_m: self.cfg.center_m,
            ground_z_m: self.cfg.ground_z_m,
            frames: self.frames,
            ground_cells: g,
            obstacle_cells: o,
            uncertain_cells: u,
            ground_area_m2: g as f64 * a,
            obstacle_area_m2: o as f64 * a,
        }
    }
}

#[cfg(test)]
mod tests;
