//! Comparing a suite with an earlier one (`landsim suite DIR --baseline OLD/summary.json`):
//! each run is matched with the run of the same scenario file and seed in the baseline, and
//! each figure's drift is held to a tolerance.
//!
//! | figure | drift | default tolerance |
//! |---|---|---:|
//! | `touchdown_m` | horizontal distance between the touchdown points | 0.10 m |
//! | `clearance_m` | change of the clearance from the nearest obstacle | 0.05 m |
//! | `vertical_speed_mps` | change of the touchdown vertical speed | 0.05 m/s |
//! | `time_to_land_s` | change of the touchdown time | 2 s |
//! | `decisions` | change of the number of companion decisions | 1 |
//!
//! A figure present in one run and absent in the other (no touchdown any more) is a drift
//! beyond any tolerance. A **regression** is a run that passed in the baseline and fails now
//! (a new failure), a run not in the baseline that fails, or a run with a drift beyond its
//! tolerance; a run that passes now and
//! failed then is **fixed**; a run failing in both is **still failing** (not a regression).

use super::summary::Summary;
use super::Entry;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The figures compared, with their default tolerances.
pub const FIGURES: [(&str, f64); 5] = [
    ("touchdown_m", 0.10),
    ("clearance_m", 0.05),
    ("vertical_speed_mps", 0.05),
    ("time_to_land_s", 2.0),
    ("decisions", 1.0),
];

/// Per-figure tolerances.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tolerances(pub BTreeMap<String, f64>);

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances(
            FIGURES
                .iter()
                .map(|(n, t)| ((*n).to_string(), *t))
                .collect(),
        )
    }
}

/// A `--tolerance` that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--tolerance `{text}`: {message}")]
pub struct ToleranceError {
    /// As written.
    pub text: String,
    /// Why.
    pub message: String,
}

impl Tolerances {
    /// Applies `FIGURE=VALUE` overrides (`touchdown_m=0.2`), each a finite value ≥ 0.
    pub fn with_overrides(mut self, overrides: &[String]) -> Result<Self, ToleranceError> {
        for text in overrides {
            let err = |message: String| ToleranceError {
                text: text.clone(),
                message,
            };
            let (name, value) = text
                .split_once('=')
                .ok_or_else(|| err("expected FIGURE=VALUE, e.g. touchdown_m=0.2".into()))?;
            let name = name.trim();
            if !self.0.contains_key(name) {
                let known: Vec<&str> = FIGURES.iter().map(|(n, _)| *n).collect();
                return Err(err(format!(
                    "unknown figure `{name}` (known: {})",
                    known.join(", ")
                )));
            }
            let v: f64 = value
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| err(format!("expected a finite number ≥ 0, got `{value}`")))?;
            self.0.insert(name.to_string(), v);
        }
        Ok(self)
    }

    fn get(&self, name: &str) -> f64 {
        self.0.get(name).copied().unwrap_or(0.0)
    }
}

/// One figure's change between the baseline and now.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Drift {
    /// The figure.
    pub figure: String,
    /// Its value in the baseline (the touchdown point as its x, y when a point).
    pub before: Option<String>,
    /// Its value now.
    pub now: Option<String>,
    /// How far it moved (∞ when it appeared or vanished).
    pub drift: f64,
    /// The tolerance.
    pub tolerance: f64,
}

/// What happened to one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Passed then and now, every figure within its tolerance.
    Same,
    /// Passed then and now, some figure beyond its tolerance: a regression.
    Drifted,
    /// Passed then, fails now: a regression.
    NewFailure,
    /// Failed then, passes now.
    Fixed,
    /// Failed then and now.
    StillFailing,
    /// Not in the baseline.
    New,
}

/// One run compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunComparison {
    /// Scenario name.
    pub scenario: String,
    /// Scenario file stem.
    pub file: String,
    /// Seed.
    pub seed: Option<u64>,
    /// What happened.
    pub status: Status,
    /// Whether it passed now.
    pub passed: bool,
    /// Figures beyond their tolerance.
    pub drifts: Vec<Drift>,
}

