//! Forward-view ground model for A2 and A3 (thesis chapter 3 with a sensor looking ahead
//! rather than down).
//!
//! In a forward or oblique view the envelope E(r) (the row maximum, eq. 3.3) is the floor
//! only on some rows: rows above the floor's far edge see walls and furniture, rows where a
//! shiny floor returns no readings or furniture hides it carry an object's depth, rows whose
//! floor lies beyond the range cap carry whatever is nearer, and the far floor is noisy. The
//! thesis's exclusion rules assume one monotone run with a few plateaus; on real rooms they
//! often keep the wrong run. This module keeps the envelope, the roll search and the per-row
//! band, and changes three things:
//!
//! 1. **The curve family.** For a floor at height h below a camera pitched down by θ,
//!    1/z = (sin θ + (v − c_y) cos θ / f_y) / h: the inverse envelope is a *line* in the
//!    (rotated) row index, w(r) = a + b·r, b > 0 (depth grows toward the top) — the curve
//!    the thesis's double exponential approximates. The slope b = cos θ/(h·f_y) is limited to
//!    floors between [`ForwardConfig::min_height_m`] and [`ForwardConfig::max_height_m`]
//!    below a camera pitched at most [`ForwardConfig::max_pitch_down_deg`]; walls facing the
//!    camera and ceilings have b < 0 and are never chosen.
//! 2. **The fit** ([`search`]): lines through pairs of envelope rows (the envelope ignores
//!    each row's farthest [`ForwardConfig::drop_fraction`] of readings), scored by the
//!    readings of every row inside the band T of the line minus those beyond it (the floor
//!    is the farthest surface of its rows), then refined by least squares on the readings
//!    inside the band ([`refine`]).
//! 3. **The roll search** (A3): every roll in ±[`ForwardConfig::max_roll_deg`] (the
//!    thesis's limit for a forward view is 10°) in steps of [`ForwardConfig::roll_step_deg`]
//!    gets its own envelope and line, and the roll whose line explains the most readings
//!    wins — the score of eq. 3.2 (row histogram peaks) prefers any large surface of constant
//!    depth, which in a forward view is as often a wall as the floor. The refinement then
//!    makes the roll continuous.
//!
//! The band is the crate's T(z) = max(T₀, k·z²) (the Kinect's σ_z grows as z²), which is a
//! constant width in inverse depth beyond 2 m. The A2 bias rescale, bands, classification
//! and verdict then run unchanged.
//!
//! **At the sensor's rate**: 11–20 ms a 640×480 frame with the roll search on one core of
//! a loaded machine, against 44–62 ms for the plain search (`examples/forward_speed.rs`).
//! Where the plain search's time went: a fresh profile and 780 line hypotheses scored over
//! every row, at each of 13 rolls, then up to ten passes of the refinement. The roll is now
//! chosen on a coarse profile (every fourth column of every second row, rows of two, bins
//! eight times as wide, 20 envelope rows); only the chosen roll, and a half step beside it
//! whose coarse score comes within 2 % of it, are searched at full resolution, the full
//! search given a bar from the coarse line so that hopeless hypotheses stop early (the line
//! found is the one of the full search at that roll); a score looks each row's band up in a
//! table ([`search::BandTable`]) instead of dividing; the profile's loops do not branch on
//! invalid readings; the refinement takes every fourth pixel of every fourth row and the
//! envelope's RMS (`fit_rms_mm`) every second column. The masks stay within 0.5 % of the
//! plain search's on the real frames (tests); the plain search is kept for that comparison.

pub mod profile;
pub mod refine;
pub mod search;

use crate::a2::CurveStage;
use crate::classify::{self, Counts};
use crate::config::DetectorConfig;
use crate::frame::DepthFrame;
use crate::result::DetectionResult;
use crate::rotate::RowMap;
use crate::verdict::Components;
use crate::Method;
use profile::{RowProfile, Sampling};
use refine::InversePlane;
use search::{LineSearch, Scoring, SlopeRange};

