//! The landing-outcome sweep: fly every companion scenario × seed at each value of one
//! parameter and count what a user picking the value cares about.
//!
//! Per value: the **success rate** (runs whose scenario checks all pass — the scenario's
//! own definition of success, so a scene that expects a refusal succeeds by refusing), the
//! **unsafe-touchdown rate** (the touchdown is not on the scene's terrain, or closer to
//! one than the clearance: `--clearance`, else the scenario's
//! `expect.min_obstacle_clearance_m`, else [`DEFAULT_CLEARANCE_M`]; a crash counts as
//! unsafe too), **refusals** (the
//! companion found no safe zone in its budget and took its fallback) and the **mean time to
//! land** (touchdown time over the runs that landed). Runs go through
//! [`crate::suite::run_loaded`] exactly as `landsim suite` runs them, with the parameter
//! applied to the loaded scenario.

use super::range::{parse_range, RangeError};
use crate::format::Scenario;
use crate::report::RunResult;
use crate::suite;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Clearance below which a touchdown counts as unsafe when neither `--clearance` nor the
/// scenario says, metres: 5 cm between the vehicle's shape (propeller tips, arms, body) and
/// the nearest obstacle, the clearance the library's landings are held to.
pub const DEFAULT_CLEARANCE_M: f64 = 0.05;

/// The text of the companion's fallback decision (`companion → …: no safe landing zone
/// found within …`), which marks a refusal in a run's events.
pub const REFUSAL_MARKER: &str = "no safe landing zone found";

/// Short names kept from the first landing sweep, and the scenario keys they stand for.
pub const ALIASES: [(&str, &str); 1] = [("detector.threshold_mm", "companion.threshold_mm")];

/// Most parameters one sweep may vary (a grid of two).
pub const MAX_PARAMS: usize = 2;

/// A scenario key the sweep sets: a dotted path into the scenario's TOML
/// (`vehicle.params.LAND_SPEED`, `world.wind.mean_enu_mps.0` — a number is an array index).
/// The value is set in the file's value tree before it is deserialised, and the edited file
/// goes through the normal loader, so every range check applies and any numeric key works.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Param {
    /// As the user wrote it (an alias stays an alias: it names the runs' folders).
    pub name: String,
    /// The key in the scenario file.
    pub key: String,
}

impl Param {
    /// The parameter's name, as given.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A parameter from a dotted key, resolving [`ALIASES`].
    pub fn parse(name: &str) -> Result<Self, LandingError> {
        let name = name.trim();
        let ok = !name.is_empty()
            && name.split('.').all(|seg| {
                !seg.is_empty()
                    && seg
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            });
        if !ok {
            return Err(LandingError::Syntax(name.to_string()));
        }
        let key = ALIASES
            .iter()
            .find(|(a, _)| *a == name)
            .map_or(name, |(_, k)| k);
        Ok(Param {
            name: name.to_string(),
            key: key.to_string(),
        })
    }