/// The comparison of a suite with its baseline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The tolerances applied.
    pub tolerances: Tolerances,
    /// One per run of the suite, in its order.
    pub runs: Vec<RunComparison>,
    /// Runs of the baseline the suite did not fly (`file seed N`).
    pub missing: Vec<String>,
}

fn key(e: &Entry) -> (String, Option<u64>) {
    let file = if e.file.is_empty() {
        e.scenario.clone()
    } else {
        e.file.clone()
    };
    (file, e.seed)
}

fn scalar_drift(
    figure: &str,
    before: Option<f64>,
    now: Option<f64>,
    tol: &Tolerances,
) -> Option<Drift> {
    let tolerance = tol.get(figure);
    let drift = match (before, now) {
        (None, None) => return None,
        (Some(a), Some(b)) => (b - a).abs(),
        _ => f64::INFINITY,
    };
    (drift > tolerance || drift.is_nan()).then(|| Drift {
        figure: figure.to_string(),
        before: before.map(|v| format!("{v:.3}")),
        now: now.map(|v| format!("{v:.3}")),
        drift,
        tolerance,
    })
}

fn drifts(old: &Entry, new: &Entry, tol: &Tolerances) -> Vec<Drift> {
    let mut out = Vec::new();
    let point = |p: Option<[f64; 3]>| p.map(|p| format!("({:.2}, {:.2})", p[0], p[1]));
    let tolerance = tol.get("touchdown_m");
    let d = match (old.touchdown_m, new.touchdown_m) {
        (None, None) => None,
        (Some(a), Some(b)) => Some((b[0] - a[0]).hypot(b[1] - a[1])),
        _ => Some(f64::INFINITY),
    };
    if let Some(d) = d.filter(|d| *d > tolerance || d.is_nan()) {
        out.push(Drift {
            figure: "touchdown_m".into(),
            before: point(old.touchdown_m),
            now: point(new.touchdown_m),
            drift: d,
            tolerance,
        });
    }
    let as_f = |d: Option<u64>| d.map(|d| d as f64);
    out.extend(
        [
            scalar_drift("clearance_m", old.clearance_m, new.clearance_m, tol),
            scalar_drift(
                "vertical_speed_mps",
                old.vertical_speed_mps,
                new.vertical_speed_mps,
                tol,
            ),
            scalar_drift(
                "time_to_land_s",
                old.time_to_land_s,
                new.time_to_land_s,
                tol,
            ),
            scalar_drift("decisions", as_f(old.decisions), as_f(new.decisions), tol),
        ]
        .into_iter()
        .flatten(),
    );
    out
}

/// Compares `now` with `baseline`, run by run (same scenario file and seed).
pub fn compare(baseline: &Summary, now: &[Entry], tolerances: &Tolerances) -> Comparison {
    let old: BTreeMap<_, &Entry> = baseline.runs.iter().map(|e| (key(e), e)).collect();
    let runs: Vec<RunComparison> = now
        .iter()
        .map(|e| {
            let (status, drifts) = match old.get(&key(e)) {
                None => (Status::New, Vec::new()),
                Some(o) => match (o.passed, e.passed) {
                    (true, true) => {
                        let d = drifts(o, e, tolerances);
                        let s = if d.is_empty() {
                            Status::Same
                        } else {
                            Status::Drifted
                        };
                        (s, d)
                    }
                    (true, false) => (Status::NewFailure, drifts(o, e, tolerances)),
                    (false, true) => (Status::Fixed, Vec::new()),
                    (false, false) => (Status::StillFailing, Vec::new()),
                },
            };
            RunComparison {
                scenario: e.scenario.clone(),
                file: key(e).0,
                seed: e.seed,
                status,
                passed: e.passed,
                drifts,
            }
        })
        .collect();
    let flown: std::collections::BTreeSet<_> = now.iter().map(key).collect();
    let missing = baseline
        .runs
        .iter()
        .map(key)
        .filter(|k| !flown.contains(k))
        .map(|(f, s)| format!("{f} seed {}", s.map_or("-".into(), |s| s.to_string())))
        .collect();
    Comparison {
        tolerances: tolerances.clone(),
        runs,
        missing,
    }
}