/// Parameters of the forward-view model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ForwardConfig {
    /// Lowest camera height above the floor the slope search admits, m.
    pub min_height_m: f64,
    /// Highest camera height above the floor the slope search admits, m.
    pub max_height_m: f64,
    /// Steepest downward pitch the slope search admits, degrees. A forward view: near 90°
    /// the floor's inverse depth is flat in the rows, like a wall's, and the two cannot be
    /// told apart by slope (use [`crate::Method::Lz`] for a down-facing camera).
    pub max_pitch_down_deg: f64,
    /// Largest roll A3 searches, degrees (either sign).
    pub max_roll_deg: f64,
    /// Step of the A3 roll search, degrees (the best is then looked at half a step either
    /// side, and the refinement makes it continuous).
    pub roll_step_deg: f64,
    /// Envelope rows sampled for the two-row line hypotheses.
    pub candidate_rows: usize,
    /// Weight of a reading beyond the line against a reading on it.
    pub beyond_weight: f64,
    /// Fraction of each row's farthest readings ignored by the envelope (at least two):
    /// real frames carry isolated readings beyond the floor (reflections, mixed pixels at
    /// depth edges), which the plain row maximum follows.
    pub drop_fraction: f64,
    /// Column stride of the readings the full-resolution search scores with (1 = every
    /// pixel).
    pub search_stride: usize,
    /// Least-squares refinement rounds on the readings inside the band (0 = none).
    pub refine_rounds: usize,
}

impl Default for ForwardConfig {
    fn default() -> Self {
        Self {
            min_height_m: 0.2,
            max_height_m: 3.0,
            max_pitch_down_deg: 60.0,
            max_roll_deg: 10.0,
            roll_step_deg: 2.0,
            candidate_rows: 40,
            beyond_weight: 1.0,
            drop_fraction: 0.03,
            search_stride: 2,
            refine_rounds: 3,
        }
    }
}

/// The fitted inverse-depth line w(r) = a + b·r (1/mm, r in rotated rows).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InverseLine {
    /// Intercept, 1/mm.
    pub a: f64,
    /// Slope, 1/mm per row.
    pub b: f64,
}

impl InverseLine {
    /// Expected depth at row `r`, mm (NaN above the horizon).
    pub fn depth(&self, r: f64) -> f64 {
        let w = self.a + self.b * r;
        if w > 0.0 {
            1.0 / w
        } else {
            f64::NAN
        }
    }

    /// The same ground as w = α·x + β·y + γ, for rows of `map` (row angle θ, offset ρ₀ =
    /// `map.rho(c_x, c_y)`): α = −b·sin θ, β = b·cos θ, γ = a + b·ρ₀ (unflipped maps).
    pub fn to_plane(&self, map: &RowMap, cx: f64, cy: f64) -> InversePlane {
        let (s, c) = map.theta().sin_cos();
        InversePlane {
            alpha: -self.b * s,
            beta: self.b * c,
            gamma: self.a + self.b * map.rho(cx, cy),
        }
    }

    /// The line of `plane` in rows of the map that makes it constant along rows.
    pub fn from_plane(
        plane: &InversePlane,
        w: usize,
        h: usize,
        cx: f64,
        cy: f64,
    ) -> (Self, RowMap) {
        let (theta, b) = plane.angle_and_slope();
        let map = RowMap::new(theta, false, w, h, cx, cy);
        let line = Self {
            a: plane.gamma - b * map.rho(cx, cy),
            b,
        };
        (line, map)
    }
}

/// How the search trades exactness for time (what makes the model run at the sensor's
/// rate); [`Speed::REFERENCE`] is the plain search it is checked against.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Speed {
    /// Choose the roll on a coarse profile (these readings, rows and bins, this many
    /// envelope rows for the line hypotheses), then search only the chosen roll and the
    /// half steps beside it at the full resolution of [`ForwardConfig::search_stride`] and
    /// [`ForwardConfig::candidate_rows`]; `None`: every roll at full resolution.
    coarse: Option<(Sampling, usize)>,
    /// Compute every row's band exactly rather than look it up ([`search::BandTable`]).
    exact_bands: bool,
    /// Pixel stride of the refinement (`None`: [`ForwardConfig::search_stride`]).
    refine_stride: Option<usize>,
    /// With a coarse search: the share of the chosen roll's coarse score a half step beside
    /// it may fall short by and still be looked at in full.
    half_margin: f64,
    /// Column stride of the envelope whose RMS about the line is `fit_rms_mm`.
    rms_cols: usize,
}

