//! `landsim eval DIR`: run detectors over every labelled frame of a folder (the format of
//! `detector::dataset`) and score them against the floor masks and `expect` notes.

use super::{bad_input, Verdict};
use detector::dataset::{self, LabelledFrame};
use detector::realeval::{self, Evaluator, FrameMetrics, MethodSummary, Targets};
use detector::Method;
use std::path::{Path, PathBuf};

/// Arguments of `landsim eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// Folder of labelled frames (each a folder with depth.png, meta.json and a floor mask
    /// or an `expect` note).
    pub dir: PathBuf,
    /// A method of the registry (`landsim detect --help`): forward (the forward-view model,
    /// the default), forward-level, a1 (calibrated on the emptiest frame), a2, a3 (the
    /// thesis's), lz, lz-attitude (frames with a vehicle attitude), vdisp, ransac; or all
    /// (the side-by-side table of every method the frames can feed).
    #[arg(long, default_value = "forward")]
    pub method: String,
    /// Base ground threshold T0, mm, in (0, 10000].
    #[arg(long, default_value_t = 30.0, value_parser = super::args::real(sim::limits::DEPTH_MM))]
    pub threshold: f64,
    /// Where to write eval.json and the overlays (default: no files).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Exit 1 unless the forward-view model (`forward`) meets the targets (`--min-mean-iou`,
    /// `--min-frame-iou`) and no negative frame gets a forbidden verdict.
    #[arg(long)]
    pub check: bool,
    /// The mean floor IoU `--check` requires of `forward` (the goal is 0.6).
    #[arg(long, default_value_t = 0.6, value_parser = super::args::real(super::args::FRACTION))]
    pub min_mean_iou: f64,
    /// The per-frame floor IoU `--check` requires of `forward` on every frame (the goal is
    /// 0.3).
    #[arg(long, default_value_t = 0.3, value_parser = super::args::real(super::args::FRACTION))]
    pub min_frame_iou: f64,
}

#[derive(serde::Serialize)]
struct EvalJson<'a> {
    dataset: String,
    threshold_mm: f64,
    a1_calibrated_on: Option<String>,
    targets: Targets,
    summaries: &'a [MethodSummary],
    frames: &'a [FrameMetrics],
    check_failures: &'a [String],
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.digits$}"))
}

fn load(dir: &Path) -> anyhow::Result<Vec<LabelledFrame>> {
    let paths = dataset::list_frames(dir).map_err(|e| bad_input(e.to_string()))?;
    paths
        .iter()
        .map(|p| dataset::read_frame(p).map_err(|e| bad_input(e.to_string())))
        .collect()
}

/// The method `--check` judges.
const CHECKED: Method = Method::Forward;

/// Runs `landsim eval`.
pub fn run(args: &EvalArgs) -> anyhow::Result<Verdict> {
    let one: Option<Method> = if args.method == "all" {
        None
    } else {
        let m: Method = args
            .method
            .parse()
            .map_err(|e| bad_input(format!("--method: {e} (or all)")))?;
        if matches!(m, Method::A2 | Method::A3) {
            eprintln!(
                "note: {m} is the thesis's {} (it was a2-thesis / a3-thesis); the forward-view model \
                 is forward (roll search) and forward-level",
                m.name().to_uppercase()
            );
        }
        Some(m)
    };
    if let Some(out) = &args.out {
        landsim_files::prepare_output_dir(out)?;
    }
    let frames = load(&args.dir)?;
    let methods = match one {
        Some(m) => vec![m],
        None => realeval::methods_for(&frames),
    };
    let cal = realeval::calibrate_a1(&frames, 5000);
    let mut ev = Evaluator::new(args.threshold, cal.as_ref().map(|c| c.1))
        .map_err(|e| bad_input(e.to_string()))?;
    let mut rows = Vec::new();
    println!(
        "{:<20} {:<13} {:>6} {:>7} {:>7} {:>6} {:>8} {:>6} {:>6} {:>8} {:>8}",
        "frame",
        "method",
        "IoU",
        "recall",
        "obs.pr",
        "valid",
        "rms mm",
        "roll",
        "h m",
        "verdict",
        "ms"
    );
    for m in &methods {
        if m.info().needs_calibration && cal.is_none() {
            println!("{m}: skipped (no labelled frame to calibrate on)");
            continue;
        }
        for f in &frames {
            let (res, met) = ev.run(f, *m)?;
            let verdict = format!("{:?}", met.verdict).to_lowercase();
            let note = match met.expect_met {
                Some(true) => " (expect met)",
                Some(false) => " (EXPECT MISSED)",
                None => "",
            };
            println!(
                "{:<20} {:<13} {:>6} {:>7} {:>7} {:>6.3} {:>8} {:>6.1} {:>6} {:>8} {:>8.1}{note}",
                met.frame,
                m.name(),
                fmt_opt(met.floor_iou, 3),
                fmt_opt(met.floor_recall, 3),
                fmt_opt(met.obstacle_precision, 3),
                met.valid_fraction,
                fmt_opt(met.fit_rms_mm, 1),
                met.roll_deg,
                fmt_opt(met.ground_distance_m, 2),
                verdict,
                met.time_ms
            );
            if let Some(out) = &args.out {
                let png = out.join(format!("{}_{}.png", f.name, m.name()));
                realeval::write_rgb_png(
                    &png,
                    f.width,
                    f.height,
                    &realeval::render_overlay(f, &res.mask),
                )?;
            }
            rows.push(met);
        }
    }
    let summaries: Vec<MethodSummary> = methods
        .iter()
        .map(|&m| realeval::summarise(m, &rows))
        .filter(|s| rows.iter().any(|r| r.method == s.method))
        .collect();
    println!(
        "\n{:<13} {:>9} {:>8} {:<20} {:>8} {:>8} {:>9}",
        "method", "mean IoU", "min IoU", "worst frame", "recall", "obs.pr", "negatives"
    );
    for s in &summaries {
        println!(
            "{:<13} {:>9.3} {:>8.3} {:<20} {:>8.3} {:>8.3} {:>6}/{}",
            s.method.name(),
            s.mean_floor_iou,
            s.min_floor_iou,
            s.worst_frame,
            s.mean_floor_recall,
            s.mean_obstacle_precision,
            s.negatives_met,
            s.negatives
        );
    }
    let targets = Targets {
        mean_floor_iou: args.min_mean_iou,
        min_floor_iou: args.min_frame_iou,
    };
    let mut failures = Vec::new();
    if args.check {
        match summaries.iter().find(|s| s.method == CHECKED) {
            Some(s) => failures = targets.misses(s),
            None => failures.push(format!(
                "--check judges {CHECKED}: run with --method {CHECKED} or all"
            )),
        }
    }
    if let Some(out) = &args.out {
        let json = EvalJson {
            dataset: args.dir.display().to_string(),
            threshold_mm: args.threshold,
            a1_calibrated_on: cal.map(|c| c.0),
            targets,
            summaries: &summaries,
            frames: &rows,
            check_failures: &failures,
        };
        let p = out.join("eval.json");
        landsim_files::write_atomic(&p, (serde_json::to_string_pretty(&json)? + "\n").as_bytes())?;
        println!("wrote {}", p.display());
    }
    if args.check {
        if failures.is_empty() {
            println!(
                "check: {CHECKED} meets mean IoU >= {}, every frame >= {}, negatives not safe",
                targets.mean_floor_iou, targets.min_floor_iou
            );
        } else {
            for f in &failures {
                println!("check FAILED: {f}");
            }
        }
    }
    Ok(Verdict::from_ok(failures.is_empty()))
}