impl Comparison {
    /// Runs with this status.
    pub fn with(&self, status: Status) -> impl Iterator<Item = &RunComparison> {
        self.runs.iter().filter(move |r| r.status == status)
    }

    /// Whether any run regressed: a new failure, a drift beyond tolerance, or a failing run
    /// the baseline did not have.
    pub fn regressed(&self) -> bool {
        self.runs.iter().any(|r| {
            matches!(r.status, Status::NewFailure | Status::Drifted)
                || (r.status == Status::New && !r.passed)
        })
    }

    /// The lines a terminal shows: regressions, fixes, drifts, missing runs.
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let seed = |r: &RunComparison| r.seed.map_or("-".into(), |s| s.to_string());
        for r in &self.runs {
            let what = match r.status {
                Status::NewFailure => "NEW FAILURE",
                Status::New if !r.passed => "NEW RUN FAILING",
                Status::Drifted => "DRIFT",
                Status::Fixed => "fixed",
                _ => continue,
            };
            let mut line = format!("{what}: {} seed {}", r.file, seed(r));
            for d in &r.drifts {
                let _ = write!(line, "; {}", drift_text(d));
            }
            out.push(line);
        }
        for m in &self.missing {
            out.push(format!("not flown (in the baseline): {m}"));
        }
        out
    }
}

fn drift_text(d: &Drift) -> String {
    format!(
        "{} {} → {} (drift {}, tolerance {})",
        d.figure,
        d.before.as_deref().unwrap_or("none"),
        d.now.as_deref().unwrap_or("none"),
        if d.drift.is_finite() {
            format!("{:.3}", d.drift)
        } else {
            "∞".into()
        },
        d.tolerance
    )
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |x| format!("{x:.digits$}"))
}