impl Speed {
    /// Every roll at full resolution, exact bands, the refinement at the search's stride.
    #[cfg(test)]
    const REFERENCE: Self = Self {
        coarse: None,
        exact_bands: true,
        refine_stride: None,
        half_margin: 0.0,
        rms_cols: 1,
    };
    /// The roll chosen on every fourth column of every second row, in profile rows of two
    /// map rows and bins of 8·[`profile::BIN_W`], from 20 envelope rows; a half step looked
    /// at in full only within 2 % of the chosen roll's coarse score; bands looked up; the
    /// refinement on every fourth pixel of every fourth row; the envelope RMS on every
    /// second column (it moves by under 1 mm on the real frames). On the real frames of
    /// `../shared/realdata` its masks differ from [`Self::REFERENCE`]'s in at most 0.31 %
    /// of the pixels (the forward module's tests hold it to 0.5 %).
    const FAST: Self = Self {
        coarse: Some((
            Sampling {
                cols: 4,
                rows: 2,
                shift: 1,
                bin_shift: 3,
            },
            20,
        )),
        exact_bands: false,
        refine_stride: Some(4),
        half_margin: 0.02,
        rms_cols: 2,
    };
}

impl Default for Speed {
    fn default() -> Self {
        Self::FAST
    }
}

/// Buffers and settings of the forward-view detector; reused frame to frame.
#[derive(Debug, Clone, Default)]
pub struct ForwardDetector {
    /// Model parameters.
    pub forward: ForwardConfig,
    stage: CurveStage,
    components: Components,
    profile: RowProfile,
    search: LineSearch,
    env: Vec<u16>,
    count: Vec<u32>,
    filtered: Vec<f64>,
    speed: Speed,
    /// The line of the last frame, in rows of its roll, if one was found.
    pub line: Option<InverseLine>,
    /// The ground of the last frame as w = α·x + β·y + γ, if one was found.
    pub plane: Option<InversePlane>,
}

impl ForwardDetector {
    /// A detector with `forward` parameters.
    pub fn new(forward: ForwardConfig) -> Self {
        Self {
            forward,
            ..Self::default()
        }
    }

    /// The slopes a floor within the configured heights and pitches makes, for focal
    /// length `fy` (pixels): b = cos θ/(h·f_y).
    pub fn slope_range(&self, fy: f64) -> SlopeRange {
        let f = &self.forward;
        SlopeRange {
            min: f.max_pitch_down_deg.to_radians().cos().max(0.0) / (f.max_height_m * 1000.0 * fy),
            max: 1.0 / (f.min_height_m * 1000.0 * fy),
        }
    }

    /// Runs the forward-view model on `frame` without (`roll` false, method
    /// `forward-level`) or with its roll search (`roll` true, method `forward`), using `cfg`
    /// for thresholds and verdict limits.
    pub fn detect(
        &mut self,
        frame: &DepthFrame<'_>,
        cfg: &DetectorConfig,
        roll: bool,
    ) -> DetectionResult {
        let mut r = DetectionResult::empty(Method::Forward);
        self.detect_into(frame, cfg, roll, &mut r);
        r
    }