    /// Sets the key to `value` in `tree` (a scenario file's value tree), creating missing
    /// tables on the way; an array element must exist. The number is written as an integer
    /// when the file has an integer there, or (`integer`) when the key is absent and the
    /// value is whole.
    fn set(&self, tree: &mut toml::Value, value: f64, integer: bool) -> Result<(), String> {
        let segs: Vec<&str> = self.key.split('.').collect();
        let Some((last, parents)) = segs.split_last() else {
            return Err("empty key".into());
        };
        let whole = value.fract() == 0.0 && value.abs() < 9.0e15;
        let key = &self.key;
        let number = |existing: Option<&toml::Value>| -> Result<toml::Value, String> {
            match existing {
                Some(toml::Value::Integer(_)) if whole => Ok(toml::Value::Integer(value as i64)),
                Some(toml::Value::Integer(_)) => {
                    Err(format!("{key}: the file has an integer there, got {value}"))
                }
                Some(toml::Value::Float(_)) => Ok(toml::Value::Float(value)),
                Some(other) => Err(format!(
                    "{key}: not a number in the file (a {})",
                    other.type_str()
                )),
                None if integer && whole => Ok(toml::Value::Integer(value as i64)),
                None => Ok(toml::Value::Float(value)),
            }
        };
        let mut node = tree;
        for (i, seg) in parents.iter().enumerate() {
            let here = segs[..=i].join(".");
            node = match node {
                toml::Value::Table(t) => t
                    .entry(seg.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new())),
                toml::Value::Array(a) => {
                    let len = a.len();
                    let idx: usize = seg
                        .parse()
                        .map_err(|_| format!("{here}: `{seg}` is not an index of the array"))?;
                    a.get_mut(idx)
                        .ok_or_else(|| format!("{here}: index {idx} of an array of {len}"))?
                }
                other => return Err(format!("{here}: not a table (a {})", other.type_str())),
            };
        }
        match node {
            toml::Value::Table(t) => {
                let v = number(t.get(*last))?;
                t.insert((*last).to_string(), v);
                Ok(())
            }
            toml::Value::Array(a) => {
                let len = a.len();
                let idx: usize = last
                    .parse()
                    .map_err(|_| format!("{key}: `{last}` is not an array index"))?;
                let slot = a.get_mut(idx).ok_or_else(|| {
                    format!(
                        "{key}: index {idx} of an array of {len} (an element can only be swept where the file gives the array)"
                    )
                })?;
                *slot = number(Some(slot))?;
                Ok(())
            }
            other => Err(format!(
                "{key}: its parent is not a table (a {})",
                other.type_str()
            )),
        }
    }
}

/// A scenario file ready to be edited: its loaded form and its value tree.
#[derive(Debug, Clone)]
pub struct SweepScenario {
    /// As loaded, unedited.
    pub scenario: Scenario,
    /// The file's TOML value tree.
    pub tree: toml::Value,
}

/// Every dotted path to a number in `v` (array elements by index).
fn numeric_keys(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push(prefix.to_string()),
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| numeric_keys(&join(k), v, out)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| numeric_keys(&join(&i.to_string()), v, out)),
        _ => {}
    }
}

/// The names serde lists in an unknown-field error (``expected one of `a`, `b` ``).
fn expected_fields(message: &str) -> Vec<String> {
    let Some((_, list)) = message.split_once("expected") else {
        return Vec::new();
    };
    list.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, s)| s.to_string())
        .collect()
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The (up to 5) keys nearest to `key` among `candidates`, nearest first.
pub fn close_matches(key: &str, candidates: &[String]) -> Vec<String> {
    let mut c: Vec<(usize, &String)> = candidates
        .iter()
        .map(|k| (levenshtein(key, k), k))
        .collect();
    c.sort();
    c.dedup_by(|a, b| a.1 == b.1);
    c.into_iter().take(5).map(|(_, k)| k.clone()).collect()
}

