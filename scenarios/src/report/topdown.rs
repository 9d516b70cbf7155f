//! The top-down picture of a run: obstacle footprints, drop-offs, sunlit patches, the flown
//! track, the companion's chosen landing point and the touchdown.

use super::plot::{ensure_font, PlotError, FONT};
use crate::runner::trajectory::TrajectorySample;
use landsim_files::png::{write_png, PngKind};
use plotters::prelude::*;
use sim::scene::{rotation_from_rpy_deg, Scene, Shape};
use std::path::Path;

/// The footprint outline of an obstacle in world (x, y): its local bounding box corners
/// rotated into the world, or a circle for round shapes.
fn footprint(shape: &Shape) -> Vec<(f64, f64)> {
    let c = shape.center();
    let r = rotation_from_rpy_deg(shape.rpy_deg());
    let corners = |hx: f64, hy: f64| -> Vec<(f64, f64)> {
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)]
            .iter()
            .map(|&(x, y)| {
                (
                    c[0] + r[0][0] * x + r[0][1] * y,
                    c[1] + r[1][0] * x + r[1][1] * y,
                )
            })
            .collect()
    };
    let circle = |radius: f64| -> Vec<(f64, f64)> {
        (0..=36)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 36.0;
                (c[0] + radius * a.cos(), c[1] + radius * a.sin())
            })
            .collect()
    };
    match shape {
        Shape::Box { size_m, .. } | Shape::Ramp { size_m, .. } => {
            corners(0.5 * size_m[0], 0.5 * size_m[1])
        }
        Shape::Cylinder {
            radius_m, length_m, ..
        } => {
            // A lying cylinder shows as a rectangle along its axis.
            if r[2][2].abs() > 0.7 {
                circle(*radius_m)
            } else {
                corners(*radius_m, *radius_m)
                    .into_iter()
                    .chain(corners(0.5 * length_m, *radius_m))
                    .collect()
            }
        }
        Shape::Cone { radius_m, .. } => circle(*radius_m),
        Shape::Mesh { .. } => circle(shape.bounding_radius()),
    }
}

fn rect(center: [f64; 2], size: [f64; 2], yaw_deg: f64) -> Vec<(f64, f64)> {
    let (s, c) = yaw_deg.to_radians().sin_cos();
    let (hx, hy) = (0.5 * size[0], 0.5 * size[1]);
    [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)]
        .iter()
        .map(|&(x, y)| (center[0] + c * x - s * y, center[1] + s * x + c * y))
        .collect()
}

/// The share of the view's height above the scene kept free for the legend.
const LEGEND_BAND: f64 = 0.2;

/// What the top-down view marks besides the scene and the track.
#[derive(Debug, Clone, Copy, Default)]
pub struct Marks<'a> {
    /// The companion's chosen landing point, world metres.
    pub landing_point: Option<[f64; 3]>,
    /// The touchdown point, world metres.
    pub touchdown: Option<[f64; 3]>,
    /// The touchdown's clearance, metres: a circle around the touchdown.
    pub clearance_m: Option<f64>,
    /// Ground outlines (world x, y, closed) of the camera's view in the decision frames
    /// ([`crate::report::view::FrameView::footprint`]).
    pub footprints: &'a [Vec<(f64, f64)>],
}

