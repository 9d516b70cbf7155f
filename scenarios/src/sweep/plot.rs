//! The sweep charts (PNG, embedded font, written under a temporary name and renamed):
//! the thesis's panels (a) ROC, (b) accuracy against threshold and (c) per-frame accuracy
//! with the fit RMS, for all methods together and for each method alone, and the
//! landing-outcome chart.

use super::landing::LandingSweep;
use super::roc::{MethodSweep, SweepReport};
use crate::report::plot::{ensure_font, PlotError, FONT};
use landsim_files::png::{write_png, PngKind};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const COLOURS: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn draw_err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// One line of a chart: its legend, points and colour.
struct Series {
    label: String,
    points: Vec<(f64, f64)>,
    colour: RGBColor,
}

fn finite(points: impl Iterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    points
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect()
}

fn span(values: impl Iterator<Item = f64>, min_width: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, min_width);
    }
    if hi - lo < min_width {
        return (lo - 0.5 * min_width, hi + 0.5 * min_width);
    }
    (lo, hi)
}

struct Axes<'s> {
    caption: &'s str,
    x_desc: &'s str,
    y_desc: &'s str,
    x: (f64, f64),
    y: (f64, f64),
}

fn line_chart(
    area: &Area<'_>,
    path: &Path,
    axes: &Axes<'_>,
    series: &[Series],
    points_too: bool,
) -> Result<(), PlotError> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(axes.caption, (FONT, 17))
        .x_label_area_size(36)
        .y_label_area_size(52)
        .build_cartesian_2d(axes.x.0..axes.x.1, axes.y.0..axes.y.1)
        .map_err(|e| draw_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .label_style((FONT, 13))
        .draw()
        .map_err(|e| draw_err(path, e))?;
    for s in series {
        let c = s.colour;
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
            .map_err(|e| draw_err(path, e))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        if points_too {
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(|e| draw_err(path, e))?;
        }
    }
    if series.is_empty() {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| draw_err(path, e))?;
    Ok(())
}

fn roc_series(methods: &[(usize, &MethodSweep)]) -> Vec<Series> {
    methods
        .iter()
        .map(|&(i, m)| Series {
            label: format!("{} (AUC {:.3})", m.method, m.auc),
            points: finite(m.roc.iter().map(|r| (r.fdr, r.tdr))),
            colour: colour(i),
        })
        .collect()
}

fn accuracy_series(methods: &[(usize, &MethodSweep)]) -> Vec<Series> {
    methods
        .iter()
        .map(|&(i, m)| Series {
            label: format!("{} (best {:.0} mm)", m.method, m.best_threshold_mm),
            points: finite(m.roc.iter().map(|r| (r.threshold_mm, 100.0 * r.accuracy))),
            colour: colour(i),
        })
        .collect()
}

fn frame_series(methods: &[(usize, &MethodSweep)]) -> (Vec<Series>, Vec<Series>) {
    let acc = methods
        .iter()
        .map(|&(i, m)| Series {
            label: format!("{} at {:.0} mm", m.method, m.best_threshold_mm),
            points: finite(
                m.frames
                    .iter()
                    .enumerate()
                    .map(|(k, f)| (k as f64, 100.0 * f.accuracy)),
            ),
            colour: colour(i),
        })
        .collect();
    let rms = methods
        .iter()
        .map(|&(i, m)| Series {
            label: format!("{} fit RMS", m.method),
            points: finite(
                m.frames
                    .iter()
                    .enumerate()
                    .filter_map(|(k, f)| f.fit_rms_mm.map(|r| (k as f64, r))),
            ),
            colour: colour(i),
        })
        .collect();
    (acc, rms)
}

fn panel_a(
    area: &Area<'_>,
    path: &Path,
    methods: &[(usize, &MethodSweep)],
) -> Result<(), PlotError> {
    let mut series = roc_series(methods);
    series.push(Series {
        label: "chance".into(),
        points: vec![(0.0, 0.0), (1.0, 1.0)],
        colour: RGBColor(200, 200, 200),
    });
    line_chart(
        area,
        path,
        &Axes {
            caption: "(a) ROC",
            x_desc: "false detection rate (not-floor called ground)",
            y_desc: "true detection rate",
            x: (0.0, 1.0),
            y: (0.0, 1.0),
        },
        &series,
        true,
    )
}

fn panel_b(
    area: &Area<'_>,
    path: &Path,
    report: &SweepReport,
    methods: &[(usize, &MethodSweep)],
) -> Result<(), PlotError> {
    let series = accuracy_series(methods);
    let x = span(report.thresholds_mm.iter().copied(), 1.0);
    let y = span(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        5.0,
    );
    line_chart(
        area,
        path,
        &Axes {
            caption: "(b) accuracy against threshold",
            x_desc: "threshold T0 [mm]",
            y_desc: "accuracy [%]",
            x,
            y: (y.0.max(0.0), y.1.min(100.0)),
        },
        &series,
        true,
    )
}

