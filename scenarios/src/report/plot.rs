//! The flight plot: horizontal position and altitude against time, as a PNG.

use crate::runner::trajectory::TrajectorySample;
use landsim_files::{temp_path_keeping_extension, TempPath};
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

/// Draws x, y and altitude against time into `path` (PNG, 1000×700), written atomically.
pub fn write_flight_plot(
    path: &Path,
    title: &str,
    samples: &[TrajectorySample],
) -> Result<(), PlotError> {
    ensure_font();
    // Removed on every early return below (declared before the backend, so dropped after it).
    let temp = TempPath::new(temp_path_keeping_extension(path));
    let t_end = samples.last().map_or(1.0, |s| s.time_s.max(1.0));
    {
        let root = BitMapBackend::new(temp.path(), (1000, 700)).into_drawing_area();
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
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    Ok(temp.persist(path)?)
}
