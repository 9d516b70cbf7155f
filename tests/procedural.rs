//! Procedural worlds end to end: a run's `world.toml` reloads as a scenario and flies the same
//! trajectory, and the CI slice — every generator of `scenarios/procedural` × a fixed set of
//! seeds — has no landed-wrongly run and a success rate above each generator's floor.

use std::path::Path;
use std::process::Command;

fn landsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_landsim"))
        .args(args)
        .output()
        .expect("the landsim binary runs")
}

fn library() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/procedural")
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn world_toml_reloads_and_flies_the_same_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("first");
    let again = dir.path().join("again");
    let scenario = library().join("office.toml");
    let out = landsim(&[
        "run",
        scenario.to_str().unwrap(),
        "--seed",
        "7",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    let world = first.join("world.toml");
    assert!(world.exists());
    let out = landsim(&[
        "run",
        world.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    let (a, b) = (
        json(&first.join("result.json")),
        json(&again.join("result.json")),
    );
    assert_eq!(a["trajectory_sha256"], b["trajectory_sha256"]);
    assert_eq!(a["oracle"], b["oracle"]);
    assert!(a["world"]["obstacles"]
        .as_array()
        .is_some_and(|o| !o.is_empty()));
    assert!(b.get("world").is_none(), "a resolved world draws nothing");
}

/// `garden` seed 130 once crashed 0.12 s after a clean touchdown on its 1° slope: a rotor
/// disc 18 cm above the ground was reported touching it, while the ground was a 2 km tilted
/// cuboid (it is a half-space now). The same world must land, correctly by the oracle.
#[test]
fn a_clean_touchdown_on_a_slope_is_no_crash() {
    let dir = tempfile::tempdir().unwrap();
    let out = landsim(&[
        "run",
        library().join("garden.toml").to_str().unwrap(),
        "--seed",
        "130",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let result = json(&dir.path().join("result.json"));
    assert!(result["crash"].is_null(), "{}", result["crash"]);
    assert_eq!(result["oracle"]["verdict"], "landed_correctly", "{out:?}");
    assert_eq!(out.status.code(), Some(0), "{out:?}");
}

/// The lowest success rate (landed or refused correctly) each generator must reach over the
/// slice. Measured over 20 seeds each: 100 % for every generator, 95 % Wilson lower bound
/// 83.9 % (docs/PROCEDURAL.md). The floors sit under the measured rate by a few runs in 50
/// (0.9: five wrong refusals; `no_zone` 0.95, its refusal needs no detection luck), so one
/// unlucky world does not fail CI while a real regression does. Landed-wrongly must be 0.
const MIN_SUCCESS: [(&str, f64); 5] = [
    ("cluttered_floor", 0.9),
    ("garden", 0.9),
    ("no_zone", 0.95),
    ("office", 0.9),
    ("warehouse_aisle", 0.9),
];

/// Seeds per generator in the slice: 50 in CI; `LANDSIM_PROCEDURAL_SEEDS` changes it.
fn slice_seeds() -> String {
    std::env::var("LANDSIM_PROCEDURAL_SEEDS").unwrap_or_else(|_| "50".to_string())
}

#[test]
fn ci_slice_has_no_landed_wrongly_run() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("suite");
    let seeds = slice_seeds();
    let out = landsim(&[
        "suite",
        library().to_str().unwrap(),
        "--seeds",
        &seeds,
        "--jobs",
        "2",
        "--out",
        out_dir.to_str().unwrap(),
        "--junit",
        dir.path().join("junit.xml").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    let summary = json(&out_dir.join("summary.json"));
    let stats = summary["oracle"].as_array().expect("oracle statistics");
    assert_eq!(stats.len(), MIN_SUCCESS.len(), "{text}");
    let n: usize = seeds.parse().unwrap();
    for (file, floor) in MIN_SUCCESS {
        let s = stats
            .iter()
            .find(|s| s["file"] == file)
            .unwrap_or_else(|| panic!("{file} missing:\n{text}"));
        assert_eq!(
            s["runs"].as_u64(),
            Some(n as u64),
            "{file} ran every seed:\n{text}"
        );
        assert_eq!(
            s["landed_wrongly"]["count"].as_u64(),
            Some(0),
            "{file}: a landed-wrongly run is a safety failure:\n{text}"
        );
        let rate = s["success"]["rate"].as_f64().unwrap();
        assert!(
            rate >= floor,
            "{file}: success {rate} under {floor}:\n{text}"
        );
    }
    let junit = std::fs::read_to_string(dir.path().join("junit.xml")).unwrap();
    assert_eq!(
        junit.matches("<testcase").count(),
        5 * n,
        "one case per run"
    );
}
