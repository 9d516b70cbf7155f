//! `[[world.random]]`: tables of seeded clutter that the scenario seed resolves into concrete
//! obstacles, pits and sun patches before the run.
//!
//! Table `i` draws from its own stream ([`sim::rng::stream::WORLD_RANDOM`]` + i`), so adding
//! a table changes neither another table's draw nor any noise stream. Tables resolve in file
//! order; every object keeps `gap_m` from every obstacle and pit already in the world (the
//! fixed `[[world.obstacles]]`/`[[world.pits]]` and earlier tables' objects) and stays out of
//! every keep-clear zone drawn so far. Sun patches are light, not objects: they need only lie
//! inside their region.

use super::footprint::Footprint;
use glam::DVec2;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use sim::limits::{self, Range};
use sim::scene::{Material, Obstacle, Pit, Scene, Shape, SunPatch};

/// Placement tries per object before the table is declared impossible.
pub const ATTEMPTS_PER_OBJECT: u32 = 200;

/// At most this many objects per table.
pub const MAX_COUNT: u32 = 2_000;

/// One `[[world.random]]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomTable {
    /// Name prefix of the placed objects (`"desk"` gives `desk 1`, `desk 2`, …); default
    /// `random N` for table N (1-based).
    #[serde(default)]
    pub name: Option<String>,
    /// Relative weights of the kinds drawn; default one `box`.
    #[serde(default)]
    pub kinds: KindWeights,
    /// How many objects, `[min, max]`, drawn uniformly (both included).
    pub count: [u32; 2],
    /// Footprint extent range `[min, max]`, metres: a box's, pit's or sun patch's length along
    /// its own x, a cylinder's or cone's diameter.
    pub size_m: [f64; 2],
    /// Range of the extent along the object's own y (boxes, pits, sun patches); default
    /// `size_m`.
    #[serde(default)]
    pub size_y_m: Option<[f64; 2]>,
    /// Height range (box, cylinder length, cone height), or a pit's depth, metres.
    #[serde(default = "default_height")]
    pub height_m: [f64; 2],
    /// Yaw range about world z, degrees.
    #[serde(default = "default_yaw")]
    pub yaw_deg: [f64; 2],
    /// Relative weights of the surface materials; default all `diffuse`.
    #[serde(default)]
    pub materials: MaterialWeights,
    /// Irradiance range of sun patches, W/m².
    #[serde(default = "default_irradiance")]
    pub irradiance_w_m2: [f64; 2],
    /// Where the objects go: each footprint lies wholly inside.
    pub region: Region,
    /// Minimum distance between the footprints of any two objects (and pits), metres.
    #[serde(default)]
    pub gap_m: f64,
    /// Discs no object of this or a later table may reach into.
    #[serde(default)]
    pub keep_clear: Vec<Zone>,
    /// Keep a disc of this radius about the vehicle's start position clear, metres.
    #[serde(default)]
    pub keep_clear_start_m: Option<f64>,
    /// A landing disc guaranteed clear: its centre drawn (first, from this table's stream)
    /// inside `region`, kept clear by this and every later table.
    #[serde(default)]
    pub clear_disc: Option<ClearDisc>,
}

fn default_height() -> [f64; 2] {
    [0.1, 0.5]
}
fn default_yaw() -> [f64; 2] {
    [-180.0, 180.0]
}
fn default_irradiance() -> [f64; 2] {
    [600.0, 1000.0]
}

/// Weights of the kinds a table draws (each ≥ 0, not all 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KindWeights {
    /// A box.
    #[serde(default, rename = "box")]
    pub box_: f64,
    /// An upright cylinder.
    #[serde(default)]
    pub cylinder: f64,
    /// An upright cone.
    #[serde(default)]
    pub cone: f64,
    /// A pit (level ground only).
    #[serde(default)]
    pub pit: f64,
    /// A sun patch.
    #[serde(default)]
    pub sun_patch: f64,
}

impl Default for KindWeights {
    fn default() -> Self {
        KindWeights {
            box_: 1.0,
            cylinder: 0.0,
            cone: 0.0,
            pit: 0.0,
            sun_patch: 0.0,
        }
    }
}

/// Weights of the materials a table draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialWeights {
    /// Matte.
    #[serde(default)]
    pub diffuse: f64,
    /// Polished, reflective.
    #[serde(default)]
    pub specular: f64,
    /// Black, IR-absorbing.
    #[serde(default)]
    pub ir_absorbing: f64,
}

impl Default for MaterialWeights {
    fn default() -> Self {
        MaterialWeights {
            diffuse: 1.0,
            specular: 0.0,
            ir_absorbing: 0.0,
        }
    }
}