fn panel_c(
    area: &Area<'_>,
    path: &Path,
    methods: &[(usize, &MethodSweep)],
) -> Result<(), PlotError> {
    let (acc, mut rms) = frame_series(methods);
    // Methods without a curve fit (A1, V-disparity) have no RMS to draw.
    rms.retain(|s| !s.points.is_empty());
    let n = methods
        .iter()
        .map(|(_, m)| m.frames.len())
        .max()
        .unwrap_or(1) as f64;
    let (upper, lower) = area.split_vertically(area.dim_in_pixel().1 * 55 / 100);
    let y = span(acc.iter().flat_map(|s| s.points.iter().map(|p| p.1)), 5.0);
    line_chart(
        &upper,
        path,
        &Axes {
            caption: "(c) accuracy per frame at the best threshold",
            x_desc: "frame",
            y_desc: "accuracy [%]",
            x: (0.0, (n - 1.0).max(1.0)),
            y: (y.0.max(0.0), y.1.min(100.0)),
        },
        &acc,
        false,
    )?;
    let y = span(rms.iter().flat_map(|s| s.points.iter().map(|p| p.1)), 1.0);
    line_chart(
        &lower,
        path,
        &Axes {
            caption: if rms.is_empty() {
                "curve fit RMS per frame (none: the method reports no fit RMS)"
            } else {
                "curve fit RMS per frame"
            },
            x_desc: "frame",
            y_desc: "fit RMS [mm]",
            x: (0.0, (n - 1.0).max(1.0)),
            y: (0.0, y.1),
        },
        &rms,
        false,
    )
}

fn render(
    path: &Path,
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&Area<'_>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    ensure_font();
    let (w, h) = size;
    let mut rgb = vec![0u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let root = root
            .titled(title, (FONT, 20))
            .map_err(|e| draw_err(path, e))?;
        draw(&root)?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    Ok(write_png(path, w, h, PngKind::Rgb8, &rgb)?)
}

fn indexed(report: &SweepReport) -> Vec<(usize, &MethodSweep)> {
    report.methods.iter().enumerate().collect()
}

/// Panel (a) for every method: `roc.png`.
pub fn write_roc(path: &Path, report: &SweepReport) -> Result<(), PlotError> {
    let title = format!("ROC over {} frames", report.labelled_frames);
    render(path, (900, 800), &title, |a| {
        panel_a(a, path, &indexed(report))
    })
}

/// Panel (b) for every method: `accuracy.png`.
pub fn write_accuracy(path: &Path, report: &SweepReport) -> Result<(), PlotError> {
    let title = format!("mean accuracy over {} frames", report.labelled_frames);
    render(path, (1000, 700), &title, |a| {
        panel_b(a, path, report, &indexed(report))
    })
}

/// Panel (c) for every method: `frames.png`.
pub fn write_frames(path: &Path, report: &SweepReport) -> Result<(), PlotError> {
    render(path, (1200, 800), "per-frame accuracy and fit RMS", |a| {
        panel_c(a, path, &indexed(report))
    })
}

/// The three panels of method `index` side by side (the thesis's figure layout).
pub fn write_method_panels(
    path: &Path,
    report: &SweepReport,
    index: usize,
) -> Result<(), PlotError> {
    let Some(m) = report.methods.get(index) else {
        return Ok(());
    };
    let one = [(index, m)];
    let title = format!(
        "{}: AUC {:.3}, best accuracy {:.1} % at T0 = {:.0} mm",
        m.method,
        m.auc,
        100.0 * m.best_accuracy,
        m.best_threshold_mm
    );
    render(path, (1800, 600), &title, |root| {
        let areas = root.split_evenly((1, 3));
        panel_a(&areas[0], path, &one)?;
        panel_b(&areas[1], path, report, &one)?;
        panel_c(&areas[2], path, &one)
    })
}

/// The landing-outcome chart: for one parameter, success, unsafe-touchdown and refusal rates
/// against its value (upper) and the mean time to land (lower); for two, a heat map of the
/// success rate over the grid, each cell labelled with its rate and unsafe count.
pub fn write_landing(path: &Path, sweep: &LandingSweep) -> Result<(), PlotError> {
    if sweep.params.len() == 2 {
        return write_heat_map(path, sweep);
    }
    let title = format!(
        "landing outcomes against {} ({} scenarios x {} seeds)",
        sweep.param,
        sweep.scenarios.len(),
        sweep.seeds
    );
    let xs: Vec<f64> = sweep.values.iter().map(|v| v.value).collect();
    let x = span(xs.iter().copied(), 1.0);
    let rate = |f: fn(&super::landing::ValueSummary) -> f64| -> Vec<(f64, f64)> {
        finite(sweep.values.iter().map(|v| (v.value, 100.0 * f(v))))
    };
    let rates = vec![
        Series {
            label: "success (all checks pass)".into(),
            points: rate(|v| v.success_rate),
            colour: colour(2),
        },
        Series {
            label: "unsafe touchdown".into(),
            points: rate(|v| v.unsafe_rate),
            colour: colour(1),
        },
        Series {
            label: "refusal (fallback taken)".into(),
            points: rate(|v| v.refusal_rate),
            colour: colour(3),
        },
    ];
    let times = vec![Series {
        label: "mean time to touchdown".into(),
        points: finite(
            sweep
                .values
                .iter()
                .filter_map(|v| v.mean_time_to_land_s.map(|t| (v.value, t))),
        ),
        colour: colour(0),
    }];
    render(path, (1000, 800), &title, |root| {
        let (upper, lower) = root.split_vertically(430);
        line_chart(
            &upper,
            path,
            &Axes {
                caption: "rates",
                x_desc: &sweep.param,
                y_desc: "runs [%]",
                x,
                y: (0.0, 105.0),
            },
            &rates,
            true,
        )?;
        let y = span(times[0].points.iter().map(|p| p.1), 1.0);
        line_chart(
            &lower,
            path,
            &Axes {
                caption: "time to land",
                x_desc: &sweep.param,
                y_desc: "touchdown time [s]",
                x,
                y: (0.0, y.1 * 1.1),
            },
            &times,
            true,
        )
    })
}

/// Red (0) through yellow to green (1).
fn rate_colour(rate: f64) -> RGBColor {
    let r = rate.clamp(0.0, 1.0);
    let (lo, mid, hi) = (
        (215.0, 48.0, 39.0),
        (254.0, 224.0, 139.0),
        (26.0, 152.0, 80.0),
    );
    let lerp = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        RGBColor(
            (a.0 + t * (b.0 - a.0)) as u8,
            (a.1 + t * (b.1 - a.1)) as u8,
            (a.2 + t * (b.2 - a.2)) as u8,
        )
    };
    if r < 0.5 {
        lerp(lo, mid, 2.0 * r)
    } else {
        lerp(mid, hi, 2.0 * r - 1.0)
    }
}

