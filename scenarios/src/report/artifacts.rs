//! Every file of a run's output folder: topdown.png, the companion's decision frames and
//! map.png, trajectory.csv, flight.png and, last, result.json ([`super::write_run`]) — the
//! one writer `landsim run` and `landsim suite` use.

use crate::companion::KeyFrame;
use crate::report;
use crate::runner;
use landsim_files::png::PngKind;
use std::path::Path;

/// Writes topdown.png (with the ground footprint of each decision frame's camera), the
/// companion's decision frames (the raw 16-bit depth PNG, a colour preview with the detector
/// mask and the chosen landing disc drawn in, and the detector mask), the companion's
/// map.png, then trajectory.csv, flight.png and, last, result.json into `dir`: a folder
/// holding `result.json` is complete.
pub fn write_artifacts(
    dir: &Path,
    scene: &sim::scene::Scene,
    output: &runner::RunOutput,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let footprints: Vec<Vec<(f64, f64)>> = output
        .key_views
        .iter()
        .map(|v| {
            let ground = scene.terrain_height_at(v.position_m.x, v.position_m.y);
            v.footprint(ground, sim::kinect::ray::FAR_M)
        })
        .filter(|f| !f.is_empty())
        .collect();
    report::topdown::write_topdown(
        &dir.join("topdown.png"),
        scene,
        &output.samples,
        &report::topdown::Marks {
            landing_point: output.result.landing_point_m,
            touchdown: output.result.touchdown.as_ref().map(|t| t.position_m),
            clearance_m: output.result.touchdown.as_ref().and_then(|t| t.clearance_m),
            footprints: &footprints,
        },
    )
    .map_err(|e| e.to_string())?;
    if let Some(map) = &output.map {
        report::map::write_map_png(&dir.join("map.png"), map)?;
    }
    let disc = output
        .result
        .landing_point_m
        .zip(output.result.landing_disc_radius_m);
    for kf in &output.key_frames {
        let view = output
            .key_views
            .iter()
            .find(|v| v.frame_index == kf.frame_index);
        write_key_frame(dir, kf, view.zip(disc))?;
    }
    report::write_run(dir, &output.result, &output.samples).map_err(|e| e.to_string())?;
    Ok(())
}

/// The decision-frame mask's value for ground (floor), as the dataset's `floor.png`: 255.
pub const MASK_FLOOR: u8 = 255;
/// The decision-frame mask's value for pixels the detector could not classify: 127.
pub const MASK_UNKNOWN: u8 = 127;
/// The decision-frame mask's value for obstacles: 0.
pub const MASK_OBSTACLE: u8 = 0;

/// A detector mask (`detector::mask`: 0 ground, 128 unknown, 255 obstacle) in the polarity of
/// the dataset's `floor.png`: [`MASK_FLOOR`] ground, [`MASK_UNKNOWN`], [`MASK_OBSTACLE`].
pub fn floor_polarity(class: u8) -> u8 {
    match class {
        detector::mask::GROUND => MASK_FLOOR,
        detector::mask::OBSTACLE => MASK_OBSTACLE,
        _ => MASK_UNKNOWN,
    }
}

/// The colour of a depth reading between `near` and `far` mm: blue (near) through green and
/// yellow to red (far); no reading (0) is black.
fn depth_colour(mm: u16, near: u16, far: u16) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [48.0, 18.0, 160.0],
        [30.0, 120.0, 230.0],
        [40.0, 190.0, 110.0],
        [240.0, 220.0, 40.0],
        [210.0, 40.0, 30.0],
    ];
    if mm == 0 {
        return [0, 0, 0];
    }
    let span = f64::from(far.saturating_sub(near).max(1));
    let t = (f64::from(mm.saturating_sub(near)) / span).clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let mut rgb = [0u8; 3];
    for (k, c) in rgb.iter_mut().enumerate() {
        *c = (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    }
    rgb
}

/// Decision-frame previews keep every `PREVIEW_STEP`-th pixel of each row and column: a
/// quarter of the pixels, enough to look at and small enough for a report of many runs.
pub const PREVIEW_STEP: usize = 2;

/// The preview's size for a frame of `width` × `height`.
pub fn preview_size(width: u32, height: u32) -> (u32, u32) {
    let step = PREVIEW_STEP as u32;
    (width.div_ceil(step), height.div_ceil(step))
}