    /// [`ForwardDetector::detect`] into `r`, reusing its mask buffer.
    pub fn detect_into(
        &mut self,
        frame: &DepthFrame<'_>,
        cfg: &DetectorConfig,
        roll: bool,
        r: &mut DetectionResult,
    ) {
        let (w, h) = (frame.width(), frame.height());
        let k = *frame.intrinsics();
        let mut mask = std::mem::take(&mut r.mask);
        *r = DetectionResult::empty(if roll {
            Method::Forward
        } else {
            Method::ForwardLevel
        });
        mask.clear();
        mask.resize(w * h, crate::mask::UNKNOWN);
        r.mask = mask;
        r.width = w;
        r.height = h;
        self.line = None;
        self.plane = None;

        // Search: the best line at every roll, the roll whose line scores best.
        let slopes = self.slope_range(k.fy);
        let sc = Scoring {
            threshold: cfg.threshold,
            max_mm: cfg.max_depth_mm,
            beyond_weight: self.forward.beyond_weight,
        };
        let max = if roll {
            self.forward.max_roll_deg.abs()
        } else {
            0.0
        };
        // The level roll (the middle of the list) is looked at first: the floor's score
        // there is a bound no winner falls below, which lets the line search give up
        // hopeless lines at every other roll. The rolls are then taken in order as before
        // (the first best one wins), so the result is the one of the plain search.
        let step = self.forward.roll_step_deg;
        let full = (
            Sampling::columns(self.forward.search_stride),
            self.forward.candidate_rows,
        );
        let res = self.speed.coarse.unwrap_or(full);
        let n = crate::roll::angles(-max, max, step).count();
        let seed_deg = crate::roll::angles(-max, max, step).nth(n / 2);
        let seed = seed_deg.and_then(|deg| {
            self.roll_best(
                frame,
                cfg,
                &sc,
                slopes,
                rolled(frame, deg),
                res,
                f64::NEG_INFINITY,
                None,
            )
        });
        let bound = seed
            .as_ref()
            .map_or(f64::NEG_INFINITY, |(s, _, _)| s - 1e-9 * (1.0 + s.abs()));
        let mut best: Option<(f64, InverseLine, RowMap)> = None;
        for (i, deg) in crate::roll::angles(-max, max, step).enumerate() {
            let found = if i == n / 2 {
                seed
            } else {
                let beat = best.as_ref().map_or(bound, |b| b.0.max(bound));
                self.roll_best(frame, cfg, &sc, slopes, rolled(frame, deg), res, beat, None)
            };
            keep_better(&mut best, found);
        }
        // A coarse search chose the roll only: its line and the half steps come from the
        // full resolution (a coarse line left only where the full one finds none).
        let mut contend = [true; 2];
        let (half_res, half_bound) = if self.speed.coarse.is_some() {
            if let Some((score, line, map)) = best {
                // A half step gets its full look only where its coarse score comes within
                // `half_margin` of the chosen roll's.
                let centre = map.theta().to_degrees();
                let bar = score - self.speed.half_margin * score.abs();
                for (j, deg) in [centre - 0.5 * step, centre + 0.5 * step]
                    .into_iter()
                    .enumerate()
                {
                    if roll && deg.abs() <= max {
                        let map = rolled(frame, deg);
                        contend[j] = self
                            .roll_best(frame, cfg, &sc, slopes, map, res, bar, None)
                            .is_some();
                    }
                }
                best = self
                    .roll_best(
                        frame,
                        cfg,
                        &sc,
                        slopes,
                        map,
                        full,
                        f64::NEG_INFINITY,
                        Some(line),
                    )
                    .or(Some((f64::NEG_INFINITY, line, map)));
            }
            (full, f64::NEG_INFINITY)
        } else {
            (res, bound)
        };
        // Halfway to the neighbours of the best roll (a second, finer look).
        if let Some(centre) = best.as_ref().map(|b| b.2.theta().to_degrees()) {
            for (j, deg) in [centre - 0.5 * step, centre + 0.5 * step]
                .into_iter()
                .enumerate()
            {
                if roll && deg.abs() <= max && contend[j] {
                    let beat = best.as_ref().map_or(half_bound, |b| b.0.max(half_bound));
                    let map = rolled(frame, deg);
                    let found = self.roll_best(frame, cfg, &sc, slopes, map, half_res, beat, None);
                    keep_better(&mut best, found);
                }
            }
        }

        // Refinement on the readings in the band; the roll becomes continuous.
        let found = best.map(|(_, line, map)| {
            let start = line.to_plane(&map, k.cx, k.cy);
            let refined = refine::refine(
                frame,
                start,
                &sc,
                roll,
                self.speed
                    .refine_stride
                    .unwrap_or(self.forward.search_stride),
                self.forward.refine_rounds,
            )
            .filter(|p| {
                let (theta, b) = p.angle_and_slope();
                slopes.contains(b)
                    && theta.to_degrees().abs()
                        <= self.forward.max_roll_deg.abs() + self.forward.roll_step_deg
            });
            match refined {
                Some(p) => {
                    let (l, m) = InverseLine::from_plane(&p, w, h, k.cx, k.cy);
                    (l, m, p)
                }
                None => (line, map, start),
            }
        });

        let map = found.as_ref().map_or(RowMap::identity(w, h), |f| f.1);
        r.roll_deg = map.theta().to_degrees();
        let rows = map.rows();
        // Sizes the stage's buffers for these rows.
        self.stage.envelope(frame, &map, cfg);
        let counts = match found {
            Some((line, _, plane)) => {
                self.line = Some(line);
                self.plane = Some(plane);
                r.plane = plane.camera_plane(k.fx, k.fy);
                // The thesis's confidence signal: RMS of the envelope about the curve, over
                // the rows whose envelope lies inside the band.
                self.profile.load(
                    frame,
                    &map,
                    cfg.max_depth_mm,
                    Sampling::columns(self.speed.rms_cols),
                );
                self.envelope(cfg);
                let mut se = 0.0;
                let mut n = 0usize;
                for i in 0..rows {
                    let e = self.filtered[i];
                    let c = line.depth(i as f64);
                    let in_range = c.is_finite() && c <= f64::from(cfg.max_depth_mm);
                    self.stage.expected[i] = if in_range { c } else { f64::NAN };
                    if in_range && (e - c).abs() < cfg.threshold.at(c) {
                        se += (e - c) * (e - c);
                        n += 1;
                    }
                }
                r.fit_rms_mm = Some(if n > 0 {
                    (se / n as f64).sqrt()
                } else {
                    f64::NAN
                });
                let f = self.stage.bias_factor(frame, &map, cfg);
                for e in self.stage.expected[..rows].iter_mut() {
                    *e *= f;
                }
                self.stage.bands(rows, cfg);
                Some(classify::classify(
                    frame,
                    &map,
                    &self.stage.lo,
                    &self.stage.hi,
                    cfg.max_depth_mm,
                    &mut r.mask,
                ))
            }
            None => None,
        };
        let classified = counts.is_some();
        let counts = counts.unwrap_or_else(|| Counts {
            valid: classify::all_unknown(frame, cfg.max_depth_mm, &mut r.mask),
            obstacle: 0,
        });
        r.set_fractions(&counts, w * h);
        if classified {
            let min = cfg.min_obstacle_m;
            self.components.label(frame, &r.mask, 0.5 * min * min);
            r.obstacles = self.components.count;
            r.largest_obstacle_m2 = self.components.largest_m2;
        }
        (r.verdict, r.reason) = r.judged(cfg, counts.valid, classified);
    }

