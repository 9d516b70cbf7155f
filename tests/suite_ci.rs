//! `landsim suite` as a CI job uses it: run folders per scenario file, progress lines without
//! a terminal, JUnit with classnames and `<error>`, shards merged into the unsharded summary
//! bit for bit (wall-clock fields aside), baselines and their exit codes.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A short scripted hop: take off to 1 m and land.
const HOP: &str = "[[mission]]
step = \"arm\"
[[mission]]
step = \"takeoff\"
altitude_m = 1.0
[[mission]]
step = \"land\"
[expect]
outcome = \"landed\"
time_limit_s = 60
max_touchdown_vertical_speed_mps = 1.0
";

fn landsim(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_landsim"));
    c.args(args)
        .env_remove("LANDSIM_SHARD")
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("SLURM_ARRAY_TASK_ID");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The summary without its wall-clock fields.
fn deterministic(mut v: Value) -> Value {
    for r in v["runs"].as_array_mut().unwrap() {
        r["wall_time_s"] = Value::from(0.0);
    }
    v
}

fn scenes(dir: &Path) -> PathBuf {
    let scenes = dir.join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    // Two files with the same scenario name: their runs must not share a folder.
    std::fs::write(
        scenes.join("hop.toml"),
        format!("name = \"hop\"\nseed = 1\n{HOP}"),
    )
    .unwrap();
    std::fs::write(
        scenes.join("hop_copy.toml"),
        format!("name = \"hop\"\nseed = 1\n{HOP}"),
    )
    .unwrap();
    std::fs::write(scenes.join("broken.toml"), "[vehicle]\nmass = 3\n").unwrap();
    scenes
}

#[test]
fn suite_shards_merge_and_baselines() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenes = scenes(d);
    let full = d.join("full");
    let junit = d.join("junit.xml");
    let md = d.join("summary.md");
    let o = landsim(
        &[
            "suite",
            s(&scenes),
            "--seeds",
            "2",
            "--out",
            s(&full),
            "--junit",
            s(&junit),
            "--markdown",
            s(&md),
        ],
        &[],
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "the broken file fails: {}",
        text(&o)
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("[6/6] "),
        "one line per run without a terminal: {stderr}"
    );
    assert!(
        stderr.contains(" PASS ") && stderr.contains(" ERROR "),
        "{stderr}"
    );
    for f in ["hop-seed1", "hop-seed2", "hop_copy-seed1", "hop_copy-seed2"] {
        assert!(full.join(f).join("result.json").is_file(), "{f}");
    }
    let summary = read_json(&full.join("summary.json"));
    assert_eq!(summary["format"], "landsim-suite-summary");
    assert_eq!(summary["runs"].as_array().unwrap().len(), 6);
    assert_eq!(summary["failed"], 2);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("<testcase").count(), 6, "{xml}");
    assert!(xml.contains("classname=\"hop\""), "{xml}");
    assert_eq!(
        xml.matches("<error").count(),
        2,
        "load errors are errors: {xml}"
    );
    assert!(xml.contains("check.outcome.passed"), "{xml}");
    let markdown = std::fs::read_to_string(&md).unwrap();
    assert!(markdown.contains("4 passed, 2 failed"), "{markdown}");

    // Three shards (one read from the environment) merged are the unsharded suite.
    let mut shard_dirs = Vec::new();
    for i in 1..=3 {
        let out = d.join(format!("shard{i}"));
        let spec = format!("{i}/3");
        let o = if i == 2 {
            landsim(
                &[
                    "suite",
                    s(&scenes),
                    "--seeds",
                    "2",
                    "--out",
                    s(&out),
                    "--shard",
                    "auto",
                ],
                &[("LANDSIM_SHARD", "2/3")],
            )
        } else {
            landsim(
                &[
                    "suite",
                    s(&scenes),
                    "--seeds",
                    "2",
                    "--out",
                    s(&out),
                    "--shard",
                    &spec,
                ],
                &[],
            )
        };
        assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
        assert_eq!(read_json(&out.join("summary.json"))["shard"]["index"], i);
        shard_dirs.push(out);
    }
    let merged = d.join("merged");
    let mut args = vec!["suite", "merge"];
    args.extend(shard_dirs.iter().map(|p| s(p)));
    args.extend(["--out", s(&merged)]);
    let o = landsim(&args, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(
        deterministic(read_json(&merged.join("summary.json"))),
        deterministic(summary.clone()),
        "3 shards merged equal the unsharded summary"
    );
    assert!(merged.join("hop_copy-seed2/result.json").is_file());
    let report = std::fs::read_to_string(merged.join("report.html")).unwrap();
    assert!(
        report.contains("src=\"hop_copy-seed2/flight.png\""),
        "{report}"
    );
    assert!(merged.join("hop_copy-seed2/flight.png").is_file());
    // Two shards only: one is missing.
    let o = landsim(
        &[
            "suite",
            "merge",
            s(&shard_dirs[0]),
            s(&shard_dirs[1]),
            "--out",
            s(&d.join("m2")),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("missing shard 3/3"), "{}", text(&o));

    // Against itself: the broken file is still failing, which is not a regression.
    let base = full.join("summary.json");
    let again = d.join("again");
    let o = landsim(
        &[
            "suite",
            s(&scenes),
            "--seeds",
            "2",
            "--out",
            s(&again),
            "--baseline",
            s(&base),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("no regression"), "{}", text(&o));

    // A baseline whose touchdown lay elsewhere: a drift beyond tolerance, exit 1.
    let mut moved = summary.clone();
    let run = moved["runs"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|r| r["passed"] == true)
        .unwrap();
    let x = run["touchdown_m"][0].as_f64().unwrap();
    run["touchdown_m"][0] = Value::from(x + 1.0);
    let moved_path = d.join("moved.json");
    std::fs::write(&moved_path, moved.to_string()).unwrap();
    let o = landsim(
        &[
            "suite",
            s(&scenes),
            "--seeds",
            "2",
            "--out",
            s(&again),
            "--baseline",
            s(&moved_path),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("DRIFT") && text(&o).contains("touchdown_m"),
        "{}",
        text(&o)
    );
    // ... unless its tolerance allows it.
    let o = landsim(
        &[
            "suite",
            s(&scenes),
            "--seeds",
            "2",
            "--out",
            s(&again),
            "--baseline",
            s(&moved_path),
            "--tolerance",
            "touchdown_m=2",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));

    // Bad input is exit 2 before flying.
    let old = d.join("old.json");
    std::fs::write(&old, "[]").unwrap();
    for bad in [
        vec!["--baseline", s(&old)],
        vec!["--baseline", s(&base), "--tolerance", "speed=1"],
        vec!["--shard", "auto"],
        vec!["--shard", "4/3"],
    ] {
        let mut args = vec!["suite", s(&scenes), "--out", s(&again)];
        args.extend(bad);
        let o = landsim(&args, &[]);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    }
    let other = d.join("other");
    let o = landsim(
        &[
            "suite",
            s(&scenes),
            "--seeds",
            "1",
            "--out",
            s(&other),
            "--shard",
            "3/3",
        ],
        &[],
    );
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
    let o = landsim(
        &[
            "suite",
            "merge",
            s(&shard_dirs[0]),
            s(&shard_dirs[1]),
            s(&other),
            "--out",
            s(&d.join("m3")),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2), "different seeds: {}", text(&o));
}
