//! Hostile inputs and outputs: nothing is read without a limit (a FIFO, `/dev/zero`, an
//! oversized file or a PNG declaring 20000×20000 is refused at once), and an unwritable
//! output is exit 2 before any flight, leaving no temporary file.
//!
//! Every command runs under [`HANG_LIMIT`]: it is killed and the test fails if it has not
//! exited by then, so a regression to a blocking read or a late output check fails instead
//! of hanging. The "before any work" probes use flights far longer than that limit (an
//! 80 000 s hover, a 60 s wall-clock serve), so an output checked only after the work cannot
//! pass.

use crate::bounded::{s, Finished};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// The longest any probe may run before it counts as hung.
const HANG_LIMIT: Duration = Duration::from_secs(20);

/// Runs `landsim ARGS` in `dir` with stdin closed; kills it and fails after [`HANG_LIMIT`].
fn landsim(dir: &Path, args: &[&str]) -> Finished {
    crate::bounded::landsim(Some(dir), args, HANG_LIMIT)
}

/// Makes a FIFO at `path` with coreutils' `mkfifo` (the test fails where it cannot).
fn mkfifo(path: &Path) {
    let status = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo (coreutils) runs");
    assert!(status.success(), "mkfifo {} failed", path.display());
}

/// Every file under `dir` (relative names, sorted), folders included.
fn tree(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(root).unwrap().display().to_string());
            if p.is_dir() {
                walk(root, &p, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

const QUICK: &str = "[[mission]]\nstep = \"arm\"\n";

/// A scenario that would fly for 80 000 simulated seconds (minutes of CPU even at several
/// hundred times real time): a command that did its work before checking its output would
/// run far past [`HANG_LIMIT`].
const LONG: &str = "name = \"long\"
[[mission]]
step = \"arm\"
[[mission]]
step = \"takeoff\"
altitude_m = 2.0
[[mission]]
step = \"hover\"
mode = \"guided\"
duration_s = 80000.0
[[mission]]
step = \"land\"
[expect]
time_limit_s = 86000.0
";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn assert_refused(o: &Finished, needles: &[&str]) {
    assert_eq!(o.code, Some(2), "expected exit 2; stderr: {}", o.stderr);
    for n in needles {
        assert!(o.stderr.contains(n), "stderr lacks {n:?}: {}", o.stderr);
    }
}

#[test]
fn a_fifo_scenario_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("scenario.toml");
    mkfifo(&fifo);
    let out = dir.path().join("out");
    let o = landsim(dir.path(), &["run", s(&fifo), "--out", s(&out)]);
    assert_refused(&o, &["scenario.toml", "not a regular file (FIFO)"]);
    assert!(!out.exists(), "nothing may be written for a refused input");
}

#[test]
fn a_fifo_parm_file_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    mkfifo(&dir.path().join("tuned.parm"));
    let scenario = write(
        dir.path(),
        "s.toml",
        &format!("[vehicle]\nparm_file = \"tuned.parm\"\n{QUICK}"),
    );
    let o = landsim(dir.path(), &["run", s(&scenario), "--out", "out"]);
    assert_refused(
        &o,
        &["tuned.parm", "not a regular file (FIFO)", "parm file"],
    );
}

#[test]
fn dev_zero_as_parm_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(
        dir.path(),
        "s.toml",
        &format!("[vehicle]\nparm_file = \"/dev/zero\"\n{QUICK}"),
    );
    let o = landsim(dir.path(), &["run", s(&scenario), "--out", "out"]);
    assert_refused(
        &o,
        &["/dev/zero", "not a regular file (a character device)"],
    );
}

#[test]
fn a_fifo_signing_key_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("key");
    mkfifo(&key);
    let scenario = write(dir.path(), "s.toml", QUICK);
    let o = landsim(
        dir.path(),
        &[
            "serve",
            s(&scenario),
            "--mavlink",
            "tcpin:127.0.0.1:0",
            "--duration",
            "60",
            "--signing-key",
            s(&key),
            "--out",
            "out",
        ],
    );
    assert_refused(&o, &["key", "not a regular file (FIFO)", "signing key"]);
}

