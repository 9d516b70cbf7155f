//! ArduCopter 2.9-era parameter names (the thesis's vehicle: ArduCopter 2.x on an APM) and
//! what they are called today, so a `.parm` saved from such a vehicle loads.
//!
//! | 2.9 | today | value |
//! |---|---|---|
//! | `STB_RLL_P`, `STB_PIT_P`, `STB_YAW_P` | `ATC_ANG_RLL_P`, … | same (angle error → rate, 1/s) |
//! | `STB_RLL_I`, … | `ATC_ANG_RLL_I`, … | same (1/s²) |
//! | `STB_RLL_IMAX`, … | `ATC_ANG_RLL_IMAX`, … | ÷ 100 (centidegrees/s → deg/s) |
//! | `RATE_RLL_P`, `_I`, `_D` (and PIT, YAW) | `ATC_RAT_RLL_P`, … | same, as ArduCopter 3.4's conversion kept them |
//! | `RATE_RLL_IMAX`, … | `ATC_RAT_RLL_IMAX`, … | ÷ 4500 (2.9's ±4500 output range → today's ±1) |

/// Today's name of a 2.9-era parameter and the divisor that turns its value into today's.
pub fn modern_name(name: &str) -> Option<(&'static str, f64)> {
    const MAP: &[(&str, &str, f64)] = &[
        ("STB_RLL_P", "ATC_ANG_RLL_P", 1.0),
        ("STB_PIT_P", "ATC_ANG_PIT_P", 1.0),
        ("STB_YAW_P", "ATC_ANG_YAW_P", 1.0),
        ("STB_RLL_I", "ATC_ANG_RLL_I", 1.0),
        ("STB_PIT_I", "ATC_ANG_PIT_I", 1.0),
        ("STB_YAW_I", "ATC_ANG_YAW_I", 1.0),
        ("STB_RLL_IMAX", "ATC_ANG_RLL_IMAX", 100.0),
        ("STB_PIT_IMAX", "ATC_ANG_PIT_IMAX", 100.0),
        ("STB_YAW_IMAX", "ATC_ANG_YAW_IMAX", 100.0),
        ("RATE_RLL_P", "ATC_RAT_RLL_P", 1.0),
        ("RATE_RLL_I", "ATC_RAT_RLL_I", 1.0),
        ("RATE_RLL_D", "ATC_RAT_RLL_D", 1.0),
        ("RATE_RLL_IMAX", "ATC_RAT_RLL_IMAX", 4500.0),
        ("RATE_PIT_P", "ATC_RAT_PIT_P", 1.0),
        ("RATE_PIT_I", "ATC_RAT_PIT_I", 1.0),
        ("RATE_PIT_D", "ATC_RAT_PIT_D", 1.0),
        ("RATE_PIT_IMAX", "ATC_RAT_PIT_IMAX", 4500.0),
        ("RATE_YAW_P", "ATC_RAT_YAW_P", 1.0),
        ("RATE_YAW_I", "ATC_RAT_YAW_I", 1.0),
        ("RATE_YAW_D", "ATC_RAT_YAW_D", 1.0),
        ("RATE_YAW_IMAX", "ATC_RAT_YAW_IMAX", 4500.0),
    ];
    MAP.iter()
        .find(|(old, _, _)| *old == name)
        .map(|(_, new, k)| (*new, *k))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_modern_name_exists() {
        for old in ["STB_RLL_P", "STB_YAW_IMAX", "RATE_PIT_D", "RATE_YAW_IMAX"] {
            let (new, _) = modern_name(old).unwrap();
            assert!(crate::params::Params::index_of(new).is_some(), "{new}");
        }
        assert_eq!(modern_name("ATC_ANG_RLL_P"), None);
    }
}