/// The two-parameter chart: a cell per grid point coloured by its success rate.
fn write_heat_map(path: &Path, sweep: &LandingSweep) -> Result<(), PlotError> {
    let title = format!(
        "success rate over {} ({} scenarios x {} seeds)",
        sweep.param,
        sweep.scenarios.len(),
        sweep.seeds
    );
    let mut xs: Vec<f64> = sweep
        .values
        .iter()
        .filter_map(|v| v.point.first().copied())
        .collect();
    let mut ys: Vec<f64> = sweep
        .values
        .iter()
        .filter_map(|v| v.point.get(1).copied())
        .collect();
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let (nx, ny) = (xs.len().max(1), ys.len().max(1));
    render(path, (1000, 800), &title, |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
            .map_err(|e| draw_err(path, e))?;
        let label = |values: &[f64], t: f64| {
            values
                .get(t.floor() as usize)
                .map_or(String::new(), |v| format!("{v}"))
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(nx.min(20))
            .y_labels(ny.min(20))
            .x_label_formatter(&|t| label(&xs, *t))
            .y_label_formatter(&|t| label(&ys, *t))
            .x_desc(sweep.params[0].as_str())
            .y_desc(sweep.params[1].as_str())
            .label_style((FONT, 13))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        for v in &sweep.values {
            let (Some(x), Some(y)) = (v.point.first(), v.point.get(1)) else {
                continue;
            };
            let i = xs.iter().position(|a| a == x).unwrap_or(0) as f64;
            let j = ys.iter().position(|b| b == y).unwrap_or(0) as f64;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(i, j), (i + 1.0, j + 1.0)],
                    rate_colour(v.success_rate).filled(),
                )))
                .map_err(|e| draw_err(path, e))?;
            let text = format!(
                "{:.0}% ({:.0}-{:.0})",
                100.0 * v.success_rate,
                100.0 * v.success_ci95[0],
                100.0 * v.success_ci95[1]
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (i + 0.08, j + 0.6),
                    (FONT, 13).into_font().color(&BLACK),
                )))
                .map_err(|e| draw_err(path, e))?;
            if v.unsafe_touchdowns > 0 {
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{} unsafe", v.unsafe_touchdowns),
                        (i + 0.08, j + 0.3),
                        (FONT, 12).into_font().color(&BLACK),
                    )))
                    .map_err(|e| draw_err(path, e))?;
            }
        }
        Ok(())
    })
}