#[test]
fn an_oversized_scenario_is_refused_before_parsing() {
    let dir = tempfile::tempdir().unwrap();
    // Valid TOML (a long comment) of 5 MiB: over the 4 MiB scenario limit.
    let mut text = String::from(QUICK);
    text.push('#');
    text.push_str(&"x".repeat(5 * 1024 * 1024));
    text.push('\n');
    let scenario = write(dir.path(), "big.toml", &text);
    let o = landsim(dir.path(), &["run", s(&scenario), "--out", "out"]);
    assert_refused(
        &o,
        &[
            "big.toml",
            "is 5.0 MiB, more than the 4 MiB limit for a scenario file",
        ],
    );
}

/// A 16-bit grey PNG whose header declares 20000×20000 pixels (1.6 GB decoded) followed by
/// 800 KiB of image data: the file is small, the image it claims is not.
fn huge_declared_png(path: &Path) {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, 20_000, 20_000);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        w.write_chunk(png::chunk::IDAT, &vec![0u8; 800 * 1024])
            .unwrap();
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_png_declaring_20000_squared_is_refused_from_its_header() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("huge.png");
    huge_declared_png(&frame);
    let o = landsim(dir.path(), &["detect", s(&frame)]);
    assert_refused(&o, &["huge.png", "20000x20000", "4096x4096 limit"]);
}

#[test]
fn detect_refuses_a_fifo_frame_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("frame.png");
    mkfifo(&frame);
    let o = landsim(dir.path(), &["detect", s(&frame)]);
    assert_refused(&o, &["frame.png", "not a regular file (FIFO)"]);
}

/// A plain file, so that `FILE/sub` is an output location nobody can create (root included).
fn blocker(dir: &Path) -> PathBuf {
    write(dir, "plain", "not a folder\n")
}

/// The probe's folder holds only what the test put there, and the blocking file is intact.
fn assert_nothing_written(dir: &Path, expected: &[&str]) {
    let mut want: Vec<String> = expected.iter().map(|e| e.to_string()).collect();
    want.sort();
    assert_eq!(tree(dir), want, "an output or a temporary file appeared");
    assert_eq!(
        std::fs::read_to_string(dir.join("plain")).unwrap(),
        "not a folder\n"
    );
}

#[test]
fn run_checks_its_out_folder_before_flying() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "long.toml", LONG);
    let out = blocker(dir.path()).join("sub");
    let o = landsim(dir.path(), &["run", s(&scenario), "--out", s(&out)]);
    assert_refused(&o, &["plain/sub", "cannot create the output folder"]);
    assert_nothing_written(dir.path(), &["long.toml", "plain"]);
}

#[test]
fn run_with_a_tlog_checks_its_out_folder_before_flying() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "long.toml", LONG);
    let out = blocker(dir.path()).join("a/b");
    let o = landsim(
        dir.path(),
        &["run", s(&scenario), "--tlog", "--out", s(&out)],
    );
    assert_refused(&o, &["plain/a/b"]);
    assert_nothing_written(dir.path(), &["long.toml", "plain"]);
}

#[test]
fn suite_checks_out_and_junit_before_flying() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    write(&scenes, "long.toml", LONG);
    let plain = blocker(dir.path());
    let o = landsim(
        dir.path(),
        &["suite", s(&scenes), "--out", s(&plain.join("sub"))],
    );
    assert_refused(&o, &["plain/sub"]);
    // A writable --out but an unwritable --junit: refused before flying too, and the
    // output folder stays empty.
    let out = dir.path().join("out");
    let o = landsim(
        dir.path(),
        &[
            "suite",
            s(&scenes),
            "--out",
            s(&out),
            "--junit",
            s(&plain.join("junit.xml")),
        ],
    );
    assert_refused(&o, &["plain"]);
    assert_nothing_written(dir.path(), &["out", "plain", "scenes", "scenes/long.toml"]);
}