    /// The best line in rows of `map` with its score (of the readings `res.0` takes) and
    /// rows, if one scores above `beat`; hypotheses through `res.1` envelope rows; `hint`, a
    /// line near the best one, speeds the search up.
    #[allow(clippy::too_many_arguments)]
    fn roll_best(
        &mut self,
        frame: &DepthFrame<'_>,
        cfg: &DetectorConfig,
        sc: &Scoring,
        slopes: SlopeRange,
        map: RowMap,
        res: (Sampling, usize),
        beat: f64,
        hint: Option<InverseLine>,
    ) -> Option<(f64, InverseLine, RowMap)> {
        let (sampling, candidates) = res;
        self.profile.load(frame, &map, cfg.max_depth_mm, sampling);
        self.envelope(cfg);
        self.search.exact = self.speed.exact_bands;
        // Slopes and lines per profile row of k map rows, whose centre is map row
        // k·h + (k − 1)/2.
        let k = sampling.rows_per_row();
        let per_row = SlopeRange {
            min: slopes.min * k,
            max: slopes.max * k,
        };
        let (env, profile) = (&self.filtered, &self.profile);
        match hint {
            Some(h) => self.search.best_with_hint(
                env,
                profile,
                sc,
                per_row,
                candidates,
                beat,
                &InverseLine {
                    a: h.a + h.b * 0.5 * (k - 1.0),
                    b: h.b * k,
                },
            ),
            None => self
                .search
                .best(env, profile, sc, per_row, candidates, beat),
        }
        .map(|(line, s)| {
            let b = line.b / k;
            let line = InverseLine {
                a: line.a - b * 0.5 * (k - 1.0),
                b,
            };
            (s, line, map)
        })
    }

    /// The median-filtered envelope of the loaded profile: per row the reading below which
    /// all but the farthest [`ForwardConfig::drop_fraction`] (at least two) lie.
    fn envelope(&mut self, cfg: &DetectorConfig) {
        let rows = self.profile.rows();
        self.env.resize(rows, 0);
        self.count.resize(rows, 0);
        self.filtered.resize(rows, f64::NAN);
        for i in 0..rows {
            let n = self.profile.count(i);
            self.count[i] = n;
            let drop = ((f64::from(n) * self.forward.drop_fraction) as u32).max(2);
            self.env[i] = self.profile.envelope(i, drop);
        }
        let max_count = self.count.iter().copied().max().unwrap_or(0);
        let min_count = (max_count / 50).max(2).min(max_count.max(1));
        crate::envelope::median_filter(
            &self.env,
            &self.count,
            min_count,
            cfg.median_window,
            &mut self.filtered[..rows],
        );
    }
}

/// The rows of `frame` at roll `deg` (degrees) about its principal point.
fn rolled(frame: &DepthFrame<'_>, deg: f64) -> RowMap {
    let k = frame.intrinsics();
    RowMap::new(
        deg.to_radians(),
        false,
        frame.width(),
        frame.height(),
        k.cx,
        k.cy,
    )
}

/// Replaces `best` by `found` when `found` scores higher (the first of equal scores stays).
fn keep_better(
    best: &mut Option<(f64, InverseLine, RowMap)>,
    found: Option<(f64, InverseLine, RowMap)>,
) {
    if let Some(f) = found {
        if best.as_ref().is_none_or(|b| f.0 > b.0) {
            *best = Some(f);
        }
    }
}

#[cfg(test)]
mod tests;