impl SweepScenario {
    /// Reads a scenario file for sweeping: loaded as usual, and its value tree kept.
    pub fn load(path: &Path) -> Result<Self, LandingError> {
        let scenario = crate::format::load(path)?;
        let source =
            landsim_files::read_text_limited(path, crate::format::load::SCENARIO_FILE_LIMIT)
                .map_err(|e| LandingError::Folder {
                    path: path.to_path_buf(),
                    message: e.reason(),
                })?;
        let tree: toml::Value = toml::from_str::<toml::Table>(&source)
            .map(toml::Value::Table)
            .map_err(|e| LandingError::Folder {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        Ok(SweepScenario { scenario, tree })
    }

    /// The scenario with `assignments` applied to its value tree, through the loader.
    pub fn with(&self, assignments: &[(&Param, f64)]) -> Result<Scenario, LandingError> {
        let path = &self.scenario.path;
        let attempt = |integer: bool| -> Result<Scenario, LandingError> {
            let mut tree = self.tree.clone();
            for (p, v) in assignments {
                p.set(&mut tree, *v, integer)
                    .map_err(|message| LandingError::Value {
                        scenario: path.display().to_string(),
                        message,
                    })?;
            }
            let text = toml::to_string(&tree).map_err(|e| LandingError::Value {
                scenario: path.display().to_string(),
                message: e.to_string(),
            })?;
            crate::format::parse(path, &text).map_err(LandingError::from)
        };
        // A key absent from the file: a whole value is tried as an integer (counts, frames),
        // then as a float.
        attempt(true).or_else(|first| attempt(false).map_err(|_| first))
    }

    /// Checks that every parameter is a key this scenario takes, at the first value of its
    /// range: an unknown key is [`LandingError::UnknownKey`] with the nearest keys of `all`
    /// and of the schema.
    pub fn check_keys(
        &self,
        params: &[(Param, Vec<f64>)],
        all: &[SweepScenario],
    ) -> Result<(), LandingError> {
        for (p, values) in params {
            let v = values.first().copied().unwrap_or(0.0);
            let Err(e) = self.with(&[(p, v)]) else {
                continue;
            };
            let LandingError::Scenario(se) = &e else {
                return Err(e);
            };
            if !se.message.contains("unknown field") {
                return Err(e);
            }
            let mut candidates: Vec<String> =
                ALIASES.iter().map(|(a, _)| (*a).to_string()).collect();
            for s in all {
                numeric_keys("", &s.tree, &mut candidates);
            }
            // The schema's fields of the table the unknown key is in.
            let segs: Vec<&str> = p.key.split('.').collect();
            let at = se
                .field
                .as_deref()
                .and_then(|f| segs.iter().position(|s| *s == f))
                .unwrap_or(0);
            let parent = segs[..at].join(".");
            candidates.extend(expected_fields(&se.message).into_iter().map(|f| {
                if parent.is_empty() {
                    f
                } else {
                    format!("{parent}.{f}")
                }
            }));
            return Err(LandingError::UnknownKey {
                name: p.name.clone(),
                matches: close_matches(&p.key, &candidates),
            });
        }
        Ok(())
    }
}

/// A gate on the sweep's outcome: `success>=0.95`, `unsafe==0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Requirement {
    /// As written.
    pub text: String,
    /// The metric: one of [`METRICS`].
    pub metric: String,
    /// The comparison: `>=`, `<=`, `==`, `>`, `<`.
    pub op: String,
    /// The number compared with.
    pub bound: f64,
}

/// The metrics a `--require` can name, per swept point: the success, unsafe-touchdown and
/// refusal rates (fractions 0–1), the crash count and the mean time to land (s).
pub const METRICS: [&str; 5] = ["success", "unsafe", "refusal", "crashes", "time_to_land"];

impl Requirement {
    /// Parses `METRIC OP NUMBER`.
    pub fn parse(text: &str) -> Result<Self, LandingError> {
        let bad = |why: String| LandingError::Require {
            text: text.to_string(),
            message: why,
        };
        let t = text.trim();
        let at = t.find(['>', '<', '=']).ok_or_else(|| {
            bad("expected METRIC OP NUMBER with OP one of >=, <=, ==, >, <".into())
        })?;
        let (metric, rest) = t.split_at(at);
        let op: String = rest
            .chars()
            .take_while(|c| matches!(c, '>' | '<' | '='))
            .collect();
        if !["<=", ">=", "==", "<", ">"].contains(&op.as_str()) {
            return Err(bad(format!(
                "`{op}`: the comparison must be one of >=, <=, ==, >, <"
            )));
        }
        let metric = metric.trim().to_string();
        if !METRICS.contains(&metric.as_str()) {
            return Err(bad(format!(
                "unknown metric `{metric}` (known: {})",
                METRICS.join(", ")
            )));
        }
        let bound: f64 = rest[op.len()..]
            .trim()
            .parse()
            .ok()
            .filter(|b: &f64| b.is_finite())
            .ok_or_else(|| bad("expected a finite number after the comparison".into()))?;
        Ok(Requirement {
            text: t.to_string(),
            metric,
            op,
            bound,
        })
    }

