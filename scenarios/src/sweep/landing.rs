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

/// A parameter the sweep can set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// `detector.threshold_mm`: the companion's detector base threshold T₀ (overrides
    /// `[companion] threshold_mm`).
    ThresholdMm,
    /// `companion.max_fit_rms_mm`: the fit RMS above which a frame does not count.
    MaxFitRmsMm,
}

/// Every parameter name [`Param::parse`] knows.
pub const KNOWN_PARAMS: [&str; 2] = ["detector.threshold_mm", "companion.max_fit_rms_mm"];

impl Param {
    /// The parameter's name.
    pub fn name(self) -> &'static str {
        match self {
            Param::ThresholdMm => KNOWN_PARAMS[0],
            Param::MaxFitRmsMm => KNOWN_PARAMS[1],
        }
    }

    /// Parses a parameter name.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "detector.threshold_mm" => Some(Param::ThresholdMm),
            "companion.max_fit_rms_mm" => Some(Param::MaxFitRmsMm),
            _ => None,
        }
    }

    /// Sets the parameter to `value` in a loaded scenario and checks the result; `Ok(false)`
    /// when the scenario has no `[companion]` (nothing to set).
    pub fn apply(self, scenario: &mut Scenario, value: f64) -> Result<bool, String> {
        let Some(c) = scenario.file.companion.as_mut() else {
            return Ok(false);
        };
        match self {
            Param::ThresholdMm => c.threshold_mm = Some(value),
            Param::MaxFitRmsMm => c.max_fit_rms_mm = value,
        }
        c.validate()
            .map(|()| true)
            .map_err(|e| format!("{} = {value}: {e}", self.name()))
    }
}

