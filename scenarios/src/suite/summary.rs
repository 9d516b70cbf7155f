//! `summary.json`: what a suite ran and what each run gave, in a versioned format that
//! baselines and shard merges read back.
//!
//! ```json
//! { "format": "landsim-suite-summary", "version": 1,
//!   "scenarios": ["beam_across", "cone", …], "seeds": 3, "shard": {"index": 2, "count": 3},
//!   "passed": 17, "failed": 0, "runs": [ { "scenario": …, "file": …, "seed": …, … } ] }
//! ```
//!
//! `scenarios` are the scenario file stems of the whole suite (every shard lists them all),
//! `runs` are in suite order (scenario files outer, seeds inner); each run's `artifacts`
//! folder is relative to the summary's folder. Readers ignore fields they do not know.

use super::Entry;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The `format` of a suite summary.
pub const FORMAT: &str = "landsim-suite-summary";

/// The `version` this library writes and reads.
pub const VERSION: u32 = 1;

/// The largest `summary.json` read: 256 MiB (a run's entry is about 1–2 KiB; the most
/// runs one suite may have, [`super::MAX_JOBS`], with short entries).
pub const SUMMARY_FILE_LIMIT: landsim_files::Limit =
    landsim_files::Limit::new(256 * landsim_files::MIB, "a suite summary");

/// Which share of the suite a summary holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

/// The whole `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`] when written by this library.
    pub version: u32,
    /// Every scenario file stem of the suite, sorted (all of them, also in a shard).
    pub scenarios: Vec<String>,
    /// Seeds per scenario.
    pub seeds: u64,
    /// The share this summary holds; null for a whole suite (also after a merge).
    pub shard: Option<Shard>,
    /// Runs that passed.
    pub passed: usize,
    /// Runs that did not.
    pub failed: usize,
    /// Every run, in suite order.
    pub runs: Vec<Entry>,
    /// Per scenario file judged by the oracle (`[expect] outcome = "oracle"`): the four
    /// cases with 95 % Wilson intervals, mean time to land and the worst clearance.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub oracle: Vec<OracleStats>,
}

/// A count of runs with its share and 95 % Wilson interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Share {
    /// Runs in this case.
    pub count: usize,
    /// `count / runs`.
    pub rate: f64,
    /// 95 % Wilson score interval of the rate.
    pub wilson95: [f64; 2],
}

impl Share {
    fn of(count: usize, runs: usize) -> Share {
        Share {
            count,
            rate: if runs > 0 {
                count as f64 / runs as f64
            } else {
                0.0
            },
            wilson95: crate::sweep::landing::wilson95(count, runs),
        }
    }
}

/// The oracle statistics of one scenario file (a generator) over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OracleStats {
    /// The scenario file stem.
    pub file: String,
    /// Runs judged (runs that could not be flown are left out).
    pub runs: usize,
    /// Landed safely in the search area.
    pub landed_correctly: Share,
    /// Refused (fallback) when no disc existed.
    pub refused_correctly: Share,
    /// Did not land although a disc existed.
    pub refused_wrongly: Share,
    /// Landed unsafely or outside the area, or crashed: safety failures.
    pub landed_wrongly: Share,
    /// Runs that did what the oracle says (landed or refused correctly).
    pub success: Share,
    /// Mean time from start to touchdown over the correct landings, seconds.
    pub mean_time_to_land_s: Option<f64>,
    /// Smallest exact tip-to-obstacle clearance over the touchdowns, metres.
    pub worst_clearance_m: Option<f64>,
}

/// The oracle statistics of `runs`, per scenario file in order of first appearance.
pub fn oracle_stats(runs: &[Entry]) -> Vec<OracleStats> {
    use crate::procedural::Verdict;
    let mut files: Vec<&str> = Vec::new();
    for e in runs.iter().filter(|e| e.verdict.is_some()) {
        if !files.contains(&e.file.as_str()) {
            files.push(&e.file);
        }
    }
    files
        .into_iter()
        .map(|file| {
            let judged: Vec<&Entry> = runs
                .iter()
                .filter(|e| e.file == file && e.verdict.is_some())
                .collect();
            let n = judged.len();
            let count = |v: Verdict| judged.iter().filter(|e| e.verdict == Some(v)).count();
            let landings: Vec<f64> = judged
                .iter()
                .filter(|e| e.verdict == Some(Verdict::LandedCorrectly))
                .filter_map(|e| e.time_to_land_s)
                .collect();
            let worst = judged
                .iter()
                .filter_map(|e| e.clearance_m)
                .fold(None, |m: Option<f64>, c| Some(m.map_or(c, |m| m.min(c))));
            let correct = count(Verdict::LandedCorrectly) + count(Verdict::RefusedCorrectly);
            OracleStats {
                file: file.to_string(),
                runs: n,
                landed_correctly: Share::of(count(Verdict::LandedCorrectly), n),
                refused_correctly: Share::of(count(Verdict::RefusedCorrectly), n),
                refused_wrongly: Share::of(count(Verdict::RefusedWrongly), n),
                landed_wrongly: Share::of(count(Verdict::LandedWrongly), n),
                success: Share::of(correct, n),
                mean_time_to_land_s: (!landings.is_empty())
                    .then(|| landings.iter().sum::<f64>() / landings.len() as f64),
                worst_clearance_m: worst,
            }
        })
        .collect()
}