#[test]
fn serve_checks_its_out_folder_before_serving() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "s.toml", QUICK);
    let out = blocker(dir.path()).join("sub");
    // Paced to the wall clock: serving first would take the whole 60 s.
    let o = landsim(
        dir.path(),
        &[
            "serve",
            s(&scenario),
            "--mavlink",
            "tcpin:127.0.0.1:0",
            "--duration",
            "60",
            "--out",
            s(&out),
        ],
    );
    assert_refused(&o, &["plain/sub", "cannot create the output folder"]);
    assert!(
        !o.stderr.contains("listening"),
        "no link may be opened: {}",
        o.stderr
    );
    assert_nothing_written(dir.path(), &["plain", "s.toml"]);
}

#[test]
fn render_checks_its_out_folder_before_flying() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(dir.path(), "long.toml", LONG);
    let out = blocker(dir.path()).join("sub");
    let o = landsim(
        dir.path(),
        &[
            "render",
            s(&scenario),
            "--at",
            "20000",
            "--renderer",
            "cpu",
            "--out",
            s(&out),
        ],
    );
    assert_refused(&o, &["plain/sub"]);
    assert_nothing_written(dir.path(), &["long.toml", "plain"]);
}

/// A 64×48 depth frame of a flat floor 1.5 m away.
fn small_frame(path: &Path) {
    let (w, h) = (64u32, 48u32);
    let data: Vec<u8> = (0..w * h).flat_map(|_| 1500u16.to_be_bytes()).collect();
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(&data).unwrap();
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn detect_out_into_an_unwritable_place_is_exit_2_and_leaves_no_temp_file() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("frame.png");
    small_frame(&frame);
    let plain = blocker(dir.path());
    // Under a regular file.
    let o = landsim(
        dir.path(),
        &["detect", s(&frame), "--out", s(&plain.join("mask.png"))],
    );
    assert_refused(&o, &["plain"]);
    // An existing folder as the mask's file name (the old writer left `*.png.tmp` here).
    let folder = dir.path().join("masks");
    std::fs::create_dir(&folder).unwrap();
    let o = landsim(dir.path(), &["detect", s(&frame), "--out", s(&folder)]);
    assert_refused(&o, &["masks", "is a folder"]);
    assert_nothing_written(dir.path(), &["frame.png", "masks", "plain"]);
    assert!(
        tree(dir.path()).iter().all(|n| !n.contains(".tmp")),
        "{:?}",
        tree(dir.path())
    );
}

#[test]
fn eval_and_sweep_check_their_out_folder_first() {
    let dir = tempfile::tempdir().unwrap();
    let plain = blocker(dir.path());
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    for command in ["sweep", "eval"] {
        let o = landsim(
            dir.path(),
            &[command, s(&data), "--out", s(&plain.join("sub"))],
        );
        assert_refused(&o, &["plain/sub", "cannot create the output folder"]);
    }
    assert_nothing_written(dir.path(), &["data", "plain"]);
}

#[test]
fn dataset_checks_its_out_folder_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(
        dir.path(),
        "cam.toml",
        &format!("{LONG}[sensors.depth_camera]\n"),
    );
    let out = blocker(dir.path()).join("sub");
    let o = landsim(
        dir.path(),
        &[
            "dataset",
            s(&scenario),
            "--frames",
            "100000",
            "--out",
            s(&out),
        ],
    );
    assert_refused(&o, &["plain"]);
    assert_nothing_written(dir.path(), &["cam.toml", "plain"]);
}

#[test]
fn suite_run_whose_artifacts_cannot_be_written_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    write(
        &scenes,
        "quick.toml",
        &format!("name = \"quick\"\nseed = 7\n{QUICK}"),
    );
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    // The run's artifacts folder is taken by a regular file: the flight happens, its
    // outputs cannot be written, and that is an error (2), not a failed check (1).
    write(&out, "quick-seed7", "taken\n");
    let o = landsim(dir.path(), &["suite", s(&scenes), "--out", s(&out)]);
    assert_refused(&o, &["could not write their outputs", "quick-seed7"]);
    assert!(
        out.join("summary.json").is_file(),
        "the summary is still written"
    );
    assert!(tree(dir.path()).iter().all(|n| !n.contains(".tmp")));
}