    /// Whether the point `v` meets it (a missing mean time to land never does).
    pub fn holds(&self, v: &ValueSummary) -> bool {
        let x = match self.metric.as_str() {
            "success" => Some(v.success_rate),
            "unsafe" => Some(v.unsafe_rate),
            "refusal" => Some(v.refusal_rate),
            "crashes" => Some(v.crashes as f64),
            _ => v.mean_time_to_land_s,
        };
        let Some(x) = x else { return false };
        match self.op.as_str() {
            ">=" => x >= self.bound,
            "<=" => x <= self.bound,
            ">" => x > self.bound,
            "<" => x < self.bound,
            _ => (x - self.bound).abs() <= 1e-12,
        }
    }
}

/// The 95 % Wilson score interval of `k` successes in `n` trials ([0, 1] when n = 0).
pub fn wilson95(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Why a landing sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LandingError {
    /// Not `KEY=FROM:TO:STEP`.
    #[error("--param `{0}`: expected KEY=FROM:TO:STEP with KEY a dotted scenario key, e.g. companion.consistent_frames=2:6:1")]
    Syntax(String),
    /// A key no scenario takes.
    #[error("--param: unknown scenario key `{name}`; close matches: {}", matches.join(", "))]
    UnknownKey {
        /// The key given.
        name: String,
        /// The nearest known keys.
        matches: Vec<String>,
    },
    /// More than [`MAX_PARAMS`] parameters, one given twice, or too large a grid.
    #[error("--param: {0}")]
    Params(String),
    /// A `--require` that does not parse.
    #[error("--require `{text}`: {message}")]
    Require {
        /// As written.
        text: String,
        /// Why.
        message: String,
    },
    /// A bad range.
    #[error("--param {name}: {source}")]
    Range {
        /// The parameter.
        name: String,
        /// Why.
        source: RangeError,
    },
    /// A value the scenario cannot take.
    #[error("{scenario}: {message}")]
    Value {
        /// The scenario.
        scenario: String,
        /// Why.
        message: String,
    },
    /// `--seeds 0` or a bad clearance.
    #[error("{0}")]
    Options(String),
    /// A scenario that does not load.
    #[error(transparent)]
    Scenario(#[from] crate::format::ScenarioError),
    /// The folder could not be read or holds no companion scenario.
    #[error("{}: {message}", path.display())]
    Folder {
        /// The folder or file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// Parses `KEY=FROM:TO:STEP` (the key is checked against the scenarios later, by
/// [`SweepScenario::check_keys`]).
///
/// ```
/// use scenarios::sweep::landing::parse_param;
/// let (p, v) = parse_param("detector.threshold_mm=20:40:10").unwrap();
/// assert_eq!(p.key, "companion.threshold_mm");
/// assert_eq!(v, vec![20.0, 30.0, 40.0]);
/// assert!(parse_param("detector..gain=1:2:1").is_err());
/// ```
pub fn parse_param(text: &str) -> Result<(Param, Vec<f64>), LandingError> {
    let (name, range) = text
        .split_once('=')
        .ok_or_else(|| LandingError::Syntax(text.to_string()))?;
    let name = name.trim();
    let param = Param::parse(name)?;
    let values = parse_range(range).map_err(|source| LandingError::Range {
        name: name.to_string(),
        source,
    })?;
    Ok((param, values))
}

/// How the runs are carried out.
#[derive(Debug, Clone, Copy)]
pub struct LandingOptions {
    /// Seeds per scenario (the scenario's seed, +1, …).
    pub seeds: u64,
    /// Depth renderer.
    pub renderer: sim::kinect::RendererChoice,
    /// Clearance below which a touchdown is unsafe, metres (overrides the scenarios').
    pub clearance_m: Option<f64>,
}

/// One run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: Option<u64>,
    /// Outcome (`landed`, `crashed`, `timeout`, …, `error`).
    pub outcome: String,
    /// Every scenario check passed.
    pub passed: bool,
    /// The companion took its fallback.
    pub refused: bool,
    /// The touchdown was on or too close to an obstacle, or the run crashed.
    pub unsafe_touchdown: bool,
    /// Touchdown point [x, y, z], metres.
    pub touchdown_m: Option<[f64; 3]>,
    /// Clearance at touchdown, metres.
    pub clearance_m: Option<f64>,
    /// The clearance limit applied, metres.
    pub clearance_limit_m: f64,
    /// Touchdown time, seconds.
    pub time_to_land_s: Option<f64>,
    /// Failed checks or the error, when not passed.
    pub failure: Option<String>,
}

/// Everything at one point of the sweep (one value, or one pair of values of a grid).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValueSummary {
    /// The value of the first parameter.
    pub value: f64,
    /// The value of every parameter, in `--param` order.
    pub point: Vec<f64>,
    /// Runs.
    pub runs: usize,
    /// Runs that passed every check.
    pub passed: usize,
    /// passed / runs.
    pub success_rate: f64,
    /// The 95 % Wilson score interval of the success rate over the runs (scenarios × seeds).
    pub success_ci95: [f64; 2],
    /// Unsafe touchdowns.
    pub unsafe_touchdowns: usize,
    /// unsafe_touchdowns / runs.
    pub unsafe_rate: f64,
    /// Refusals.
    pub refusals: usize,
    /// refusals / runs.
    pub refusal_rate: f64,
    /// Crashes.
    pub crashes: usize,
    /// Runs that ended `landed`.
    pub landed: usize,
    /// Mean touchdown time of the landed runs, seconds.
    pub mean_time_to_land_s: Option<f64>,
    /// Every run, scenarios outer, seeds inner.
    pub detail: Vec<RunRow>,
}

/// The whole landing sweep: what `landing.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LandingSweep {
    /// The parameters swept, joined with ` × `.
    pub param: String,
    /// The parameters swept (one, or two for a grid), as given.
    pub params: Vec<String>,
    /// Scenarios flown (with a `[companion]`), by name.
    pub scenarios: Vec<String>,
    /// Scenario files skipped (no `[companion]`: the parameter does not apply).
    pub skipped: Vec<String>,
    /// Seeds per scenario.
    pub seeds: u64,
    /// The clearance rule, in words.
    pub clearance_rule: String,
    /// One summary per point: values ascending, the last parameter varying fastest.
    pub values: Vec<ValueSummary>,
    /// The `--require` gates.
    pub requirements: Vec<Requirement>,
    /// Each gate that failed, with the points where it failed; empty when all hold.
    pub gate_failures: Vec<String>,
}

impl LandingSweep {
    /// Holds each gate at every point: the failed gates in words (`success>=0.95 fails at
    /// companion.consistent_frames=2 (0.80)`).
    pub fn check_gates(&mut self, requirements: &[Requirement]) {
        self.requirements = requirements.to_vec();
        self.gate_failures = requirements
            .iter()
            .filter_map(|r| {
                let at: Vec<String> = self
                    .values
                    .iter()
                    .filter(|v| !r.holds(v))
                    .map(|v| point_name(&self.params, &v.point))
                    .collect();
                (!at.is_empty()).then(|| format!("{} fails at {}", r.text, at.join("; ")))
            })
            .collect();
    }
}

/// `KEY=V` or `KEY1=V1,KEY2=V2`.
pub fn point_name(params: &[String], point: &[f64]) -> String {
    params
        .iter()
        .zip(point)
        .map(|(p, v)| format!("{p}={v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The companion scenarios of a file or folder, and the files skipped for having none.
pub fn companion_scenarios(path: &Path) -> Result<(Vec<SweepScenario>, Vec<String>), LandingError> {
    let files = if path.is_dir() {
        suite::discover(path).map_err(|e| LandingError::Folder {
            path: path.to_path_buf(),
            message: format!("cannot read the folder: {e}"),
        })?
    } else {
        vec![path.to_path_buf()]
    };
    let (mut keep, mut skipped) = (Vec::new(), Vec::new());
    for f in files {
        let s = SweepScenario::load(&f)?;
        if s.scenario.file.companion.is_some() {
            keep.push(s);
        } else {
            skipped.push(s.scenario.name);
        }
    }
    if keep.is_empty() {
        return Err(LandingError::Folder {
            path: path.to_path_buf(),
            message: "no scenario with a [companion] (the landing sweep needs one)".into(),
        });
    }
    Ok((keep, skipped))
}

fn row(entry: &suite::Entry, result: Option<&RunResult>, limit: f64) -> RunRow {
    let touchdown = result.and_then(|r| r.touchdown.as_ref());
    let refused = result.is_some_and(|r| r.events.iter().any(|e| e.text.contains(REFUSAL_MARKER)));
    // A crash (a rotor striking an obstacle on the way down, a tip-over) is the unsafe
    // outcome even when no gear touchdown was recorded.
    let unsafe_touchdown = entry.outcome == "crashed"
        || touchdown.is_some_and(|t| !t.on_terrain || t.clearance_m.is_some_and(|c| c < limit));
    let landed = entry.outcome == "landed";
    RunRow {
        scenario: entry.scenario.clone(),
        seed: entry.seed,
        outcome: entry.outcome.clone(),
        passed: entry.passed,
        refused,
        unsafe_touchdown,
        touchdown_m: entry.touchdown_m,
        clearance_m: entry.clearance_m,
        clearance_limit_m: limit,
        time_to_land_s: if landed {
            touchdown.map(|t| t.time_s)
        } else {
            None
        },
        failure: entry.failure.clone(),
    }
}

fn summary(point: Vec<f64>, detail: Vec<RunRow>) -> ValueSummary {
    let runs = detail.len();
    let frac = |k: usize| {
        if runs > 0 {
            k as f64 / runs as f64
        } else {
            0.0
        }
    };
    let passed = detail.iter().filter(|r| r.passed).count();
    let unsafe_touchdowns = detail.iter().filter(|r| r.unsafe_touchdown).count();
    let refusals = detail.iter().filter(|r| r.refused).count();
    let times: Vec<f64> = detail.iter().filter_map(|r| r.time_to_land_s).collect();
    ValueSummary {
        value: point.first().copied().unwrap_or(f64::NAN),
        point,
        runs,
        passed,
        success_rate: frac(passed),
        success_ci95: wilson95(passed, runs),
        unsafe_touchdowns,
        unsafe_rate: frac(unsafe_touchdowns),
        refusals,
        refusal_rate: frac(refusals),
        crashes: detail.iter().filter(|r| r.outcome == "crashed").count(),
        landed: detail.iter().filter(|r| r.outcome == "landed").count(),
        mean_time_to_land_s: (!times.is_empty())
            .then(|| times.iter().sum::<f64>() / times.len() as f64),
        detail,
    }
}

/// The folder the runs at `point` write their artifacts into: `runs/KEY=V[,KEY2=V2]`.
pub fn runs_dir(out: &Path, params: &[String], point: &[f64]) -> PathBuf {
    out.join("runs").join(point_name(params, point))
}

/// Most points one sweep may have (the product of the ranges of a grid).
pub const MAX_POINTS: usize = 1000;

/// Every point of the grid of `params`' values, the last parameter varying fastest.
fn grid(params: &[(Param, Vec<f64>)]) -> Vec<Vec<f64>> {
    let mut points = vec![Vec::new()];
    for (_, values) in params {
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(*v);
                    q
                })
            })
            .collect();
    }
    points
}

/// Flies every scenario × seed at every point of the grid of `params` (one parameter, or two)
/// in parallel on the current rayon pool (results in a fixed order) and writes each run's
/// artifacts under [`runs_dir`]; `progress` is called after each run. Every key is checked
/// and every value applied through the loader before anything flies.
pub fn landing_sweep(
    scenarios: &[SweepScenario],
    skipped: &[String],
    params: &[(Param, Vec<f64>)],
    options: &LandingOptions,
    out: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<LandingSweep, LandingError> {
    if !(1..=suite::MAX_SEEDS).contains(&options.seeds) {
        return Err(LandingError::Options(format!(
            "--seeds {}: expected 1..={}",
            options.seeds,
            suite::MAX_SEEDS
        )));
    }
    if let Some(c) = options.clearance_m {
        if !(c.is_finite() && c >= 0.0) {
            return Err(LandingError::Options(format!(
                "--clearance {c}: expected a distance >= 0 metres"
            )));
        }
    }
    if params.is_empty() || params.len() > MAX_PARAMS {
        return Err(LandingError::Params(format!(
            "give one --param, or two for a grid (got {})",
            params.len()
        )));
    }
    if params.len() == 2 && params[0].0.key == params[1].0.key {
        return Err(LandingError::Params(format!(
            "{} given twice",
            params[0].0.name
        )));
    }
    let points = grid(params);
    if points.len() > MAX_POINTS {
        return Err(LandingError::Params(format!(
            "{} points; at most {MAX_POINTS}",
            points.len()
        )));
    }
    for s in scenarios {
        s.check_keys(params, scenarios)?;
    }
    let names: Vec<String> = params.iter().map(|(p, _)| p.name.clone()).collect();
    // Apply every point up front so a value a scenario refuses stops the sweep before
    // anything flies.
    let mut prepared: Vec<Vec<Scenario>> = Vec::with_capacity(points.len());
    for point in &points {
        let assignments: Vec<(&Param, f64)> = params
            .iter()
            .map(|(p, _)| p)
            .zip(point.iter().copied())
            .collect();
        let edited = scenarios
            .iter()
            .map(|s| s.with(&assignments))
            .collect::<Result<Vec<_>, _>>()?;
        prepared.push(edited);
    }
    let jobs: Vec<(usize, usize, u64)> = (0..points.len())
        .flat_map(|pi| {
            (0..scenarios.len()).flat_map(move |si| (0..options.seeds).map(move |k| (pi, si, k)))
        })
        .collect();
    let rows: Vec<RunRow> = jobs
        .par_iter()
        .map(|&(pi, si, k)| {
            let s = &prepared[pi][si];
            let dir = runs_dir(out, &names, &points[pi]);
            let (entry, result) = suite::run_loaded(s, k, &dir, options.renderer, false);
            let limit = options
                .clearance_m
                .or(s.file.expect.min_obstacle_clearance_m)
                .unwrap_or(DEFAULT_CLEARANCE_M);
            progress();
            row(&entry, result.as_ref(), limit)
        })
        .collect();
    let per_point = scenarios.len() * options.seeds as usize;
    let mut it = rows.into_iter();
    let summaries = points
        .iter()
        .map(|p| summary(p.clone(), it.by_ref().take(per_point).collect()))
        .collect();
    let clearance_rule = match options.clearance_m {
        Some(c) => format!("unsafe: touchdown on an obstacle or drop-off, or within {c} m of one"),
        None => format!(
            "unsafe: touchdown on an obstacle or drop-off, or closer to one than the scenario's \
             expect.min_obstacle_clearance_m (else {DEFAULT_CLEARANCE_M} m)"
        ),
    };
    Ok(LandingSweep {
        param: names.join(" × "),
        params: names,
        scenarios: scenarios.iter().map(|s| s.scenario.name.clone()).collect(),
        skipped: skipped.to_vec(),
        seeds: options.seeds,
        clearance_rule,
        values: summaries,
        requirements: Vec::new(),
        gate_failures: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_syntax_errors() {
        assert!(matches!(
            parse_param("detector.threshold_mm=50:20:10"),
            Err(LandingError::Range { .. })
        ));
        assert!(matches!(
            parse_param("detector.threshold_mm"),
            Err(LandingError::Syntax(_))
        ));
        assert!(matches!(
            parse_param("a..b=1:2:1"),
            Err(LandingError::Syntax(_))
        ));
    }

    proptest::proptest! {
        #[test]
        fn any_param_text_parses_or_gives_an_error(text in "[a-z._=0-9:-]{0,40}") {
            if let Ok((p, v)) = parse_param(&text) {
                proptest::prop_assert!(!p.key.is_empty());
                proptest::prop_assert!(!v.is_empty());
            }
        }

        #[test]
        fn any_require_text_parses_or_gives_an_error(text in "[a-z_<>=!0-9. -]{0,20}") {
            if let Ok(r) = Requirement::parse(&text) {
                proptest::prop_assert!(METRICS.contains(&r.metric.as_str()));
                proptest::prop_assert!(r.bound.is_finite());
            }
        }

        #[test]
        fn the_wilson_interval_holds_the_rate(n in 1usize..500, k in 0usize..500) {
            let k = k.min(n);
            let [lo, hi] = wilson95(k, n);
            let p = k as f64 / n as f64;
            proptest::prop_assert!(0.0 <= lo && lo <= p + 1e-12 && p <= hi + 1e-12 && hi <= 1.0);
        }
    }

    fn sweep_scenario(text: &str) -> SweepScenario {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.toml");
        std::fs::write(&path, text).unwrap();
        let s = SweepScenario::load(&path).unwrap();
        // Keep the file: `with` re-parses relative to it (parm_file), not from it.
        std::mem::forget(dir);
        s
    }

    const CAMERA: &str = "[sensors.depth_camera]\n[companion]\nthreshold_mm = 30\n[world.wind]\nmean_enu_mps = [1.0, 0.0, 0.0]\n";

    #[test]
    fn any_numeric_key_is_set_in_the_tree_and_checked_by_the_loader() {
        let s = sweep_scenario(CAMERA);
        let p = |k: &str| Param::parse(k).unwrap();
        let e = s.with(&[(&p("detector.threshold_mm"), 55.0)]).unwrap();
        assert_eq!(e.file.companion.as_ref().unwrap().threshold_mm, Some(55.0));
        let e = s.with(&[(&p("companion.consistent_frames"), 4.0)]).unwrap();
        assert_eq!(e.file.companion.as_ref().unwrap().consistent_frames, 4);
        let e = s.with(&[(&p("world.wind.mean_enu_mps.1"), 2.5)]).unwrap();
        assert_eq!(e.file.world.wind.mean_enu_mps[1], 2.5);
        let e = s.with(&[(&p("vehicle.params.LAND_SPEED"), 40.0)]).unwrap();
        assert_eq!(e.params.get("LAND_SPEED"), Some(40.0));
        // Out of range: the loader's message, naming the field.
        let err = s.with(&[(&p("detector.threshold_mm"), -1.0)]).unwrap_err();
        assert!(err.to_string().contains("threshold_mm"), "{err}");
        assert!(s.with(&[(&p("world.wind.mean_enu_mps.7"), 1.0)]).is_err());
    }

    #[test]
    fn an_unknown_key_lists_close_matches() {
        let s = sweep_scenario(CAMERA);
        let params = vec![(
            Param::parse("companion.consistent_frame").unwrap(),
            vec![3.0],
        )];
        let err = s.check_keys(&params, std::slice::from_ref(&s)).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, LandingError::UnknownKey { .. }), "{text}");
        assert!(text.contains("companion.consistent_frames"), "{text}");
    }

    #[test]
    fn requirements_parse_and_hold() {
        let r = Requirement::parse("success>=0.95").unwrap();
        let mut v = summary(vec![1.0], Vec::new());
        v.success_rate = 0.96;
        assert!(r.holds(&v));
        v.success_rate = 0.9;
        assert!(!r.holds(&v));
        assert!(Requirement::parse("unsafe==0").unwrap().holds(&v));
        for bad in [
            "success",
            "succes>=1",
            "success=>1",
            "success>=x",
            "success>=inf",
        ] {
            assert!(Requirement::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_wilson_interval_of_known_cases() {
        let [lo, hi] = wilson95(10, 10);
        assert!((lo - 0.7225).abs() < 1e-3 && hi > 1.0 - 1e-9, "{lo} {hi}");
        let [lo, hi] = wilson95(5, 10);
        assert!((lo - 0.2366).abs() < 1e-3 && (hi - 0.7634).abs() < 1e-3);
    }

    #[test]
    fn rates_over_the_runs_and_time_over_the_landed() {
        let r = |passed, refused, unsafe_touchdown, t: Option<f64>| RunRow {
            scenario: "s".into(),
            seed: Some(1),
            outcome: if t.is_some() { "landed" } else { "timeout" }.into(),
            passed,
            refused,
            unsafe_touchdown,
            touchdown_m: None,
            clearance_m: None,
            clearance_limit_m: 0.31,
            time_to_land_s: t,
            failure: None,
        };
        let s = summary(
            vec![40.0],
            vec![
                r(true, false, false, Some(30.0)),
                r(false, false, true, Some(50.0)),
                r(true, true, false, Some(70.0)),
                r(false, false, false, None),
            ],
        );
        assert_eq!(
            (s.runs, s.passed, s.unsafe_touchdowns, s.refusals),
            (4, 2, 1, 1)
        );
        assert_eq!(s.success_rate, 0.5);
        assert_eq!(s.unsafe_rate, 0.25);
        assert_eq!(s.refusal_rate, 0.25);
        assert_eq!(s.landed, 3);
        assert_eq!(s.mean_time_to_land_s, Some(50.0));
    }
}