/// The Markdown summary of a suite for a CI job summary (`$GITHUB_STEP_SUMMARY`): counts,
/// the comparison with the baseline when there is one, and the table of runs, failures first.
pub fn markdown(runs: &[Entry], comparison: Option<&Comparison>) -> String {
    let passed = runs.iter().filter(|e| e.passed).count();
    let mut md = String::from("## landsim suite\n\n");
    let _ = writeln!(
        md,
        "**{passed} passed, {} failed** of {} runs.\n",
        runs.len() - passed,
        runs.len()
    );
    if let Some(c) = comparison {
        let n = |s| c.with(s).count();
        let _ = writeln!(
            md,
            "Against the baseline: {} new failures, {} drifts beyond tolerance, {} fixed, {} still failing, {} new runs, {} not flown.{}\n",
            n(Status::NewFailure),
            n(Status::Drifted),
            n(Status::Fixed),
            n(Status::StillFailing),
            n(Status::New),
            c.missing.len(),
            if c.regressed() { " **Regression.**" } else { "" }
        );
        let lines = c.lines();
        if !lines.is_empty() {
            for l in lines {
                let _ = writeln!(md, "- {}", l.replace('|', "\\|"));
            }
            md.push('\n');
        }
    }
    md.push_str("| | scenario | seed | outcome | touchdown (x, y) m | clearance m | v_z m/s | land s | failure |\n");
    md.push_str("|---|---|---:|---|---|---:|---:|---:|---|\n");
    let mut order: Vec<&Entry> = runs.iter().collect();
    order.sort_by_key(|e| e.passed);
    for e in order {
        let status = comparison
            .and_then(|c| {
                c.runs
                    .iter()
                    .find(|r| r.file == key(e).0 && r.seed == e.seed)
            })
            .map(|r| r.status);
        let mark = match (e.passed, status) {
            (_, Some(Status::NewFailure)) => "❌ new",
            (_, Some(Status::Drifted)) => "⚠️ drift",
            (_, Some(Status::Fixed)) => "✅ fixed",
            (true, _) => "✅",
            (false, _) => "❌",
        };
        let td = e
            .touchdown_m
            .map_or("–".to_string(), |p| format!("({:.2}, {:.2})", p[0], p[1]));
        let _ = writeln!(
            md,
            "| {mark} | {} | {} | {} | {td} | {} | {} | {} | {} |",
            e.scenario.replace('|', "\\|"),
            e.seed.map_or("–".into(), |s| s.to_string()),
            e.outcome,
            opt(e.clearance_m, 2),
            opt(e.vertical_speed_mps, 2),
            opt(e.time_to_land_s, 1),
            e.failure
                .as_deref()
                .unwrap_or("")
                .replace('|', "\\|")
                .replace('\n', " ")
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::junit::tests::entry;

    fn base(runs: Vec<Entry>) -> Summary {
        Summary::new(vec!["desk_edge".into()], 1, None, runs)
    }

    #[test]
    fn identical_runs_do_not_regress() {
        let mut e = entry(true, "landed");
        e.touchdown_m = Some([1.0, 2.0, 0.0]);
        let c = compare(&base(vec![e.clone()]), &[e], &Tolerances::default());
        assert_eq!(c.runs[0].status, Status::Same);
        assert!(!c.regressed());
    }

    #[test]
    fn new_failures_drifts_and_fixes_are_told_apart() {
        let mut old = entry(true, "landed");
        old.touchdown_m = Some([1.0, 2.0, 0.0]);
        let mut moved = old.clone();
        moved.touchdown_m = Some([1.3, 2.0, 0.0]);
        let c = compare(
            &base(vec![old.clone()]),
            &[moved.clone()],
            &Tolerances::default(),
        );
        assert_eq!(c.runs[0].status, Status::Drifted);
        assert!(c.regressed());
        assert!(c.lines()[0].contains("touchdown_m"), "{:?}", c.lines());
        let loose = Tolerances::default()
            .with_overrides(&["touchdown_m=0.5".into()])
            .unwrap();
        assert!(!compare(&base(vec![old.clone()]), &[moved], &loose).regressed());
        let failing = entry(false, "landed");
        let c = compare(
            &base(vec![old.clone()]),
            std::slice::from_ref(&failing),
            &Tolerances::default(),
        );
        assert_eq!(c.runs[0].status, Status::NewFailure);
        let c = compare(&base(vec![failing.clone()]), &[old], &Tolerances::default());
        assert_eq!(c.runs[0].status, Status::Fixed);
        assert!(!c.regressed());
        let c = compare(
            &base(vec![failing.clone()]),
            std::slice::from_ref(&failing),
            &Tolerances::default(),
        );
        assert_eq!(c.runs[0].status, Status::StillFailing);
        assert!(!c.regressed());
        let c = compare(&base(Vec::new()), &[failing], &Tolerances::default());
        assert_eq!(c.runs[0].status, Status::New);
        assert!(c.regressed(), "a failing run the baseline did not have");
    }

    #[test]
    fn bad_tolerances_say_why() {
        for bad in [
            "touchdown_m",
            "speed=1",
            "clearance_m=-1",
            "clearance_m=NaN",
        ] {
            assert!(Tolerances::default()
                .with_overrides(&[bad.to_string()])
                .is_err());
        }
    }

    #[test]
    fn markdown_lists_failures_first() {
        let md = markdown(&[entry(true, "landed"), entry(false, "crashed")], None);
        let fail = md.find("crashed").unwrap();
        let pass = md.find("| landed").unwrap();
        assert!(fail < pass, "{md}");
        assert!(md.contains("1 passed, 1 failed"));
    }
}