/// A placement region, tagged by `shape`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Region {
    /// An axis-aligned rectangle.
    Rectangle {
        /// Centre, world [x, y] metres.
        center_m: [f64; 2],
        /// Full extents [x, y], metres.
        size_m: [f64; 2],
    },
    /// A disc.
    Disc {
        /// Centre, world [x, y] metres.
        center_m: [f64; 2],
        /// Radius, metres.
        radius_m: f64,
    },
}

impl Region {
    /// Whether the disc of `radius` about `p` lies inside the region.
    fn holds(&self, p: DVec2, radius: f64) -> bool {
        match *self {
            Region::Rectangle { center_m, size_m } => {
                (p.x - center_m[0]).abs() + radius <= 0.5 * size_m[0]
                    && (p.y - center_m[1]).abs() + radius <= 0.5 * size_m[1]
            }
            Region::Disc { center_m, radius_m } => {
                p.distance(DVec2::from_array(center_m)) + radius <= radius_m
            }
        }
    }

    /// A uniform point of the region.
    fn draw(&self, rng: &mut impl RngExt) -> DVec2 {
        match *self {
            Region::Rectangle { center_m, size_m } => DVec2::new(
                center_m[0] + size_m[0] * (rng.random::<f64>() - 0.5),
                center_m[1] + size_m[1] * (rng.random::<f64>() - 0.5),
            ),
            Region::Disc { center_m, radius_m } => {
                let r = radius_m * rng.random::<f64>().sqrt();
                let a = std::f64::consts::TAU * rng.random::<f64>();
                DVec2::from_array(center_m) + r * DVec2::new(a.cos(), a.sin())
            }
        }
    }
}

/// A disc kept clear of objects.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Centre, world [x, y] metres.
    pub center_m: [f64; 2],
    /// Radius, metres.
    pub radius_m: f64,
}

/// A guaranteed landing disc: radius, and where its centre may fall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClearDisc {
    /// Radius, metres.
    pub radius_m: f64,
    /// Where its centre is drawn.
    pub region: Region,
}

/// What a table got wrong: the field below `world.random[i]` and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct TableError {
    /// Field relative to the table (`count`, `region.size_m`, …).
    pub field: String,
    /// What was expected.
    pub message: String,
}

fn bad(field: &str, message: impl Into<String>) -> TableError {
    TableError {
        field: field.to_string(),
        message: message.into(),
    }
}

fn check(field: &str, range: &Range, values: &[f64]) -> Result<(), TableError> {
    range.check_all(values).map_err(|m| bad(field, m))
}

fn check_pair(field: &str, range: &Range, [lo, hi]: [f64; 2]) -> Result<(), TableError> {
    check(field, range, &[lo, hi])?;
    if lo > hi {
        return Err(bad(
            field,
            format!("inverted range [{lo}, {hi}]: expected [min, max] with min ≤ max"),
        ));
    }
    Ok(())
}

fn check_weights(field: &str, weights: &[(&str, f64)]) -> Result<(), TableError> {
    for (name, w) in weights {
        if !w.is_finite() || *w < 0.0 {
            return Err(bad(
                &format!("{field}.{name}"),
                format!("expected a finite weight ≥ 0, got {w}"),
            ));
        }
    }
    if weights.iter().map(|(_, w)| w).sum::<f64>() <= 0.0 {
        return Err(bad(field, "expected at least one weight above 0"));
    }
    Ok(())
}

/// Weights this high or more are refused (their sum must stay finite).
const WEIGHT_MAX: f64 = 1e9;

impl Region {
    fn validate(&self, field: &str) -> Result<(), TableError> {
        match self {
            Region::Rectangle { center_m, size_m } => {
                check(&format!("{field}.center_m"), &limits::POSITION_M, center_m)?;
                check(&format!("{field}.size_m"), &limits::SIZE_M, size_m)
            }
            Region::Disc { center_m, radius_m } => {
                check(&format!("{field}.center_m"), &limits::POSITION_M, center_m)?;
                check(&format!("{field}.radius_m"), &limits::SIZE_M, &[*radius_m])
            }
        }
    }
}