impl Summary {
    /// A summary of `runs`.
    pub fn new(scenarios: Vec<String>, seeds: u64, shard: Option<Shard>, runs: Vec<Entry>) -> Self {
        let passed = runs.iter().filter(|e| e.passed).count();
        Summary {
            format: FORMAT.to_string(),
            version: VERSION,
            scenarios,
            seeds,
            shard,
            passed,
            failed: runs.len() - passed,
            oracle: oracle_stats(&runs),
            runs,
        }
    }

    /// The JSON text, pretty-printed, with a trailing newline.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        Ok(serde_json::to_string_pretty(self)? + "\n")
    }

    /// Parses a summary, refusing another format or version with the reason.
    pub fn from_json(path: &Path, text: &str) -> Result<Self, SummaryError> {
        let bad = |message: String| SummaryError::Format {
            path: path.to_path_buf(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
        let Some(obj) = value.as_object() else {
            return Err(bad(format!(
                "expected a `{FORMAT}` object (version {VERSION}); got {} (a summary of an older landsim is a bare array: rerun the suite to make a new one)",
                kind(&value)
            )));
        };
        match obj.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            Some(other) => return Err(bad(format!("format `{other}`: expected `{FORMAT}`"))),
            None => return Err(bad(format!("no `format` field: expected `{FORMAT}`"))),
        }
        match obj.get("version").and_then(serde_json::Value::as_u64) {
            Some(v) if v == u64::from(VERSION) => {}
            Some(v) => {
                return Err(bad(format!(
                    "version {v}: this landsim reads version {VERSION}"
                )))
            }
            None => return Err(bad(format!("no numeric `version`: expected {VERSION}"))),
        }
        serde_json::from_value(value).map_err(|e| bad(e.to_string()))
    }

    /// Reads `path` (a regular file of at most [`SUMMARY_FILE_LIMIT`]).
    pub fn read(path: &Path) -> Result<Self, SummaryError> {
        let text = landsim_files::read_text_limited(path, SUMMARY_FILE_LIMIT).map_err(|e| {
            SummaryError::Read {
                path: path.to_path_buf(),
                message: e.reason(),
            }
        })?;
        Self::from_json(path, &text)
    }

    /// A copy without the wall-clock fields (`wall_time_s` of every run set to 0): what two
    /// runs of the same suite share bit for bit.
    pub fn without_wall_clock(&self) -> Self {
        let mut s = self.clone();
        for r in &mut s.runs {
            r.wall_time_s = 0.0;
        }
        s
    }
}

fn kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Object(_) => "an object",
    }
}

/// Why a summary could not be read or shards could not be merged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SummaryError {
    /// The file could not be read.
    #[error("{}: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Not a suite summary of this version.
    #[error("{}: not a landsim suite summary: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Shards that do not make one suite.
    #[error("cannot merge: {0}")]
    Merge(String),
}

