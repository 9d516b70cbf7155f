//! `landsim sweep`: choosing a detector threshold.
//!
//! - [`roc`]: every method × threshold over a labelled dataset (the thesis's figs. 3.5–3.6:
//!   (a) ROC, (b) accuracy against threshold, (c) per-frame accuracy and fit RMS at the best
//!   threshold), the AUC and the best-accuracy threshold; [`write_roc_outputs`] writes
//!   `sweep.json`, the CSVs and the charts.
//! - [`landing`]: success, unsafe-touchdown and refusal rates and the time to land of
//!   whole flights against one parameter; [`write_landing_outputs`] writes `landing.json`,
//!   `landing.csv` and `landing.png`.
//!
//! Every output is written under a temporary name and renamed; the JSON files carry no
//! timings, so the same inputs give byte-identical JSON.

pub mod landing;
pub mod method;
pub mod plot;
pub mod range;
pub mod roc;

pub use landing::{landing_sweep, LandingSweep, Param};
pub use method::parse_methods;
pub use range::parse_range;
pub use roc::{sweep, SweepConfig, SweepError, SweepReport};

use detector::dataset::{self, DatasetError, LabelledFrame};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file could not be written.
    #[error("writing {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A chart failed.
    #[error(transparent)]
    Plot(#[from] crate::report::plot::PlotError),
    /// JSON serialisation failed.
    #[error("serialising: {0}")]
    Json(#[from] serde_json::Error),
}

/// Reads every frame of a dataset folder (in name order, in parallel).
pub fn read_dataset(dir: &Path) -> Result<Vec<LabelledFrame>, DatasetError> {
    let paths = dataset::list_frames(dir)?;
    paths.par_iter().map(|p| dataset::read_frame(p)).collect()
}

fn write(path: &Path, text: &str) -> Result<(), OutputError> {
    landsim_files::write_atomic(path, text.as_bytes()).map_err(|e| OutputError::Io {
        path: e.path,
        source: e.cause,
    })
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), num)
}

/// The ROC CSV of one method: one row per threshold.
pub fn roc_csv(m: &roc::MethodSweep) -> String {
    let mut s = String::from("threshold_mm,fdr,tdr,accuracy,tp,fn,fp,tn,unknown\n");
    for r in &m.roc {
        let c = &r.confusion;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            num(r.threshold_mm),
            num(r.fdr),
            num(r.tdr),
            num(r.accuracy),
            c.tp,
            c.fn_,
            c.fp,
            c.tn,
            c.unknown
        );
    }
    s
}

/// The per-frame CSV of one method at its best threshold.
pub fn frames_csv(m: &roc::MethodSweep) -> String {
    let mut s = String::from("frame,accuracy,tdr,fdr,fit_rms_mm,verdict\n");
    for f in &m.frames {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            f.frame,
            num(f.accuracy),
            num(f.tdr),
            num(f.fdr),
            opt(f.fit_rms_mm),
            f.verdict
        );
    }
    s
}

/// Writes into `out` (created): `<method>/roc.csv`, `<method>/frames.csv`,
/// `<method>/panels.png` for every method, `roc.png`, `accuracy.png`, `frames.png` and,
/// last, `sweep.json`.
pub fn write_roc_outputs(out: &Path, report: &SweepReport) -> Result<(), OutputError> {
    let mk = |p: &Path| {
        std::fs::create_dir_all(p).map_err(|source| OutputError::Io {
            path: p.to_path_buf(),
            source,
        })
    };
    mk(out)?;
    for (i, m) in report.methods.iter().enumerate() {
        let dir = out.join(&m.method);
        mk(&dir)?;
        write(&dir.join("roc.csv"), &roc_csv(m))?;
        write(&dir.join("frames.csv"), &frames_csv(m))?;
        plot::write_method_panels(&dir.join("panels.png"), report, i)?;
    }
    plot::write_roc(&out.join("roc.png"), report)?;
    plot::write_accuracy(&out.join("accuracy.png"), report)?;
    plot::write_frames(&out.join("frames.png"), report)?;
    write(
        &out.join("sweep.json"),
        &(serde_json::to_string_pretty(report)? + "\n"),
    )
}

/// The landing table as CSV.
pub fn landing_csv(s: &LandingSweep) -> String {
    let mut out = format!(
        "{},runs,passed,success_rate,success_ci95_low,success_ci95_high,unsafe_touchdowns,unsafe_rate,refusals,refusal_rate,crashes,landed,mean_time_to_land_s\n",
        s.params.join(",")
    );
    for v in &s.values {
        let point: Vec<String> = v.point.iter().map(|x| num(*x)).collect();
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            point.join(","),
            v.runs,
            v.passed,
            num(v.success_rate),
            num(v.success_ci95[0]),
            num(v.success_ci95[1]),
            v.unsafe_touchdowns,
            num(v.unsafe_rate),
            v.refusals,
            num(v.refusal_rate),
            v.crashes,
            v.landed,
            opt(v.mean_time_to_land_s)
        );
    }
    out
}

/// Writes `landing.csv`, `landing.png` and, last, `landing.json` into `out` (created).
pub fn write_landing_outputs(out: &Path, s: &LandingSweep) -> Result<(), OutputError> {
    std::fs::create_dir_all(out).map_err(|source| OutputError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    write(&out.join("landing.csv"), &landing_csv(s))?;
    plot::write_landing(&out.join("landing.png"), s)?;
    write(
        &out.join("landing.json"),
        &(serde_json::to_string_pretty(s)? + "\n"),
    )
}
