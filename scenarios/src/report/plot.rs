//! The flight plot: horizontal position and altitude against time, as a PNG.

use crate::runner::trajectory::TrajectorySample;
use landsim_files::png::{write_png, PngKind};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Errors drawing or writing a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plotting backend failed.
    #[error("plotting {path}: {message}")]
    Draw {
        /// The output file.
        path: String,
        /// The backend's message.
        message: String,
    },
    /// The file could not be moved into place.
    #[error("writing {path}: {source}")]
    Io {
        /// The output file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl From<landsim_files::WriteError> for PlotError {
    fn from(e: landsim_files::WriteError) -> Self {
        PlotError::Io {
            path: e.path.display().to_string(),
            source: e.cause,
        }
    }
}

/// Font family name under which the embedded DejaVu Sans is registered.
pub(crate) const FONT: &str = "sans-serif";

/// Registers the embedded font once per process: plots never depend on system fonts.
pub(crate) fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans is a valid TrueType font; registration only fails on corrupt bytes.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

fn draw_err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(0.05);
    (lo - pad, hi + pad)
}

/// What a vertical mark on the flight plot stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkKind {
    /// A companion decision (`companion → …`).
    Decision,
    /// A flight-mode change reported by the autopilot.
    Mode,
    /// A time limit of the scenario's checks.
    Limit,
}

/// A moment marked on the flight plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// What it is.
    pub kind: MarkKind,
}

/// The marks of a run: its companion decisions, its mode changes (autopilot messages that
/// name a mode) and the `time_limit_s` check's limit.
pub fn marks(result: &super::RunResult) -> Vec<Mark> {
    let mut out: Vec<Mark> = result
        .events
        .iter()
        .filter_map(|e| {
            let kind = if e.text.starts_with("companion → ") {
                MarkKind::Decision
            } else if e.text.to_ascii_lowercase().contains("mode") {
                MarkKind::Mode
            } else {
                return None;
            };
            Some(Mark {
                time_s: e.time_s,
                kind,
            })
        })
        .collect();
    out.extend(
        result
            .checks
            .iter()
            .filter(|c| c.name == "time_limit_s")
            .filter_map(|c| c.limit)
            .map(|time_s| Mark {
                time_s,
                kind: MarkKind::Limit,
            }),
    );
    out
}

fn mark_style(kind: MarkKind) -> (RGBColor, &'static str) {
    match kind {
        MarkKind::Decision => (RGBColor(20, 150, 60), "companion decision"),
        MarkKind::Mode => (RGBColor(140, 60, 180), "mode change"),
        MarkKind::Limit => (RGBColor(200, 30, 30), "time limit"),
    }
}

/// Draws x, y and altitude against time into `path` (PNG, 1000×700), written atomically,
/// with a vertical line at each of `marks` (decisions, mode changes, limits).
pub fn write_flight_plot(
    path: &Path,
    title: &str,
    samples: &[TrajectorySample],
    marks: &[Mark],
) -> Result<(), PlotError> {
    ensure_font();
    let t_end = samples.last().map_or(1.0, |s| s.time_s.max(1.0));
    let (w, h) = (1000u32, 700u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let root = root
            .titled(title, (FONT, 22))
            .map_err(|e| draw_err(path, e))?;
        let (upper, lower) = root.split_vertically(330);

        let (lo, hi) = span(
            samples
                .iter()
                .flat_map(|s| [s.position_m[0], s.position_m[1]]),
        );
        let mut chart = ChartBuilder::on(&upper)
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .caption("horizontal position", (FONT, 16))
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc("[m]")
            .label_style((FONT, 13))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        for (axis, colour, label) in [(0usize, &BLUE, "x (east)"), (1, &RED, "y (north)")] {
            chart
                .draw_series(LineSeries::new(
                    samples.iter().map(|s| (s.time_s, s.position_m[axis])),
                    colour,
                ))
                .map_err(|e| draw_err(path, e))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| draw_err(path, e))?;

        let (lo, hi) = span(samples.iter().map(|s| s.position_m[2]));
        let mut chart = ChartBuilder::on(&lower)
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .caption("altitude of the centre of mass", (FONT, 16))
            .build_cartesian_2d(0.0..t_end, lo.min(0.0)..hi)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc("z [m]")
            .label_style((FONT, 13))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|s| (s.time_s, s.position_m[2])),
                &GREEN.mix(0.9),
            ))
            .map_err(|e| draw_err(path, e))?
            .label("altitude")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], GREEN));
        let y_range = (lo.min(0.0), hi);
        for kind in [MarkKind::Decision, MarkKind::Mode, MarkKind::Limit] {
            let (colour, label) = mark_style(kind);
            let times: Vec<f64> = marks
                .iter()
                .filter(|m| m.kind == kind && m.time_s.is_finite() && m.time_s <= t_end)
                .map(|m| m.time_s)
                .collect();
            if times.is_empty() {
                continue;
            }
            chart
                .draw_series(times.iter().map(|&t| {
                    PathElement::new(vec![(t, y_range.0), (t, y_range.1)], colour.mix(0.7))
                }))
                .map_err(|e| draw_err(path, e))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x + 9, y - 6), (x + 9, y + 6)], colour)
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    Ok(write_png(path, w, h, PngKind::Rgb8, &rgb)?)
}