impl RandomTable {
    /// Checks every field's meaning (ranges in order, sizes positive, numbers finite,
    /// weights usable); placement is checked by [`resolve`].
    pub fn validate(&self) -> Result<(), TableError> {
        let [lo, hi] = self.count;
        if lo > hi {
            return Err(bad(
                "count",
                format!("inverted range [{lo}, {hi}]: expected [min, max] with min ≤ max"),
            ));
        }
        if hi > MAX_COUNT {
            return Err(bad(
                "count",
                format!("expected at most {MAX_COUNT} objects"),
            ));
        }
        check_pair("size_m", &limits::SIZE_M, self.size_m)?;
        if let Some(y) = self.size_y_m {
            check_pair("size_y_m", &limits::SIZE_M, y)?;
        }
        check_pair("height_m", &limits::SIZE_M, self.height_m)?;
        check_pair("yaw_deg", &limits::ANGLE_DEG, self.yaw_deg)?;
        check_pair(
            "irradiance_w_m2",
            &limits::IRRADIANCE_W_M2,
            self.irradiance_w_m2,
        )?;
        let k = &self.kinds;
        check_weights(
            "kinds",
            &[
                ("box", k.box_),
                ("cylinder", k.cylinder),
                ("cone", k.cone),
                ("pit", k.pit),
                ("sun_patch", k.sun_patch),
            ],
        )?;
        let m = &self.materials;
        check_weights(
            "materials",
            &[
                ("diffuse", m.diffuse),
                ("specular", m.specular),
                ("ir_absorbing", m.ir_absorbing),
            ],
        )?;
        for (name, w) in [("kinds", k.box_ + k.cylinder + k.cone + k.pit + k.sun_patch)]
            .into_iter()
            .chain([("materials", m.diffuse + m.specular + m.ir_absorbing)])
        {
            if w >= WEIGHT_MAX {
                return Err(bad(
                    name,
                    format!("expected weights summing below {WEIGHT_MAX}"),
                ));
            }
        }
        self.region.validate("region")?;
        check("gap_m", &limits::DISTANCE_M, &[self.gap_m])?;
        for (i, z) in self.keep_clear.iter().enumerate() {
            check(
                &format!("keep_clear[{i}].center_m"),
                &limits::POSITION_M,
                &z.center_m,
            )?;
            check(
                &format!("keep_clear[{i}].radius_m"),
                &limits::SIZE_M,
                &[z.radius_m],
            )?;
        }
        if let Some(r) = self.keep_clear_start_m {
            check("keep_clear_start_m", &limits::SIZE_M, &[r])?;
        }
        if let Some(d) = &self.clear_disc {
            check("clear_disc.radius_m", &limits::SIZE_M, &[d.radius_m])?;
            d.region.validate("clear_disc.region")?;
        }
        Ok(())
    }
}

/// What the tables added to the world: the concrete objects, and the guaranteed discs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Placed {
    /// Obstacles, in draw order.
    pub obstacles: Vec<Obstacle>,
    /// Pits.
    pub pits: Vec<Pit>,
    /// Sun patches.
    pub sun_patches: Vec<SunPatch>,
    /// The guaranteed landing discs (`clear_disc`), for reports.
    pub clear_discs: Vec<Zone>,
}

/// The kind drawn for one object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Box,
    Cylinder,
    Cone,
    Pit,
    SunPatch,
}

fn pick<T: Copy>(rng: &mut impl RngExt, options: &[(T, f64)]) -> T {
    let total: f64 = options.iter().map(|(_, w)| w).sum();
    let mut x = rng.random::<f64>() * total;
    for (t, w) in options {
        if x < *w {
            return *t;
        }
        x -= w;
    }
    // Rounding left x at the top: the last option with a weight.
    options
        .iter()
        .rev()
        .find(|(_, w)| *w > 0.0)
        .map_or(options[0].0, |(t, _)| *t)
}

