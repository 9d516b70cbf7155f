//! `landsim detect FRAME.png`: run the ground-plane / landing-zone detector on one depth PNG.

use super::{args, bad_input, Verdict};
use detector::report::DetectReport;
use detector::{io, Attitude, DepthFrame, Detector, DetectorConfig, Intrinsics, Method};
use sim::limits;
use std::path::{Path, PathBuf};

/// Arguments of `landsim detect`.
#[derive(clap::Args, Debug)]
pub struct DetectArgs {
    /// 16-bit grayscale depth PNG (millimetres unless --depth-scale says otherwise).
    pub frame: PathBuf,
    /// A method of the registry (detector::method): a1 (needs --calibration), a2, a3 (the
    /// thesis's A1–A3), lz (down-facing camera, the default), lz-attitude (needs --roll-deg
    /// and --pitch-deg), vdisp, ransac, forward-level, forward (the forward-view model).
    #[arg(long, default_value = "lz", value_parser = parse_method)]
    pub method: Method,
    /// Base ground threshold T0, mm (T(z) = max(T0, 7 mm/m² · z²)), in (0, 10000].
    #[arg(long, default_value_t = 30.0, value_parser = args::real(limits::DEPTH_MM))]
    pub threshold: f64,
    /// Depth units per metre in the PNG (1000 = mm; 5000 for TUM RGB-D), 1 to 100000.
    #[arg(long, default_value_t = 1000.0, value_parser = args::real(args::DEPTH_SCALE))]
    pub depth_scale: f64,
    /// Focal length x, pixels (default 580 scaled to the image width).
    #[arg(long, value_parser = args::real(limits::FOCAL_PX))]
    pub fx: Option<f64>,
    /// Focal length y, pixels (default: fx).
    #[arg(long, value_parser = args::real(limits::FOCAL_PX))]
    pub fy: Option<f64>,
    /// Principal point x, pixels (default: image centre).
    #[arg(long, allow_hyphen_values = true, value_parser = args::real(args::PRINCIPAL_PX))]
    pub cx: Option<f64>,
    /// Principal point y, pixels (default: image centre).
    #[arg(long, allow_hyphen_values = true, value_parser = args::real(args::PRINCIPAL_PX))]
    pub cy: Option<f64>,
    /// Vehicle roll at capture, degrees in [-180, 180], right wing down positive
    /// (lz-attitude).
    #[arg(long, allow_hyphen_values = true, value_parser = args::real(args::ROLL_DEG))]
    pub roll_deg: Option<f64>,
    /// Vehicle pitch at capture, degrees in [-90, 90], nose up positive (lz-attitude).
    #[arg(long, allow_hyphen_values = true, value_parser = args::real(args::PITCH_DEG))]
    pub pitch_deg: Option<f64>,
    /// Camera height above the ground, m, in (0, 1000]: a down-facing view whose largest
    /// plane lies off this height (a table top, a platform, the floor of a drop-off) labels
    /// that plane obstacle and the floor ground (see detector::prior). Default: no prior.
    #[arg(long, allow_hyphen_values = true, value_parser = args::real(limits::SIZE_M))]
    pub height_m: Option<f64>,
    /// Ground-only depth PNG to calibrate A1's reference curve.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Write the mask as an 8-bit PNG: 0 ground, 255 obstacle, 128 unknown.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse().map_err(|e: detector::MethodError| e.to_string())
}

fn load(path: &Path, scale: f64) -> anyhow::Result<io::DepthImage> {
    io::read_depth_png(path, scale).map_err(|e| bad_input(format!("{}: {e}", path.display())))
}

/// Runs `landsim detect`.
pub fn run(args: &DetectArgs) -> anyhow::Result<Verdict> {
    let info = args.method.info();
    let attitude = match (info.needs_attitude, args.roll_deg, args.pitch_deg) {
        (true, Some(r), Some(p)) => Some(Attitude::from_degrees(r, p)),
        (true, _, _) => {
            return Err(bad_input(format!(
                "--method {} needs --roll-deg and --pitch-deg",
                info.name
            )));
        }
        _ => None,
    };
    if args.height_m.is_some() && !info.uses_height_prior {
        return Err(bad_input(format!(
            "--height-m: method {} uses no height prior",
            info.name
        )));
    }
    let img = load(&args.frame, args.depth_scale)?;
    if let Some(out) = &args.out {
        landsim_files::prepare_output_file(out)?;
    }
    let base = Intrinsics::kinect_scaled(img.width, img.height);
    let fx = args.fx.unwrap_or(base.fx);
    let k = Intrinsics {
        fx,
        fy: args.fy.unwrap_or(fx),
        cx: args.cx.unwrap_or(base.cx),
        cy: args.cy.unwrap_or(base.cy),
    };
    let frame = DepthFrame::new(&img.data, img.width, img.height, k)
        .map_err(|e| bad_input(e.to_string()))?;
    let mut config = DetectorConfig::with_method(args.method);
    config.threshold.base_mm = args.threshold;
    if let Some(cal) = &args.calibration {
        let g = load(cal, args.depth_scale)?;
        let gk = Intrinsics {
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
        };
        let gf = DepthFrame::new(&g.data, g.width, g.height, gk)
            .map_err(|e| bad_input(e.to_string()))?;
        let fit = detector::a1::calibrate(&gf, config.max_depth_mm)
            .map_err(|e| bad_input(format!("{}: calibration failed: {e}", cal.display())))?;
        config.calibration = Some(fit.curve);
    }
    let mut det = Detector::new(config)
        .map_err(|e| bad_input(format!("{e} (give --calibration GROUND.png)")))?;
    det.set_camera_height_m(args.height_m);
    let result = match attitude {
        Some(a) => det.detect_with_attitude(&frame, a),
        None => det.detect(&frame),
    };
    if let Some(out) = &args.out {
        io::write_mask_png(out, result.width, result.height, &result.mask)?;
    }
    let report = DetectReport::new(result, args.threshold);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let lp = report.landing_point.map_or("none".to_string(), |p| {
            format!(
                "pixel ({:.0}, {:.0}), clearance {:.2} m",
                p.pixel[0], p.pixel[1], p.clearance_m
            )
        });
        println!(
            "{}: {} ({}); obstacles {}, obstacle fraction {:.3}, valid {:.3}, fit rms {}, roll {:.1}°, flipped {}, landing point {}",
            report.method,
            format!("{:?}", report.verdict).to_lowercase(),
            format!("{:?}", report.reason).to_lowercase(),
            report.obstacles,
            report.obstacle_fraction,
            report.valid_fraction,
            report.fit_rms_mm.map_or("-".to_string(), |e| format!("{e:.1} mm")),
            report.roll_deg,
            report.flipped,
            lp
        );
    }
    Ok(Verdict::from_ok(report.verdict == detector::Verdict::Safe))
}