/// Merges the summaries of the shards of one suite (`(folder, summary)` pairs) into the
/// summary of the whole suite, in suite order. Refuses summaries of different suites (other
/// scenarios or seeds), of different shard counts, an unsharded one, a shard given twice
/// and a missing shard. Each run's `artifacts` stays relative (the caller copies the folders).
pub fn merge(shards: &[(PathBuf, Summary)]) -> Result<Summary, SummaryError> {
    let merge_err = |m: String| SummaryError::Merge(m);
    let Some((first_dir, first)) = shards.first() else {
        return Err(merge_err("no shard summaries given".into()));
    };
    let Some(Shard { count, .. }) = first.shard else {
        return Err(merge_err(format!(
            "{}: not a shard (its summary has no `shard`)",
            first_dir.display()
        )));
    };
    let mut seen = BTreeSet::new();
    for (dir, s) in shards {
        if s.scenarios != first.scenarios {
            return Err(merge_err(format!(
                "{} and {} are different suites (their scenario files differ)",
                first_dir.display(),
                dir.display()
            )));
        }
        if s.seeds != first.seeds {
            return Err(merge_err(format!(
                "{} ran {} seeds per scenario, {} ran {}",
                first_dir.display(),
                first.seeds,
                dir.display(),
                s.seeds
            )));
        }
        let Some(shard) = s.shard else {
            return Err(merge_err(format!(
                "{}: not a shard (its summary has no `shard`)",
                dir.display()
            )));
        };
        if shard.count != count {
            return Err(merge_err(format!(
                "{} is shard {}/{}, {} is shard {}/{}",
                first_dir.display(),
                first.shard.map_or(0, |s| s.index),
                count,
                dir.display(),
                shard.index,
                shard.count
            )));
        }
        if !seen.insert(shard.index) {
            return Err(merge_err(format!(
                "shard {}/{count} given twice ({})",
                shard.index,
                dir.display()
            )));
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| !seen.contains(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(merge_err(format!("missing shard {}", missing.join(", "))));
    }
    let order = |e: &Entry| {
        (
            first.scenarios.iter().position(|f| *f == e.file),
            e.seed_index,
        )
    };
    let mut runs: Vec<Entry> = shards.iter().flat_map(|(_, s)| s.runs.clone()).collect();
    runs.sort_by_key(order);
    Ok(Summary::new(
        first.scenarios.clone(),
        first.seeds,
        None,
        runs,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(shard: Option<Shard>, runs: Vec<Entry>) -> Summary {
        Summary::new(vec!["a".into(), "b".into()], 2, shard, runs)
    }

    fn run(file: &str, k: u64) -> Entry {
        let mut e = crate::suite::junit::tests::entry(true, "landed");
        e.file = file.into();
        e.seed_index = k;
        e
    }

    #[test]
    fn the_format_and_version_are_checked() {
        let p = Path::new("s.json");
        let s = summary(None, vec![run("a", 0)]);
        assert_eq!(Summary::from_json(p, &s.to_json().unwrap()).unwrap(), s);
        for bad in ["[]", "{}", "{\"format\":\"x\",\"version\":1}", "nope"] {
            assert!(matches!(
                Summary::from_json(p, bad),
                Err(SummaryError::Format { .. })
            ));
        }
        let v2 = s
            .to_json()
            .unwrap()
            .replace("\"version\": 1", "\"version\": 2");
        let e = Summary::from_json(p, &v2).unwrap_err().to_string();
        assert!(e.contains("version 2"), "{e}");
    }

    #[test]
    fn unknown_fields_are_ignored() {
        let s = summary(None, vec![run("a", 0)]);
        let text = s.to_json().unwrap().replace(
            "\"seed_index\"",
            "\"landing_disc_radius_m\": 0.4, \"seed_index\"",
        );
        assert_eq!(Summary::from_json(Path::new("s"), &text).unwrap(), s);
    }

    #[test]
    fn shards_merge_in_suite_order_and_mismatches_are_refused() {
        let sh = |i| Some(Shard { index: i, count: 2 });
        let one = summary(sh(1), vec![run("a", 0), run("b", 0)]);
        let two = summary(sh(2), vec![run("a", 1), run("b", 1)]);
        let m = merge(&[("2".into(), two.clone()), ("1".into(), one.clone())]).unwrap();
        let order: Vec<(String, u64)> = m
            .runs
            .iter()
            .map(|e| (e.file.clone(), e.seed_index))
            .collect();
        assert_eq!(
            order,
            [("a", 0), ("a", 1), ("b", 0), ("b", 1)].map(|(f, k)| (f.to_string(), k))
        );
        assert_eq!(m.shard, None);
        assert!(
            merge(&[("1".into(), one.clone())]).is_err(),
            "missing shard"
        );
        assert!(merge(&[("1".into(), one.clone()), ("1b".into(), one.clone())]).is_err());
        let mut other = two.clone();
        other.seeds = 3;
        assert!(merge(&[("1".into(), one.clone()), ("2".into(), other)]).is_err());
        let mut other = two;
        other.scenarios.push("c".into());
        assert!(merge(&[("1".into(), one), ("2".into(), other)]).is_err());
    }
}
