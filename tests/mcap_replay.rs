//! `--mcap` replays: `landsim run` and `landsim suite` write `run.mcap`, which the mcap
//! crate's reader and the Python `mcap` package (`tests/python/check_mcap.py`; installed by
//! `ci/install-deps.sh`) read back with every topic, the right message counts, a mask beside
//! every depth frame the companion read, zstd-compressed chunks and log times that never
//! decrease on a topic.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn landsim(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_landsim"))
        .args(args)
        .output()
        .expect("landsim runs")
}

/// Per topic: the number of messages, and whether their log times never decreased.
fn read_topics(file: &Path) -> BTreeMap<String, (usize, bool, u64)> {
    let bytes = std::fs::read(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let mut topics: BTreeMap<String, (usize, bool, u64)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.expect("a readable message");
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert!(schema.name.starts_with("foxglove."), "{}", schema.name);
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        let body: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON messages");
        assert!(body.is_object(), "{}: {body}", m.channel.topic);
        let e = topics
            .entry(m.channel.topic.clone())
            .or_insert((0, true, 0));
        e.0 += 1;
        e.1 &= m.log_time >= e.2;
        e.2 = m.log_time;
        assert_eq!(m.log_time, m.publish_time);
    }
    topics
}

fn python_check(folder: &Path) {
    let probe = Command::new("python3")
        .args(["-c", "import mcap.reader"])
        .output();
    match probe {
        Ok(p) if p.status.success() => {}
        Ok(p) => panic!(
            "the Python mcap package is not installed (run ci/install-deps.sh or `pip install mcap`): {}",
            String::from_utf8_lossy(&p.stderr)
        ),
        Err(e) => panic!("python3 is required for the replay test: {e}"),
    }
    let out = Command::new("python3")
        .arg(root().join("tests/python/check_mcap.py"))
        .arg(folder)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "check_mcap.py: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn run_with_mcap_writes_a_replay_of_the_whole_flight() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = root().join("scenarios/scenes/desk_edge.toml");
    let out = landsim(&[
        "run".as_ref(),
        scenario.as_os_str(),
        "--renderer".as_ref(),
        "cpu".as_ref(),
        "--mcap".as_ref(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = dir.path().join("run.mcap");
    let topics = read_topics(&file);
    let names: Vec<&str> = topics.keys().map(String::as_str).collect();
    let mut expected = vec![
        "/camera/depth",
        "/camera/mask",
        "/checks",
        "/events",
        "/scene",
        "/tf",
        "/track",
    ];
    expected.sort();
    assert_eq!(names, expected);
    for (topic, (_, monotonic, _)) in &topics {
        assert!(monotonic, "{topic}: log times decrease");
    }
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("result.json")).unwrap())
            .unwrap();
    let count = |t: &str| topics[t].0;
    assert_eq!(count("/scene"), 1);
    assert_eq!(count("/track"), 1);
    assert_eq!(count("/events"), result["events"].as_array().unwrap().len());
    assert_eq!(count("/checks"), result["checks"].as_array().unwrap().len());
    let rows = std::fs::read_to_string(dir.path().join("trajectory.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    // One body transform per trajectory sample plus one camera transform per depth frame.
    assert_eq!(count("/tf"), rows + count("/camera/depth"));
    let masks = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with("_mask.png")
        })
        .count();
    assert!(masks > 0, "desk_edge has decision frames");
    // The companion classified every frame it read: each depth frame has its mask, the
    // decision frames' among them.
    assert_eq!(
        count("/camera/mask"),
        count("/camera/depth"),
        "a mask per frame"
    );
    assert!(count("/camera/mask") >= masks);
    // The chunks are zstd-compressed (and read back above through the zstd feature).
    let bytes = std::fs::read(&file).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert!(!summary.chunk_indexes.is_empty());
    for c in &summary.chunk_indexes {
        assert_eq!(c.compression, "zstd");
        assert!(c.compressed_size < c.uncompressed_size, "{c:?}");
    }
    // The replay holds no temporary file next to it.
    assert!(!dir.path().join(".run.mcap.tmp").exists());
    python_check(dir.path());
}

#[test]
fn suite_with_mcap_writes_one_replay_per_run_and_none_without() {
    let lib = tempfile::tempdir().unwrap();
    std::fs::copy(
        root().join("scenarios/scenes/land_10m.toml"),
        lib.path().join("land_10m.toml"),
    )
    .unwrap();
    let out = tempfile::tempdir().unwrap();
    let run = |mcap: bool, to: &Path| {
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "suite".as_ref(),
            lib.path().as_os_str(),
            "--jobs".as_ref(),
            "1".as_ref(),
            "--out".as_ref(),
            to.as_os_str(),
        ];
        if mcap {
            args.push("--mcap".as_ref());
        }
        let o = landsim(&args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    run(true, out.path());
    let folder: PathBuf = out.path().join("land_10m-seed1");
    let folder = if folder.is_dir() {
        folder
    } else {
        // The seed is the scenario's own: find its folder.
        std::fs::read_dir(out.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.is_dir())
            .expect("a run folder")
    };
    let topics = read_topics(&folder.join("run.mcap"));
    // No camera: no depth frames, no masks; the flight, scene, events and checks are there.
    assert!(!topics.contains_key("/camera/depth"));
    assert_eq!(topics["/scene"].0, 1);
    assert!(topics["/tf"].0 > 100, "{topics:?}");
    python_check(&folder);
    let plain = tempfile::tempdir().unwrap();
    run(false, plain.path());
    let written: Vec<PathBuf> = std::fs::read_dir(plain.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    assert!(!written.is_empty());
    for d in written {
        assert!(!d.join("run.mcap").exists(), "{}", d.display());
    }
}
