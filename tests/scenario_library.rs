//! Regression over the scenario library: `landsim suite` flies the companion scenes on a fixed
//! seed and every expectation of every scene must hold. (`landsim suite scenarios/scenes
//! --seeds 3` runs the full library on more seeds.)

use std::path::Path;
use std::process::Command;

/// Every companion scene of the library (the scripted `land_10m` and `hover_gusts` have
/// their own tests).
const SCENES: &[&str] = &[
    "ground_only",
    "desk_edge",
    "cone",
    "crowded_desk_chair",
    "beam_across",
    "garden",
    "night",
    "marble_floor",
    "stairs_dropoff",
    "gusty_wobble",
    "dropped_frames",
    "battery_low_search",
    "no_safe_zone",
    "sloped_ground",
    "sunlit_patches",
];

#[test]
fn the_library_lands_safely_on_a_fixed_seed() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/scenes");
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    for s in SCENES {
        let file = format!("{s}.toml");
        std::fs::copy(root.join(&file), scenes.join(&file)).unwrap();
    }
    let out = dir.path().join("out");
    let junit = dir.path().join("junit.xml");
    let output = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .arg("suite")
        .arg(&scenes)
        .arg("--out")
        .arg(&out)
        .arg("--junit")
        .arg(&junit)
        .args(["--renderer", "auto"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let entries = summary.as_array().unwrap();
    assert_eq!(entries.len(), SCENES.len());
    for e in entries {
        assert_eq!(e["passed"], true, "{e}");
        let vz = e["vertical_speed_mps"].as_f64().unwrap();
        assert!(vz <= 0.6, "{e}");
        let artifacts = Path::new(e["artifacts"].as_str().unwrap());
        for f in ["result.json", "trajectory.csv", "flight.png", "topdown.png"] {
            assert!(
                artifacts.join(f).is_file(),
                "{f} in {}",
                artifacts.display()
            );
        }
    }
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("<testsuite"), "{xml}");
    assert_eq!(xml.matches("<testcase").count(), SCENES.len());
}
