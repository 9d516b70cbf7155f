//! The labelled-frame format: round trip, and clear errors naming the file for a missing
//! meta.json, a mask of another size, an 8-bit depth image and unknown fields.

use detector::dataset::{self, DatasetError, Expect, LabelKind, LabelledFrame, Meta};
use detector::{io, Intrinsics, Verdict};
use proptest::prelude::*;
use std::fs;
use std::path::Path;

const META: &str = r#"{
 "sensor": "test",
 "depth_units": "mm",
 "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 3.5, "cy": 2.5},
 "floor_mask": "weak"
}"#;

fn good_frame(dir: &Path) {
    fs::create_dir_all(dir).unwrap();
    fs::write(dir.join("meta.json"), META).unwrap();
    io::write_depth_png(&dir.join("depth.png"), 8, 6, &[1500u16; 48]).unwrap();
    let mask: Vec<u8> = (0..48).map(|i| if i >= 24 { 255 } else { 0 }).collect();
    io::write_mask_png(&dir.join("floor_weak.png"), 8, 6, &mask).unwrap();
}

#[test]
fn reads_a_good_frame() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("f");
    good_frame(&d);
    let f = dataset::read_frame(&d).unwrap();
    assert_eq!((f.width, f.height, f.name.as_str()), (8, 6, "f"));
    assert_eq!(f.label_kind, LabelKind::Weak);
    assert_eq!(f.floor_pixels(), 24);
    assert_eq!(f.meta.intrinsics.fx, 500.0);
}

#[test]
fn missing_meta_names_the_file() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("f");
    good_frame(&d);
    fs::remove_file(d.join("meta.json")).unwrap();
    let e = dataset::read_frame(&d).unwrap_err();
    assert!(matches!(e, DatasetError::Missing { .. }), "{e}");
    assert!(e.to_string().contains("meta.json"), "{e}");
}

#[test]
fn meta_or_mask_that_is_not_a_regular_file_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("f");
    good_frame(&d);
    fs::remove_file(d.join("meta.json")).unwrap();
    fs::create_dir(d.join("meta.json")).unwrap();
    let e = dataset::read_frame(&d).unwrap_err();
    assert!(matches!(e, DatasetError::Input(_)), "{e}");
    assert!(
        e.to_string()
            .contains("meta.json: not a regular file (a folder)"),
        "{e}"
    );
    // A mask that is a folder is refused too, not silently ignored.
    fs::remove_dir(d.join("meta.json")).unwrap();
    fs::write(d.join("meta.json"), META).unwrap();
    fs::remove_file(d.join("floor_weak.png")).unwrap();
    fs::create_dir(d.join("floor_weak.png")).unwrap();
    let e = dataset::read_frame(&d).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
}

#[test]
fn mask_of_another_size_names_the_mask() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("f");
    good_frame(&d);
    io::write_mask_png(&d.join("floor_weak.png"), 4, 6, &[0u8; 24]).unwrap();
    let e = dataset::read_frame(&d).unwrap_err().to_string();
    assert!(
        e.contains("floor_weak.png") && e.contains("4x6") && e.contains("8x6"),
        "{e}"
    );
}

#[test]
fn eight_bit_depth_names_the_depth_file() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("f");
    good_frame(&d);
    io::write_mask_png(&d.join("depth.png"), 8, 6, &[10u8; 48]).unwrap();
    let e = dataset::read_frame(&d).unwrap_err().to_string();
    assert!(
        e.contains("depth.png") && e.contains("16-bit") && e.contains("8-bit"),
        "{e}"
    );
}

#[test]
fn unknown_field_names_file_line_and_field() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("f");
    good_frame(&d);
    fs::write(d.join("meta.json"), META.replace("\"sensor\"", "\"sensr\"")).unwrap();
    let e = dataset::read_frame(&d).unwrap_err();
    match &e {
        DatasetError::Meta { path, line, .. } => {
            assert!(path.ends_with("meta.json"));
            assert_eq!(*line, 2);
        }
        other => panic!("wrong error {other}"),
    }
    assert!(e.to_string().contains("sensr"), "{e}");
}

#[test]
fn bad_mask_value_and_missing_label_are_errors() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("f");
    good_frame(&d);
    io::write_mask_png(&d.join("floor_weak.png"), 8, 6, &[7u8; 48]).unwrap();
    let e = dataset::read_frame(&d).unwrap_err().to_string();
    assert!(e.contains("floor_weak.png") && e.contains("value 7"), "{e}");
    fs::remove_file(d.join("floor_weak.png")).unwrap();
    let e = dataset::read_frame(&d).unwrap_err();
    assert!(matches!(e, DatasetError::NoLabel { .. }), "{e}");
}

#[test]
fn expect_note_and_rule_forms() {
    let note: Expect = serde_json::from_str(r#""the desk is not the floor""#).unwrap();
    assert_eq!(note.forbidden(), vec![Verdict::Safe]);
    let rule: Expect =
        serde_json::from_str(r#"{"not": ["safe", "unknown"], "note": "x"}"#).unwrap();
    assert_eq!(rule.forbidden(), vec![Verdict::Safe, Verdict::Unknown]);
    assert_eq!(rule.note(), Some("x"));
}

#[test]
fn round_trip_exact_and_negative() {
    let t = tempfile::tempdir().unwrap();
    let k = Intrinsics {
        fx: 520.0,
        fy: 521.0,
        cx: 3.0,
        cy: 2.0,
    };
    let depth: Vec<u16> = (0..48).map(|i| 800 + 10 * i as u16).collect();
    let mask: Vec<u8> = (0..48).map(|i| [0u8, 128, 255][i % 3]).collect();
    let f = LabelledFrame::new(Meta::new(k), 8, 6, depth.clone(), Some(mask.clone())).unwrap();
    dataset::write_frame(&t.path().join("a"), &f).unwrap();
    assert!(t.path().join("a/floor.png").is_file());
    let b = dataset::read_frame(&t.path().join("a")).unwrap();
    assert_eq!(
        (b.depth, b.floor, b.meta, b.label_kind),
        (depth.clone(), Some(mask), f.meta.clone(), LabelKind::Exact)
    );
    let mut meta = Meta::new(k);
    meta.expect = Some(Expect::Note("not safe".into()));
    let neg = LabelledFrame::new(meta, 8, 6, depth, None).unwrap();
    dataset::write_frame(&t.path().join("n"), &neg).unwrap();
    let back = dataset::read_frame(&t.path().join("n")).unwrap();
    assert_eq!(back.floor, None);
    assert_eq!(back.meta.expect, Some(Expect::Note("not safe".into())));
    assert_eq!(dataset::list_frames(t.path()).unwrap().len(), 2);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// No meta.json text can panic the parser.
    #[test]
    fn meta_parse_never_panics(s in ".{0,200}") {
        let _ = Meta::parse(&s, "meta.json");
    }

    /// Arbitrary depth and mask bytes round-trip or fail with an error, never a panic.
    #[test]
    fn arbitrary_frames_round_trip(depth in proptest::collection::vec(any::<u16>(), 12), m in proptest::collection::vec(prop_oneof![Just(0u8), Just(128u8), Just(255u8)], 12)) {
        let t = tempfile::tempdir().unwrap();
        let f = LabelledFrame::new(Meta::new(Intrinsics::kinect_scaled(4, 3)), 4, 3, depth, Some(m)).unwrap();
        dataset::write_frame(&t.path().join("x"), &f).unwrap();
        let b = dataset::read_frame(&t.path().join("x")).unwrap();
        prop_assert_eq!(b.depth, f.depth);
        prop_assert_eq!(b.floor, f.floor);
    }
}