/// Why a landing sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LandingError {
    /// Not `NAME=FROM:TO:STEP`.
    #[error("--param `{0}`: expected NAME=FROM:TO:STEP, e.g. detector.threshold_mm=20:120:10")]
    Syntax(String),
    /// An unknown parameter name.
    #[error("--param: unknown parameter `{name}` (known: {known})", known = KNOWN_PARAMS.join(", "))]
    UnknownParam {
        /// The name given.
        name: String,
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

/// Parses `NAME=FROM:TO:STEP`.
///
/// ```
/// use scenarios::sweep::landing::{parse_param, Param};
/// let (p, v) = parse_param("detector.threshold_mm=20:40:10").unwrap();
/// assert_eq!(p, Param::ThresholdMm);
/// assert_eq!(v, vec![20.0, 30.0, 40.0]);
/// assert!(parse_param("detector.gain=1:2:1").is_err());
/// ```
pub fn parse_param(text: &str) -> Result<(Param, Vec<f64>), LandingError> {
    let (name, range) = text
        .split_once('=')
        .ok_or_else(|| LandingError::Syntax(text.to_string()))?;
    let name = name.trim();
    let param = Param::parse(name).ok_or_else(|| LandingError::UnknownParam {
        name: name.to_string(),
    })?;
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

/// Everything at one parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValueSummary {
    /// The value.
    pub value: f64,
    /// Runs.
    pub runs: usize,
    /// Runs that passed every check.
    pub passed: usize,
    /// passed / runs.
    pub success_rate: f64,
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
    /// The parameter swept.
    pub param: String,
    /// Scenarios flown (with a `[companion]`), by name.
    pub scenarios: Vec<String>,
    /// Scenario files skipped (no `[companion]`: the parameter does not apply).
    pub skipped: Vec<String>,
    /// Seeds per scenario.
    pub seeds: u64,
    /// The clearance rule, in words.
    pub clearance_rule: String,
    /// One summary per value, ascending.
    pub values: Vec<ValueSummary>,
}

/// The companion scenarios of a file or folder, and the files skipped for having none.
pub fn companion_scenarios(path: &Path) -> Result<(Vec<Scenario>, Vec<String>), LandingError> {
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
        let s = crate::format::load(&f)?;
        if s.file.companion.is_some() {
            keep.push(s);
        } else {
            skipped.push(s.name);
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

fn summary(value: f64, detail: Vec<RunRow>) -> ValueSummary {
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
        value,
        runs,
        passed,
        success_rate: frac(passed),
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

/// The folder the runs at `value` write their artifacts into.
pub fn runs_dir(out: &Path, param: Param, value: f64) -> PathBuf {
    out.join("runs").join(format!("{}={value}", param.name()))
}

/// Flies every scenario × seed at every value (in parallel on the current rayon pool;
/// results in a fixed order) and writes each run's artifacts under [`runs_dir`];
/// `progress` is called after each run.
pub fn landing_sweep(
    scenarios: &[Scenario],
    skipped: &[String],
    param: Param,
    values: &[f64],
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
    // Apply every value up front so a value a scenario refuses stops the sweep before
    // anything flies.
    let mut prepared: Vec<(usize, Vec<Scenario>)> = Vec::with_capacity(values.len());
    for (vi, &v) in values.iter().enumerate() {
        let mut edited = Vec::with_capacity(scenarios.len());
        for s in scenarios {
            let mut e = s.clone();
            param
                .apply(&mut e, v)
                .map_err(|message| LandingError::Value {
                    scenario: s.name.clone(),
                    message,
                })?;
            edited.push(e);
        }
        prepared.push((vi, edited));
    }
    let jobs: Vec<(usize, usize, u64)> = prepared
        .iter()
        .flat_map(|(vi, list)| {
            (0..list.len()).flat_map(move |si| (0..options.seeds).map(move |k| (*vi, si, k)))
        })
        .collect();
    let rows: Vec<RunRow> = jobs
        .par_iter()
        .map(|&(vi, si, k)| {
            let s = &prepared[vi].1[si];
            let dir = runs_dir(out, param, values[vi]);
            let (entry, result) = suite::run_loaded(s, k, &dir, options.renderer);
            let limit = options
                .clearance_m
                .or(s.file.expect.min_obstacle_clearance_m)
                .unwrap_or(DEFAULT_CLEARANCE_M);
            progress();
            row(&entry, result.as_ref(), limit)
        })
        .collect();
    let per_value = scenarios.len() * options.seeds as usize;
    let mut it = rows.into_iter();
    let summaries = values
        .iter()
        .map(|&v| summary(v, it.by_ref().take(per_value).collect()))
        .collect();
    let clearance_rule = match options.clearance_m {
        Some(c) => format!("unsafe: touchdown on an obstacle or drop-off, or within {c} m of one"),
        None => format!(
            "unsafe: touchdown on an obstacle or drop-off, or closer to one than the scenario's \
             expect.min_obstacle_clearance_m (else {DEFAULT_CLEARANCE_M} m)"
        ),
    };
    Ok(LandingSweep {
        param: param.name().to_string(),
        scenarios: scenarios.iter().map(|s| s.name.clone()).collect(),
        skipped: skipped.to_vec(),
        seeds: options.seeds,
        clearance_rule,
        values: summaries,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_errors_name_the_parameter_and_the_known_ones() {
        let e = parse_param("detector.gain=1:2:1").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("detector.gain") && text.contains("detector.threshold_mm"));
        assert!(matches!(
            parse_param("detector.threshold_mm=50:20:10"),
            Err(LandingError::Range { .. })
        ));
        assert!(matches!(
            parse_param("detector.threshold_mm"),
            Err(LandingError::Syntax(_))
        ));
    }

    proptest::proptest! {
        #[test]
        fn any_param_text_parses_or_gives_an_error(text in "[a-z._=0-9:-]{0,40}") {
            if let Ok((p, v)) = parse_param(&text) {
                proptest::prop_assert!(KNOWN_PARAMS.contains(&p.name()));
                proptest::prop_assert!(!v.is_empty());
            }
        }
    }

    fn scenario(text: &str) -> Scenario {
        crate::format::parse(Path::new("t.toml"), text).unwrap()
    }

    #[test]
    fn apply_sets_the_companion_and_checks_the_value() {
        let mut s = scenario("[sensors.depth_camera]\n[companion]\nthreshold_mm = 30\n");
        assert_eq!(Param::ThresholdMm.apply(&mut s, 55.0), Ok(true));
        assert_eq!(s.file.companion.as_ref().unwrap().threshold_mm, Some(55.0));
        assert!(Param::ThresholdMm.apply(&mut s, -1.0).is_err());
        let mut plain = scenario("[[mission]]\nstep = \"arm\"\n");
        assert_eq!(Param::ThresholdMm.apply(&mut plain, 55.0), Ok(false));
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
            40.0,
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
