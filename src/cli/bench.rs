//! `landsim bench [--json] [--repeats N]`: how fast each part runs on this machine.
//!
//! Every figure is the median of `--repeats` timed repetitions after one warm-up, on one
//! thread, except the scenario library, which is timed once across all cores as `landsim
//! suite` runs it. Wall-clock timing lives here and in the criterion benches only — never in
//! tests.

use super::Verdict;
use anyhow::Context;
use autopilot_shim::Mode;
use scenarios::camera_link;
use scenarios::format::{self, Scenario};
use scenarios::runner::{self, RunOptions, VehicleSim};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `landsim bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Print the figures as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Timed repetitions per figure (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = super::args::repeats())]
    pub repeats: usize,
    /// Scenario flown by the closed-loop figures.
    #[arg(long, default_value = "scenarios/scenes/land_10m.toml")]
    pub scenario: PathBuf,
    /// Scenario flown by the closed loop with the camera and the companion.
    #[arg(long, default_value = "scenarios/scenes/desk_edge.toml")]
    pub camera_scenario: PathBuf,
    /// Scenario library timed as a whole (every scenario × 1 seed, in parallel on all cores).
    #[arg(long, default_value = "scenarios/scenes")]
    pub library: PathBuf,
    /// Depth renderer for the camera figures: gpu, cpu or auto.
    #[arg(long, default_value = "auto")]
    pub renderer: String,
    /// Measure only the camera link figures (frame delivery over Zenoh).
    #[arg(long)]
    pub camera_link_only: bool,
    /// Procedural generators whose worlds the draw-and-judge figure times.
    #[arg(long, default_value = "scenarios/procedural")]
    pub procedural: PathBuf,
    /// Measure only the procedural world figure (draw the tables, run the oracle).
    #[arg(long)]
    pub procedural_only: bool,
}

/// One measured figure.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    /// What was measured.
    pub name: String,
    /// The median value.
    pub value: f64,
    /// Its unit.
    pub unit: String,
    /// The target, in the same unit, if it has one.
    pub target: Option<f64>,
    /// Whether larger values are better (rates) or smaller (times).
    pub higher_is_better: bool,
    /// Notes: what exactly ran.
    pub note: String,
}

impl Figure {
    fn meets_target(&self) -> Option<bool> {
        self.target.map(|t| {
            if self.higher_is_better {
                self.value >= t
            } else {
                self.value <= t
            }
        })
    }
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// CPU model and core count of this machine.
    pub machine: String,
    /// landsim version.
    pub landsim_version: String,
    /// Repetitions per figure.
    pub repeats: usize,
    /// The figures.
    pub figures: Vec<Figure>,
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

/// Runs `work` once to warm up, then `repeats` times, returning the median of what it returns.
fn measure(repeats: usize, mut work: impl FnMut() -> anyhow::Result<f64>) -> anyhow::Result<f64> {
    work()?;
    let mut values = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        values.push(work()?);
    }
    Ok(median(values))
}

fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model}, {cores} cores")
}

/// Physics steps per second of the plant alone, in free flight with constant actuators.
fn physics_steps_per_s(scenario: &Scenario) -> anyhow::Result<f64> {
    let file = &scenario.file;
    let mut config = format::plant_config(file);
    config.start_position_m[2] = 50.0;
    let mut plant = sim::plant::Plant::new(&file.world.scene(), &config, file.seed)
        .map_err(|e| anyhow::anyhow!("plant: {e}"))?;
    let steps = 12_000u64;
    let start = Instant::now();
    for _ in 0..steps {
        plant.step([0.75; 4]);
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// Real-time factor of the closed loop driven directly (no MAVLink link): arm, take off to
/// 10 m, LAND, until disarmed or 60 s.
fn closed_loop_direct_rtf(scenario: &Scenario) -> anyhow::Result<f64> {
    let mut vehicle = VehicleSim::new(scenario, scenario.file.seed)?;
    let mut phase = 0u8;
    let start = Instant::now();
    let end_s = 60.0;
    while vehicle.time_s() < end_s {
        vehicle.step(|ap, now| -> anyhow::Result<()> {
            // The same script as the scenario's mission, as direct calls.
            match phase {
                0 if now >= 1.0 && ap.set_mode(Mode::Guided).is_ok() && ap.arm(false).is_ok() => {
                    phase = 1;
                }
                1 if ap.takeoff(10.0).is_ok() => phase = 2,
                2 if ap.status().position.z > 9.5 => {
                    let _ = ap.set_mode(Mode::Land);
                    phase = 3;
                }
                _ => {}
            }
            Ok(())
        })?;
        if phase == 3 && !vehicle.autopilot().armed() {
            break;
        }
    }
    Ok(vehicle.time_s() / start.elapsed().as_secs_f64())
}

/// Real-time factor of the full scenario run: mission script over the in-process MAVLink link.
fn closed_loop_link_rtf(scenario: &Scenario) -> anyhow::Result<f64> {
    let out = runner::run(scenario, &RunOptions::default())?;
    Ok(out.result.real_time_factor)
}

/// Wall seconds to fly every scenario of `dir` once (seed index 0), in parallel as
/// `landsim suite` does, and how many runs that was. Artifacts go to a scratch folder that is
/// removed afterwards.
fn library_wall_s(
    dir: &Path,
    renderer: sim::kinect::RendererChoice,
) -> anyhow::Result<(f64, usize)> {
    use rayon::prelude::*;
    let files = scenarios::suite::discover(dir)
        .map_err(|e| super::bad_input(format!("{}: cannot read the folder: {e}", dir.display())))?;
    let jobs = scenarios::suite::jobs(&files, 1).map_err(|e| super::bad_input(e.to_string()))?;
    let out = std::env::temp_dir().join(format!("landsim-bench-library-{}", std::process::id()));
    let start = Instant::now();
    let entries: Vec<_> = jobs
        .par_iter()
        .map(|job| scenarios::suite::run_job(job, &out, renderer, false))
        .collect();
    let wall = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    if let Some(bad) = entries.iter().find(|e| !e.passed) {
        eprintln!(
            "bench: {} did not pass ({}); the time still counts",
            bad.scenario,
            bad.failure.as_deref().unwrap_or("check failed")
        );
    }
    Ok((wall, entries.len()))
}

/// Seeds per generator the procedural figure draws and judges.
const PROCEDURAL_SEEDS: u64 = 50;

/// Milliseconds to draw each world of every generator in `dir` (seeds 1 to
/// [`PROCEDURAL_SEEDS`]) and judge it with the oracle as a run's end does (largest discs,
/// the verdict of a touchdown at the search centre): one entry per world.
fn procedural_world_ms(dir: &Path) -> anyhow::Result<Vec<f64>> {
    use scenarios::procedural::{Happened, OracleSetup};
    let files = scenarios::suite::discover(dir)
        .map_err(|e| super::bad_input(format!("{}: cannot read the folder: {e}", dir.display())))?;
    let mut times = Vec::new();
    for path in files {
        let scenario = load_scenario(&path)?;
        for seed in 1..=PROCEDURAL_SEEDS {
            let start = Instant::now();
            let world = scenario
                .resolved(seed)
                .map_err(|e| super::bad_input(e.to_string()))?;
            let setup = OracleSetup::of(&world.file).ok_or_else(|| {
                super::bad_input(format!(
                    "{}: no [companion], so no search area to judge",
                    path.display()
                ))
            })?;
            let seen = Happened {
                crashed: false,
                used_fallback: false,
                touchdown: Some((setup.oracle.area().center_m, true)),
            };
            std::hint::black_box(setup.judge(&seen));
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    if times.is_empty() {
        return Err(super::bad_input(format!(
            "{}: no scenario files (*.toml)",
            dir.display()
        )));
    }
    Ok(times)
}

/// The draw-and-judge figures of the generators in `dir`: the median world and the worst
/// world, each the median over `r` passes.
fn procedural_figures(dir: &Path, r: usize, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
    let mut worlds = 0;
    let mut worst = Vec::new();
    let typical = measure(r, || {
        let times = procedural_world_ms(dir)?;
        worlds = times.len();
        worst.push(times.iter().copied().fold(0.0, f64::max));
        Ok(median(times))
    })?;
    let note = format!(
        "{}: {worlds} worlds (every generator × seeds 1–{PROCEDURAL_SEEDS}): resolve the tables, build the oracle, largest discs and verdict; one thread",
        dir.display()
    );
    figures.push(figure(
        "procedural world: draw + judge, median",
        typical,
        "ms/world",
        Some(5.0),
        false,
        note.clone(),
    ));
    figures.push(figure(
        "procedural world: draw + judge, worst",
        median(worst[1..].to_vec()), // the first pass is the warm-up
        "ms/world",
        Some(5.0),
        false,
        note,
    ));
    Ok(())
}

/// Obstacle counts the camera figures are also measured over (besides the scenario's own).
const SCATTERED: [usize; 2] = [100, 1000];
/// Half-width of the square the extra obstacles are scattered over, metres.
const SCATTER_HALF_WIDTH_M: f64 = 20.0;
/// Seed of the scatter (the same obstacles every run).
const SCATTER_SEED: u64 = 17;

/// `scenario` with `n` small obstacles of every kind added ([`sim::scene::scattered_obstacles`]),
/// seeded, over a 40 m square about the search centre but outside a disc that holds the start
/// position and the search area's 2.5 m about the centre, so that the flight stays the same.
/// Returns the scenario and the clear radius.
fn with_scattered(scenario: &Scenario, n: usize) -> (Scenario, f64) {
    let mut s = scenario.clone();
    let start = s.file.vehicle.start_position_m;
    let center = s
        .file
        .companion
        .as_ref()
        .and_then(|c| c.search_center_m)
        .unwrap_or([start[0], start[1]]);
    let clear = 2.5 + (start[0] - center[0]).hypot(start[1] - center[1]);
    s.file
        .world
        .obstacles
        .extend(sim::scene::scattered_obstacles(
            n,
            SCATTER_SEED,
            center,
            clear,
            SCATTER_HALF_WIDTH_M,
        ));
    (s, clear)
}

/// Milliseconds per depth frame (render + readback + error model) at 640×480, hovering 2 m
/// over a cluttered floor with `extra` more obstacles scattered around it (some in view): the
/// median of 60 frames, each timed alone, after 5 untimed ones (the median, not the mean, so
/// that a burst of load from elsewhere on a shared machine does not decide the figure).
fn kinect_frame_ms(renderer: &str, ideal: bool, extra: usize) -> anyhow::Result<(f64, String)> {
    let mut kinect = bench_kinect(renderer, ideal, extra)?;
    let name = kinect.renderer_name();
    let position = glam::DVec3::new(0.0, 0.0, 2.0);
    // Steady state: the first frames pay one-off costs (the software rasteriser compiles its
    // shaders at the first draw, buffers are first touched), so they are not timed.
    let (warm_up, frames) = (5, 60);
    let mut shoot = |k: usize| {
        let attitude = glam::DQuat::from_rotation_x(0.02 * (k as f64).sin());
        kinect.capture_now(position, attitude, k as f64 / 30.0);
    };
    (0..warm_up).for_each(&mut shoot);
    let times: Vec<f64> = (warm_up..warm_up + frames)
        .map(|k| {
            let start = Instant::now();
            shoot(k);
            1e3 * start.elapsed().as_secs_f64()
        })
        .collect();
    Ok((median(times), name))
}

/// The Kinect (640×480 defaults) of the depth-frame figures over six boxes and `extra`
/// scattered obstacles.
fn bench_kinect(renderer: &str, ideal: bool, extra: usize) -> anyhow::Result<sim::kinect::Kinect> {
    use sim::scene::{Material, Obstacle, Scene, Shape};
    let mut scene = Scene::default();
    for i in 0..6 {
        let x = -1.5 + 0.6 * i as f64;
        scene.obstacles.push(Obstacle {
            name: None,
            material: if i % 2 == 0 {
                Material::Diffuse
            } else {
                Material::Specular
            },
            shape: Shape::Box {
                center_m: [x, 0.4 * (i as f64 - 2.5), 0.2],
                size_m: [0.3, 0.4, 0.4],
                rpy_deg: [0.0, 0.0, 15.0 * i as f64],
            },
        });
    }
    scene.obstacles.extend(sim::scene::scattered_obstacles(
        extra,
        SCATTER_SEED,
        [0.0, 0.0],
        0.0,
        SCATTER_HALF_WIDTH_M,
    ));
    let mut config = sim::kinect::KinectConfig::default();
    if ideal {
        config = config.into_ideal();
    }
    let choice: sim::kinect::RendererChoice = renderer
        .parse()
        .map_err(|e| super::bad_input(format!("--renderer: {e}")))?;
    sim::kinect::Kinect::new(&scene, &config, choice, 1)
        .map_err(|e| anyhow::anyhow!("depth camera: {e}"))
}

/// A free loopback port for the camera link figures.
fn free_port() -> anyhow::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

/// A 640×480 frame rendered with the full error model, as the camera link publishes it.
fn link_frame(
    kinect: &mut sim::kinect::Kinect,
    k: u64,
) -> (camera_link::wire::DepthHeader, Vec<u16>) {
    let attitude = glam::DQuat::from_rotation_x(0.02 * (k as f64).sin());
    let (f, _) = kinect.capture_now(glam::DVec3::new(0.0, 0.0, 2.0), attitude, k as f64 / 30.0);
    let time_us = (f.capture_time_s * 1e6) as u64;
    let header = camera_link::wire::DepthHeader {
        delivery_seq: k,
        frame_index: k,
        capture_time_us: time_us,
        delivery_time_us: time_us,
        width: f.width,
        height: f.height,
        fx: f.intrinsics.fx,
        fy: f.intrinsics.fy,
        cx: f.intrinsics.cx,
        cy: f.intrinsics.cy,
        depth_unit_m: camera_link::wire::DEPTH_UNIT_M,
        flags: 0,
    };
    (header, f.depth_mm.clone())
}

/// Renders frame `k` and publishes it; the moment of publication (after the render).
fn publish_link_frame(
    server: &mut camera_link::CameraServer,
    kinect: &mut sim::kinect::Kinect,
    k: u64,
    truth: &camera_link::wire::TruthPose,
) -> anyhow::Result<Instant> {
    let (header, image) = link_frame(kinect, k);
    let start = Instant::now();
    server.publish(&camera_link::Delivery {
        header,
        depth: &image,
        truth,
    })?;
    Ok(start)
}

const LINK_FRAMES: (u64, u64) = (5, 60);

/// The truth pose sent with every benchmark frame: a camera at the origin, level.
fn still_truth() -> camera_link::wire::TruthPose {
    camera_link::wire::TruthPose {
        delivery_seq: 0,
        frame_index: 0,
        capture_time_us: 0,
        camera_position_m: [0.0; 3],
        camera_orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
        vehicle_position_m: [0.0; 3],
    }
}

/// Median ms from a rendered 640×480 frame to the same frame decoded by a Rust subscriber
/// in this process (encode, Zenoh over TCP loopback, decode).
fn camera_link_rust_ms(renderer: &str) -> anyhow::Result<f64> {
    let endpoint = camera_link::Endpoint::parse(&format!("tcp/127.0.0.1:{}", free_port()?))?;
    let mut server = camera_link::CameraServer::open(&endpoint, "bench", true)?;
    let client = camera_link::CameraClient::connect(&endpoint, "bench", "rust")?;
    let mut kinect = bench_kinect(renderer, false, 0)?;
    let truth = still_truth();
    let mut depth = Vec::new();
    let mut times = Vec::new();
    let (warm_up, frames) = LINK_FRAMES;
    // The subscription takes a moment to reach the publisher: frames until the first arrives.
    let deadline = Instant::now() + std::time::Duration::from_secs(10);
    for k in 0..warm_up + frames {
        let start = publish_link_frame(&mut server, &mut kinect, k, &truth)?;
        let got = client.next_frame(std::time::Duration::from_millis(500), &mut depth);
        let ms = 1e3 * start.elapsed().as_secs_f64();
        match got {
            Some(Ok(h)) if h.delivery_seq == k => {
                if k >= warm_up {
                    times.push(ms);
                }
            }
            Some(Err(e)) => anyhow::bail!("camera link bench: {e}"),
            _ if Instant::now() < deadline => {}
            _ => anyhow::bail!("camera link bench: the subscriber got no frame"),
        }
    }
    Ok(median(times))
}

/// Median ms from a rendered 640×480 frame published to a Python companion
/// (`landsim_client`) until its ack is back: an upper bound of render → Python subscriber.
/// `None` when python3 with landsim_client is not there.
fn camera_link_python_ms(renderer: &str) -> anyhow::Result<Option<f64>> {
    const SCRIPT: &str = concat!(
        "import sys\n",
        "from landsim_client import Camera\n",
        "with Camera(sys.argv[1], vehicle='bench', name='py') as c:\n",
        "    c.register()\n",
        "    while (f := c.next(timeout=5)) is not None:\n",
        "        c.ack(f)\n",
    );
    let endpoint = camera_link::Endpoint::parse(&format!("tcp/127.0.0.1:{}", free_port()?))?;
    let mut server = camera_link::CameraServer::open(&endpoint, "bench", true)?;
    let Ok(mut child) = std::process::Command::new("python3")
        .args(["-c", SCRIPT, &endpoint.to_string()])
        .stderr(std::process::Stdio::null())
        .spawn()
    else {
        return Ok(None);
    };
    let registered = !server
        .wait_for_companions(1, Instant::now() + std::time::Duration::from_secs(15))
        .is_empty();
    let result = (|| {
        if !registered {
            return Ok(None);
        }
        let mut kinect = bench_kinect(renderer, false, 0)?;
        let truth = still_truth();
        let (warm_up, frames) = LINK_FRAMES;
        let mut times = Vec::new();
        for k in 0..warm_up + frames {
            let start = publish_link_frame(&mut server, &mut kinect, k, &truth)?;
            let deadline = start + std::time::Duration::from_secs(5);
            loop {
                match server.next_ack(deadline) {
                    Some((_, Ok(a))) if a.delivery_seq == k => break,
                    Some(_) => {}
                    None => anyhow::bail!("camera link bench: no ack from Python"),
                }
            }
            if k >= warm_up {
                times.push(1e3 * start.elapsed().as_secs_f64());
            }
        }
        Ok(Some(median(times)))
    })();
    let _ = child.kill();
    let _ = child.wait();
    result
}

/// The camera link figures.
fn camera_link_figures(args: &BenchArgs, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
    let r = args.repeats;
    let ms = measure(r, || camera_link_rust_ms(&args.renderer))?;
    figures.push(figure(
        "camera link: frame to Rust subscriber",
        ms,
        "ms/frame",
        Some(2.0),
        false,
        "640×480 rendered frame → encode → Zenoh TCP loopback → decoded in-process (median)",
    ));
    match camera_link_python_ms(&args.renderer)? {
        Some(ms) => figures.push(figure(
            "camera link: frame to Python and ack back",
            ms,
            "ms/frame",
            Some(2.0),
            false,
            "640×480 frame → landsim_client decodes (numpy) → ack received; bounds render → Python subscriber",
        )),
        None => eprintln!("bench: python3 with landsim_client not found; Python camera link figure skipped"),
    }
    Ok(())
}

/// Frames per second of one detector method on a 640×480 synthetic down-facing frame with
/// Kinect-like noise and a box in view.
fn detector_fps(method: detector::Method) -> anyhow::Result<f64> {
    use detector::synth::{CameraPose, Scene};
    let frame = Scene::new(CameraPose::down_facing(2.0, 3.0, -2.0)).render_kinect(640, 480, 1);
    let view = detector::DepthFrame::new(
        &frame.depth,
        640,
        480,
        detector::Intrinsics::kinect_640x480(),
    )
    .map_err(|e| anyhow::anyhow!("frame: {e}"))?;
    let mut det = detector::Detector::new(detector::DetectorConfig::with_method(method))
        .map_err(|e| anyhow::anyhow!("detector: {e}"))?;
    let attitude = detector::Attitude::from_degrees(3.0, -2.0);
    let n = 50;
    let start = Instant::now();
    for _ in 0..n {
        // Only the attitude-aided method takes the attitude; the others search for it.
        if method.info().needs_attitude {
            det.detect_with_attitude(&view, attitude);
        } else {
            det.detect(&view);
        }
    }
    Ok(n as f64 / start.elapsed().as_secs_f64())
}

/// Frames per second of the forward-view model ([`detector::forward`]) with its roll search
/// on the 640×480 Kinect-noised forward room rolled 10° (floor, wall, boxes, a chair), the
/// detector reused frame to frame.
fn forward_fps() -> anyhow::Result<f64> {
    let scene = detector::scenes::forward_room(10.0);
    let frame = scene.scene.render_kinect(640, 480, 1);
    let view = detector::DepthFrame::new(&frame.depth, 640, 480, frame.intrinsics)
        .map_err(|e| anyhow::anyhow!("frame: {e}"))?;
    let cfg = detector::DetectorConfig::default();
    let mut det =
        detector::forward::ForwardDetector::new(detector::forward::ForwardConfig::default());
    let n = 20;
    let start = Instant::now();
    for _ in 0..n {
        std::hint::black_box(det.detect(&view, &cfg, true));
    }
    Ok(n as f64 / start.elapsed().as_secs_f64())
}

fn figure(
    name: &str,
    value: f64,
    unit: &str,
    target: Option<f64>,
    higher_is_better: bool,
    note: impl Into<String>,
) -> Figure {
    Figure {
        name: name.to_string(),
        value,
        unit: unit.to_string(),
        target,
        higher_is_better,
        note: note.into(),
    }
}

/// Measures every figure.
pub fn measure_all(args: &BenchArgs) -> anyhow::Result<BenchReport> {
    let r = args.repeats;
    let mut figures = Vec::new();
    if args.camera_link_only || args.procedural_only {
        if args.camera_link_only {
            camera_link_figures(args, &mut figures)?;
        }
        if args.procedural_only {
            procedural_figures(&args.procedural, r, &mut figures)?;
        }
        return Ok(BenchReport {
            machine: machine(),
            landsim_version: env!("CARGO_PKG_VERSION").to_string(),
            repeats: r,
            figures,
        });
    }
    let scenario = load_scenario(&args.scenario)?;
    let steps = measure(r, || physics_steps_per_s(&scenario))?;
    figures.push(figure(
        "physics steps per second",
        steps,
        "steps/s",
        None,
        true,
        "plant alone, free flight, scene of the closed-loop scenario",
    ));
    let direct = measure(r, || closed_loop_direct_rtf(&scenario))?;
    figures.push(figure(
        "closed loop, direct calls",
        direct,
        "× real time",
        Some(200.0),
        true,
        "1200 Hz physics + 400 Hz control, arm/take-off/land by direct calls, no camera",
    ));
    let link = measure(r, || closed_loop_link_rtf(&scenario))?;
    figures.push(figure(
        "closed loop, in-process MAVLink",
        link,
        "× real time",
        Some(200.0),
        true,
        format!(
            "the scenario's mission over MAVLink 2 bytes ({} s)",
            scenario.file.expect.time_limit_s
        ),
    ));
    for (interface, name, target, frames, note) in [
        (
            scenarios::backend::scripted::Interface::ArduPilotJson,
            "ArduPilot JSON lockstep, scripted peer",
            2000.0,
            3000,
            "servo packet → one 1/1200 s step → JSON state, UDP loopback, the peer waiting for each answer",
        ),
        (
            scenarios::backend::scripted::Interface::Px4,
            "PX4 simulator lockstep, scripted peer",
            1000.0,
            1000,
            "HIL_ACTUATOR_CONTROLS → one 1/400 s step → HIL_SENSOR (+ GPS, distance), TCP loopback, the peer waiting for each answer",
        ),
    ] {
        let rate = measure(r, || {
            Ok(scenarios::backend::scripted::lockstep_frames_per_s(
                &scenario, interface, frames,
            )?)
        })?;
        figures.push(figure(name, rate, "steps/s", Some(target), true, note));
    }
    for (ideal, label, target) in [(false, "full error model", 8.0), (true, "ideal", 8.0)] {
        let mut name = String::new();
        let ms = measure(r, || {
            let (ms, n) = kinect_frame_ms(&args.renderer, ideal, 0)?;
            name = n;
            Ok(ms)
        })?;
        figures.push(figure(
            &format!("depth frame 640×480, {label}"),
            ms,
            "ms/frame",
            Some(target),
            false,
            format!("renderer {name}: render + readback + error model"),
        ));
    }
    if args.renderer != "cpu" {
        let ms = measure(r, || Ok(kinect_frame_ms("cpu", false, 0)?.0))?;
        figures.push(figure(
            "depth frame 640×480, CPU ray caster",
            ms,
            "ms/frame",
            Some(40.0),
            false,
            "CPU reference renderer with the full error model",
        ));
    }
    let camera_scenario = load_scenario(&args.camera_scenario)?;
    let options = RunOptions {
        renderer: args
            .renderer
            .parse()
            .map_err(|e: sim::kinect::KinectError| super::bad_input(format!("--renderer: {e}")))?,
        ..RunOptions::default()
    };
    let rtf = measure(r.min(2), || {
        Ok(runner::run(&camera_scenario, &options)?
            .result
            .real_time_factor)
    })?;
    figures.push(figure(
        "closed loop with camera and detector",
        rtf,
        "× real time",
        Some(5.0),
        true,
        format!(
            "{}: 30 Hz depth frames (rendered when the companion reads them), error model, companion + detector, MAVLink",
            camera_scenario.name
        ),
    ));
    let every_rtf = measure(r.min(2), || {
        let mut runner = runner::Runner::new(&camera_scenario, &options)?;
        runner.render_every_frame(true);
        Ok(runner.run_to_end()?.result.real_time_factor)
    })?;
    figures.push(figure(
        "closed loop with camera, every frame rendered",
        every_rtf,
        "× real time",
        Some(5.0),
        true,
        format!(
            "{}: as above, but all 30 Hz frames rendered, also those the companion ignores",
            camera_scenario.name
        ),
    ));
    scattered_figures(&camera_scenario, r, &mut figures)?;
    camera_link_figures(args, &mut figures)?;
    figures.push(figure(
        "peak memory of the process",
        peak_memory_mb(),
        "MB",
        Some(300.0),
        false,
        "VmHWM after the runs above (one scenario at a time)",
    ));
    let (library_s, runs) = library_wall_s(&args.library, options.renderer)?;
    figures.push(figure(
        "scenario library × 1 seed",
        library_s,
        "s wall",
        Some(120.0),
        false,
        format!(
            "{}: {runs} runs as `landsim suite` runs them, all cores, one timing",
            args.library.display()
        ),
    ));
    for (method, target) in [
        (detector::Method::A2, 500.0),
        (detector::Method::Lz, 60.0),
        (detector::Method::LzAttitude, 500.0),
    ] {
        let fps = measure(r, || detector_fps(method))?;
        figures.push(figure(
            &format!("detector {}", method.name()),
            fps,
            "frames/s",
            Some(target),
            true,
            "640×480, one thread",
        ));
    }
    procedural_figures(&args.procedural, r, &mut figures)?;
    let fps = measure(r, forward_fps)?;
    figures.push(figure(
        "detector forward model with roll search",
        fps,
        "frames/s",
        Some(60.0),
        true,
        "640×480 forward room rolled 10°, one thread (`--method forward`)",
    ));
    Ok(BenchReport {
        machine: machine(),
        landsim_version: env!("CARGO_PKG_VERSION").to_string(),
        repeats: r,
        figures,
    })
}

/// The camera flight and the depth frame over [`SCATTERED`] extra obstacles, on each renderer
/// (a renderer this machine cannot start is reported on stderr and skipped), and the same
/// flight without them on each renderer for comparison.
fn scattered_figures(
    camera_scenario: &Scenario,
    r: usize,
    figures: &mut Vec<Figure>,
) -> anyhow::Result<()> {
    for renderer in ["gpu", "cpu"] {
        let choice: sim::kinect::RendererChoice = renderer
            .parse()
            .map_err(|e| super::bad_input(format!("--renderer: {e}")))?;
        if let Err(e) = sim::kinect::Kinect::new(
            &sim::scene::Scene::default(),
            &sim::kinect::KinectConfig::default(),
            choice,
            1,
        ) {
            eprintln!("bench: the {renderer} renderer is not available here ({e}); its figures are skipped");
            continue;
        }
        let options = RunOptions {
            renderer: choice,
            ..RunOptions::default()
        };
        for n in std::iter::once(0).chain(SCATTERED) {
            let (scenario, clear) = with_scattered(camera_scenario, n);
            let rtf = measure(r.min(2), || {
                Ok(runner::run(&scenario, &options)?.result.real_time_factor)
            })?;
            let (name, target, note) = if n == 0 {
                (
                    format!("camera flight, {renderer} renderer"),
                    None,
                    format!("{}: as above, renderer {renderer}", camera_scenario.name),
                )
            } else {
                (
                    format!("camera flight over {n} obstacles, {renderer}"),
                    (renderer == "cpu").then_some(if n <= 100 { 10.0 } else { 5.0 }),
                    format!(
                        "{} + {n} small obstacles scattered (seed {SCATTER_SEED}) {clear:.1}–{SCATTER_HALF_WIDTH_M} m from the search centre",
                        camera_scenario.name
                    ),
                )
            };
            figures.push(figure(&name, rtf, "× real time", target, true, note));
        }
        for n in SCATTERED {
            let ms = measure(r, || Ok(kinect_frame_ms(renderer, false, n)?.0))?;
            figures.push(figure(
                &format!("depth frame 640×480 + {n} obstacles, {renderer}"),
                ms,
                "ms/frame",
                None,
                false,
                format!(
                    "the full-model frame above with {n} more obstacles scattered over a {}-m square (a few in view)",
                    2.0 * SCATTER_HALF_WIDTH_M
                ),
            ));
        }
    }
    Ok(())
}

/// Peak resident memory of this process so far, MB (Linux `VmHWM`; NaN elsewhere).
fn peak_memory_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn load_scenario(path: &Path) -> anyhow::Result<Scenario> {
    format::load(path).map_err(|e| super::bad_input(e.to_string()))
}

/// Runs `landsim bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<Verdict> {
    let report = measure_all(args).context("benchmark")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "machine: {} (median of {} runs)",
            report.machine, report.repeats
        );
        println!(
            "{:<40} {:>12} {:<12} {:>8}  note",
            "figure", "value", "unit", "target"
        );
        for f in &report.figures {
            let target = match (f.target, f.meets_target()) {
                (Some(t), Some(ok)) => format!("{}{t}", if ok { "ok " } else { "MISS " }),
                _ => String::new(),
            };
            println!(
                "{:<40} {:>12.1} {:<12} {:>8}  {}",
                f.name, f.value, f.unit, target, f.note
            );
        }
    }
    Ok(Verdict::Pass)
}
