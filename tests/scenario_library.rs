//! Regression over the whole scenario library: `landsim suite scenarios/scenes --seeds 3` flies
//! every scene on three fixed seeds and every expectation of every run must hold (more seeds:
//! `landsim suite scenarios/scenes --seeds K`).

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// Seeds per scene in CI.
const SEEDS: usize = 3;

/// The companion scenes the library must contain (besides the scripted `land_10m` and
/// `hover_gusts`): the cases of the landing issue.
const REQUIRED: &[&str] = &[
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
    // The landing-disc and terrain-map issue: scenes a new user tried.
    "desk_far_side",
    "table_fills_view",
    "low_boxes_steps",
    "narrow_aisle",
    "poles",
    "trench",
    "strong_wind",
    "low_search_clutter",
    "qvga_camera",
    "marble_mats_sun",
    "dense_clutter",
    "far_yawed_start",
];

#[test]
fn the_library_lands_safely_on_three_seeds() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/scenes");
    let names: BTreeSet<String> = std::fs::read_dir(&scenes)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    for r in REQUIRED {
        assert!(names.contains(*r), "scene {r} missing from the library");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let junit = dir.path().join("junit.xml");
    let output = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .arg("suite")
        .arg(&scenes)
        .arg("--out")
        .arg(&out)
        .arg("--junit")
        .arg(&junit)
        .args(["--seeds", &SEEDS.to_string(), "--renderer", "auto"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["format"], "landsim-suite-summary");
    let entries = summary["runs"].as_array().unwrap();
    assert_eq!(entries.len(), names.len() * SEEDS);
    let mut runs = BTreeSet::new();
    for e in entries {
        assert_eq!(e["passed"], true, "{e}");
        let vz = e["vertical_speed_mps"].as_f64().unwrap();
        assert!(vz <= 0.6, "{e}");
        runs.insert((
            e["scenario"].as_str().unwrap().to_string(),
            e["seed"].as_u64().unwrap(),
        ));
        let artifacts = out.join(e["artifacts"].as_str().unwrap());
        for f in ["result.json", "trajectory.csv", "flight.png", "topdown.png"] {
            assert!(
                artifacts.join(f).is_file(),
                "{f} in {}",
                artifacts.display()
            );
        }
        // Companion runs also leave the terrain map and its summary.
        let result: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(artifacts.join("result.json")).unwrap())
                .unwrap();
        if let Some(map) = result.get("map") {
            assert!(map["frames"].as_u64().unwrap() > 0, "{map}");
            assert!(
                artifacts.join("map.png").is_file(),
                "{}",
                artifacts.display()
            );
        }
    }
    assert_eq!(
        runs.len(),
        names.len() * SEEDS,
        "every scene on distinct seeds"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("<testsuite"), "{xml}");
    assert_eq!(xml.matches("<testcase").count(), names.len() * SEEDS);
    assert!(xml.contains("classname=\"desk_edge\""), "{xml}");
}
