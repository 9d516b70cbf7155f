//! No scenario text, however broken, can panic the loader: it is accepted or refused with a
//! located error.

use proptest::prelude::*;
use std::path::Path;

const VALID: &str = r#"
seed = 3
[vehicle]
start_position_m = [0.0, 0.0, 0.0]
[world.wind]
mean_enu_mps = [1.0, 0.0, 0.0]
[[world.obstacles]]
kind = "box"
center_m = [3.0, 0.0, 0.4]
size_m = [1.0, 1.0, 0.8]
[[mission]]
step = "arm"
[[mission]]
step = "takeoff"
altitude_m = 2.0
[[mission]]
step = "land"
[expect]
time_limit_s = 60
"#;

#[test]
fn the_reference_text_is_valid() {
    let s = scenarios::format::parse(Path::new("valid.toml"), VALID).unwrap();
    assert_eq!(s.name, "valid");
    assert_eq!(s.file.mission.len(), 3);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,400}") {
        let _ = scenarios::format::parse(Path::new("fuzz.toml"), &text);
    }

    #[test]
    fn mutated_valid_text_never_panics(cut in 0usize..VALID.len(), insert in "[ -~]{0,12}") {
        let mut text = VALID.to_string();
        let cut = (0..=cut).rev().find(|i| text.is_char_boundary(*i)).unwrap_or(0);
        text.insert_str(cut, &insert);
        if let Err(e) = scenarios::format::parse(Path::new("fuzz.toml"), &text) {
            prop_assert!(e.to_string().starts_with("fuzz.toml"), "{}", e);
        }
    }

    #[test]
    fn numeric_fields_take_any_number(mass in proptest::num::f64::ANY, alt in proptest::num::f64::ANY) {
        let text = VALID
            .replace("altitude_m = 2.0", &format!("altitude_m = {alt:?}"))
            .replace("[vehicle]", &format!("[vehicle.airframe]\nmass_kg = {mass:?}\n[vehicle]"));
        let _ = scenarios::format::parse(Path::new("fuzz.toml"), &text);
    }
}