/// An RGB preview of a decision frame at [`preview_size`]: depth in colour over the frame's
/// own range (blue near, red far, black no reading), obstacle pixels of the detector shaded
/// red and unknown ones dimmed.
pub fn preview_rgb(kf: &KeyFrame) -> Vec<u8> {
    let valid = kf.depth_mm.iter().copied().filter(|&d| d > 0);
    let (near, far) = valid.fold((u16::MAX, 0u16), |(lo, hi), d| (lo.min(d), hi.max(d)));
    let (w, h) = (kf.width as usize, kf.height as usize);
    let mut rgb = Vec::with_capacity(kf.depth_mm.len() * 3 / (PREVIEW_STEP * PREVIEW_STEP) + 3);
    let pixels = (0..h)
        .step_by(PREVIEW_STEP)
        .flat_map(|y| (0..w).step_by(PREVIEW_STEP).map(move |x| y * w + x));
    for i in pixels {
        let d = kf.depth_mm.get(i).copied().unwrap_or(0);
        let mut c = depth_colour(d, near, far);
        match kf.mask.get(i).copied() {
            Some(detector::mask::OBSTACLE) => {
                c = [
                    (0.45 * f64::from(c[0]) + 0.55 * 255.0) as u8,
                    (0.45 * f64::from(c[1])) as u8,
                    (0.45 * f64::from(c[2])) as u8,
                ];
            }
            Some(detector::mask::GROUND) | None => {}
            Some(_) => c = c.map(|v| v / 2),
        }
        rgb.extend_from_slice(&c);
    }
    rgb
}

/// Draws the landing disc `(centre, radius)` (world metres) as seen by `view` into `rgb`, a
/// [`preview_rgb`] of `kf`: its rim in green, its centre as a green cross; the parts outside
/// the image are left out.
pub fn draw_disc(
    rgb: &mut [u8],
    kf: &KeyFrame,
    view: &report::view::FrameView,
    (centre, radius): ([f64; 3], f64),
) {
    const GREEN: [u8; 3] = [40, 255, 90];
    let (pw, ph) = preview_size(kf.width, kf.height);
    let step = PREVIEW_STEP as f64;
    let mut put = |u: f64, v: f64| {
        let (x, y) = ((u / step).floor(), (v / step).floor());
        if x >= 0.0 && y >= 0.0 && x < f64::from(pw) && y < f64::from(ph) {
            let i = 3 * (y as usize * pw as usize + x as usize);
            if let Some(px) = rgb.get_mut(i..i + 3) {
                px.copy_from_slice(&GREEN);
            }
        }
    };
    let c = glam::DVec3::from_array(centre);
    const RIM_POINTS: u32 = 360;
    for k in 0..RIM_POINTS {
        let a = f64::from(k) * std::f64::consts::TAU / f64::from(RIM_POINTS);
        let p = c + radius * glam::DVec3::new(a.cos(), a.sin(), 0.0);
        if let Some((u, v)) = view.project(p) {
            put(u, v);
            put(u + step, v);
        }
    }
    if let Some((u, v)) = view.project(c) {
        for d in -4..=4 {
            let d = f64::from(d) * step;
            put(u + d, v);
            put(u, v + d);
        }
    }
}

fn write_key_frame(
    dir: &Path,
    kf: &KeyFrame,
    disc: Option<(&report::view::FrameView, ([f64; 3], f64))>,
) -> Result<(), String> {
    let stem = format!("frame{:05}_{}", kf.frame_index, kf.label);
    write_png(
        &dir.join(format!("{stem}_depth.png")),
        kf.width,
        kf.height,
        PngKind::Gray16,
        &landsim_files::png::gray16_bytes(&kf.depth_mm),
    )?;
    let (pw, ph) = preview_size(kf.width, kf.height);
    let mut preview = preview_rgb(kf);
    if let Some((view, disc)) = disc {
        draw_disc(&mut preview, kf, view, disc);
    }
    write_png(
        &dir.join(format!("{stem}_preview.png")),
        pw,
        ph,
        PngKind::Rgb8,
        &preview,
    )?;
    let mask: Vec<u8> = kf.mask.iter().map(|&m| floor_polarity(m)).collect();
    write_png(
        &dir.join(format!("{stem}_mask.png")),
        kf.width,
        kf.height,
        PngKind::Gray8,
        &mask,
    )
}

pub(crate) fn write_png(
    path: &Path,
    w: u32,
    h: u32,
    kind: PngKind,
    data: &[u8],
) -> Result<(), String> {
    landsim_files::png::write_png(path, w, h, kind, data).map_err(|e| e.to_string())
}