fn uniform(rng: &mut impl RngExt, [lo, hi]: [f64; 2]) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Resolves `tables` against `scene` (the fixed world) with `seed`: returns what they place.
/// `start_xy` is the vehicle's start position. Fails, naming the table index and field, when
/// an object cannot be placed in [`ATTEMPTS_PER_OBJECT`] tries (a count that cannot fit the
/// region with the gap) — never loops without bound. Tables must have passed
/// [`RandomTable::validate`].
pub fn resolve(
    tables: &[RandomTable],
    scene: &Scene,
    start_xy: [f64; 2],
    seed: u64,
) -> Result<Placed, (usize, TableError)> {
    let mut placed = Placed::default();
    let mut footprints = Footprint::of_scene(scene);
    let mut zones: Vec<(DVec2, f64)> = Vec::new();
    let mut next_name = vec![0usize; tables.len()];
    for (ti, table) in tables.iter().enumerate() {
        let mut rng = sim::rng::stream_rng(seed, sim::rng::stream::WORLD_RANDOM + ti as u64);
        let prefix = table
            .name
            .clone()
            .unwrap_or_else(|| format!("random {}", ti + 1));
        for z in &table.keep_clear {
            zones.push((DVec2::from_array(z.center_m), z.radius_m));
        }
        if let Some(r) = table.keep_clear_start_m {
            zones.push((DVec2::from_array(start_xy), r));
        }
        if let Some(d) = &table.clear_disc {
            let mut found = None;
            for _ in 0..ATTEMPTS_PER_OBJECT {
                let c = d.region.draw(&mut rng);
                if footprints
                    .iter()
                    .all(|f| f.distance_to_point(c) >= d.radius_m)
                {
                    found = Some(c);
                    break;
                }
            }
            let c = found.ok_or_else(|| {
                (
                    ti,
                    bad(
                        "clear_disc",
                        format!(
                            "no centre in the region is {} m clear of the world's objects \
                             after {ATTEMPTS_PER_OBJECT} tries",
                            d.radius_m
                        ),
                    ),
                )
            })?;
            zones.push((c, d.radius_m));
            placed.clear_discs.push(Zone {
                center_m: c.to_array(),
                radius_m: d.radius_m,
            });
        }
        let [lo, hi] = table.count;
        let count = rng.random_range(lo..=hi);
        let k = &table.kinds;
        let kinds = [
            (Kind::Box, k.box_),
            (Kind::Cylinder, k.cylinder),
            (Kind::Cone, k.cone),
            (Kind::Pit, k.pit),
            (Kind::SunPatch, k.sun_patch),
        ];
        let m = &table.materials;
        let materials = [
            (Material::Diffuse, m.diffuse),
            (Material::Specular, m.specular),
            (Material::IrAbsorbing, m.ir_absorbing),
        ];
        for n in 0..count {
            let mut done = false;
            for _ in 0..ATTEMPTS_PER_OBJECT {
                let kind = pick(&mut rng, &kinds);
                let material = pick(&mut rng, &materials);
                let a = uniform(&mut rng, table.size_m);
                let b = uniform(&mut rng, table.size_y_m.unwrap_or(table.size_m));
                let h = uniform(&mut rng, table.height_m);
                let yaw = uniform(&mut rng, table.yaw_deg);
                let irradiance = uniform(&mut rng, table.irradiance_w_m2);
                let c = table.region.draw(&mut rng);
                let fp = match kind {
                    Kind::Cylinder | Kind::Cone => Footprint::Disc {
                        center: c,
                        radius: 0.5 * a,
                    },
                    _ => Footprint::rectangle(c, DVec2::new(a, b), yaw),
                };
                let inside = fp
                    .points()
                    .iter()
                    .all(|p| table.region.holds(*p, fp.radius()));
                if !inside {
                    continue;
                }
                if kind != Kind::SunPatch {
                    let apart = footprints.iter().all(|f| f.distance(&fp) >= table.gap_m);
                    let clear = zones
                        .iter()
                        .all(|(zc, zr)| fp.distance_to_point(*zc) >= *zr);
                    if !apart || !clear {
                        continue;
                    }
                }
                next_name[ti] += 1;
                let name = Some(format!("{prefix} {}", next_name[ti]));
                let ground = scene.ground.height_at(c.x, c.y);
                let rpy_deg = [0.0, 0.0, yaw];
                let center_m = [c.x, c.y, ground + 0.5 * h];
                match kind {
                    Kind::Box => placed.obstacles.push(Obstacle {
                        name,
                        material,
                        shape: Shape::Box {
                            center_m,
                            size_m: [a, b, h],
                            rpy_deg,
                        },
                    }),
                    Kind::Cylinder => placed.obstacles.push(Obstacle {
                        name,
                        material,
                        shape: Shape::Cylinder {
                            center_m,
                            radius_m: 0.5 * a,
                            length_m: h,
                            rpy_deg,
                        },
                    }),
                    Kind::Cone => placed.obstacles.push(Obstacle {
                        name,
                        material,
                        shape: Shape::Cone {
                            center_m,
                            radius_m: 0.5 * a,
                            height_m: h,
                            rpy_deg,
                        },
                    }),
                    Kind::Pit => placed.pits.push(Pit {
                        name,
                        center_m: c.to_array(),
                        size_m: [a, b],
                        depth_m: h,
                        yaw_deg: yaw,
                    }),
                    Kind::SunPatch => placed.sun_patches.push(SunPatch {
                        center_m: c.to_array(),
                        size_m: [a, b],
                        irradiance_w_m2: irradiance,
                        yaw_deg: yaw,
                    }),
                }
                if kind != Kind::SunPatch {
                    footprints.push(fp);
                }
                done = true;
                break;
            }
            if !done {
                return Err((
                    ti,
                    bad(
                        "count",
                        format!(
                            "placed {n} of {count} objects: object {} found no place in the \
                             region {} m from the others and outside the keep-clear zones \
                             after {ATTEMPTS_PER_OBJECT} tries; lower the count, the sizes or \
                             gap_m, or enlarge the region",
                            n + 1,
                            table.gap_m
                        ),
                    ),
                ));
            }
        }
    }
    Ok(placed)
}