/// Draws the top-down view into `path` (PNG, 800×960: the top band holds the legend, clear
/// of the scene), written atomically, with `marks`.
pub fn write_topdown(
    path: &Path,
    scene: &Scene,
    samples: &[TrajectorySample],
    marks: &Marks<'_>,
) -> Result<(), PlotError> {
    let Marks {
        landing_point,
        touchdown,
        clearance_m,
        footprints,
    } = *marks;
    ensure_font();
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let obstacles: Vec<Vec<(f64, f64)>> = scene
        .obstacles
        .iter()
        .map(|o| footprint(&o.shape))
        .collect();
    let pits: Vec<Vec<(f64, f64)>> = scene
        .pits
        .iter()
        .map(|p| rect(p.center_m, p.size_m, p.yaw_deg))
        .collect();
    let suns: Vec<Vec<(f64, f64)>> = scene
        .sun_patches
        .iter()
        .map(|p| rect(p.center_m, p.size_m, p.yaw_deg))
        .collect();
    // Frame the track and everything near it, square, with a margin.
    let mut pts: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| (s.position_m[0], s.position_m[1]))
        .collect();
    pts.extend(obstacles.iter().flatten().copied());
    let (mut x0, mut x1, mut y0, mut y1) = (-1.0f64, 1.0f64, -1.0f64, 1.0f64);
    for &(x, y) in &pts {
        if x.is_finite() && y.is_finite() && x.abs() < 50.0 && y.abs() < 50.0 {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let half = 0.5 * (x1 - x0).max(y1 - y0) + 0.5;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (w, h) = (800u32, (800.0 * (1.0 + LEGEND_BAND)) as u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .margin(15)
            .caption("top-down view (world x east, y north)", (FONT, 18))
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(
                (cx - half)..(cx + half),
                (cy - half)..(cy + half + 2.0 * LEGEND_BAND * half),
            )
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .label_style((FONT, 13))
            .draw()
            .map_err(|e| err(&e))?;
        let sun = RGBColor(250, 220, 80).mix(0.35);
        for poly in &suns {
            chart
                .draw_series(std::iter::once(Polygon::new(poly.clone(), sun.filled())))
                .map_err(|e| err(&e))?;
        }
        for poly in &pits {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    poly.clone(),
                    BLACK.mix(0.25).filled(),
                )))
                .map_err(|e| err(&e))?;
        }
        for poly in &obstacles {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    poly.clone(),
                    RGBColor(200, 60, 40).mix(0.5).filled(),
                )))
                .map_err(|e| err(&e))?;
        }
        // Footprints: vertices kept inside the scene's view (a ray near the horizon lands
        // far away), outlined thinly under the track.
        let (vx0, vx1) = (cx - half, cx + half);
        let (vy0, vy1) = (cy - half, cy + half);
        let violet = RGBColor(120, 60, 200);
        for (i, poly) in footprints.iter().enumerate() {
            let clamped: Vec<(f64, f64)> = poly
                .iter()
                .map(|&(x, y)| (x.clamp(vx0, vx1), y.clamp(vy0, vy1)))
                .collect();
            let series = chart
                .draw_series(std::iter::once(PathElement::new(
                    clamped,
                    violet.mix(0.7).stroke_width(1),
                )))
                .map_err(|e| err(&e))?;
            if i == 0 {
                series
                    .label("camera footprints (decision frames)")
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], violet));
            }
        }
        chart
            .draw_series(LineSeries::new(pts_track(samples), BLUE.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label("track")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE));
        if let Some(p) = landing_point {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (p[0], p[1]),
                    8,
                    GREEN.stroke_width(3),
                )))
                .map_err(|e| err(&e))?
                .label("chosen landing point")
                .legend(|(x, y)| Circle::new((x + 9, y), 5, GREEN.stroke_width(2)));
        }
        if let (Some(t), Some(c)) = (touchdown, clearance_m) {
            let ring: Vec<(f64, f64)> = (0..=72)
                .map(|k| {
                    let a = f64::from(k) * std::f64::consts::TAU / 72.0;
                    (t[0] + c * a.cos(), t[1] + c * a.sin())
                })
                .collect();
            let amber = RGBColor(230, 140, 0);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    ring,
                    amber.stroke_width(2),
                )))
                .map_err(|e| err(&e))?
                .label(format!("clearance {c:.2} m"))
                .legend(move |(x, y)| Circle::new((x + 9, y), 5, amber.stroke_width(2)));
        }
        if let Some(t) = touchdown {
            chart
                .draw_series(std::iter::once(Cross::new(
                    (t[0], t[1]),
                    9,
                    BLACK.stroke_width(3),
                )))
                .map_err(|e| err(&e))?
                .label("touchdown")
                .legend(|(x, y)| Cross::new((x + 9, y), 5, BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(write_png(path, w, h, PngKind::Rgb8, &rgb)?)
}

fn pts_track(samples: &[TrajectorySample]) -> Vec<(f64, f64)> {
    samples
        .iter()
        .map(|s| (s.position_m[0], s.position_m[1]))
        .collect()
}
