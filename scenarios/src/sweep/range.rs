//! `FROM:TO:STEP` value ranges of the sweeps.

/// Most values one range may produce.
pub const MAX_VALUES: usize = 1000;

/// Why a range was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RangeError {
    /// Not three numbers separated by colons.
    #[error("`{0}`: expected FROM:TO:STEP, e.g. 10:100:5")]
    Syntax(String),
    /// A number that is not finite.
    #[error("`{0}`: FROM, TO and STEP must be finite numbers")]
    NotFinite(String),
    /// FROM above TO.
    #[error("`{text}`: FROM ({from}) is greater than TO ({to})")]
    Reversed {
        /// The range as written.
        text: String,
        /// FROM.
        from: f64,
        /// TO.
        to: f64,
    },
    /// STEP zero or negative.
    #[error("`{text}`: STEP must be > 0 (at least 1e-6), got {step}")]
    Step {
        /// The range as written.
        text: String,
        /// STEP.
        step: f64,
    },
    /// Too many values.
    #[error("`{text}`: {count} values; at most {MAX_VALUES}")]
    TooMany {
        /// The range as written.
        text: String,
        /// How many it would give.
        count: f64,
    },
}

/// The values FROM, FROM + STEP, … up to TO (included when it falls on a step, within a
/// millionth of a step). Each value is computed as FROM + i·STEP and rounded to 9 decimals,
/// so `0.1:0.3:0.1` gives exactly `[0.1, 0.2, 0.3]`.
///
/// ```
/// use scenarios::sweep::range::parse_range;
/// assert_eq!(parse_range("20:60:20").unwrap(), vec![20.0, 40.0, 60.0]);
/// assert!(parse_range("60:20:10").is_err());
/// ```
pub fn parse_range(text: &str) -> Result<Vec<f64>, RangeError> {
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let [a, b, c] = parts.as_slice() else {
        return Err(RangeError::Syntax(text.to_string()));
    };
    let num = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| RangeError::Syntax(text.to_string()))
    };
    let (from, to, step) = (num(a)?, num(b)?, num(c)?);
    if !(from.is_finite() && to.is_finite() && step.is_finite()) {
        return Err(RangeError::NotFinite(text.to_string()));
    }
    if from > to {
        return Err(RangeError::Reversed {
            text: text.to_string(),
            from,
            to,
        });
    }
    if step < 1e-6 {
        return Err(RangeError::Step {
            text: text.to_string(),
            step,
        });
    }
    let count = ((to - from) / step + 1e-6).floor() + 1.0;
    if !count.is_finite() || count > MAX_VALUES as f64 {
        return Err(RangeError::TooMany {
            text: text.to_string(),
            count,
        });
    }
    Ok((0..count as usize)
        .map(|i| {
            let x = from + i as f64 * step;
            if x.abs() < 1e6 {
                (x * 1e9).round() / 1e9
            } else {
                x
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn values_and_ends() {
        assert_eq!(parse_range("10:30:10").unwrap(), vec![10.0, 20.0, 30.0]);
        assert_eq!(parse_range("10:35:10").unwrap(), vec![10.0, 20.0, 30.0]);
        assert_eq!(parse_range("5:5:1").unwrap(), vec![5.0]);
        assert_eq!(parse_range("0.1:0.3:0.1").unwrap(), vec![0.1, 0.2, 0.3]);
        assert_eq!(parse_range(" 1 : 2 : 0.5 ").unwrap(), vec![1.0, 1.5, 2.0]);
    }

    #[test]
    fn bad_ranges_say_why() {
        assert!(matches!(
            parse_range("30:10:5"),
            Err(RangeError::Reversed { .. })
        ));
        assert!(matches!(
            parse_range("10:30:0"),
            Err(RangeError::Step { .. })
        ));
        assert!(matches!(
            parse_range("10:30:-5"),
            Err(RangeError::Step { .. })
        ));
        assert!(matches!(parse_range("10:30"), Err(RangeError::Syntax(_))));
        assert!(matches!(parse_range("a:30:5"), Err(RangeError::Syntax(_))));
        assert!(matches!(
            parse_range("1:inf:5"),
            Err(RangeError::NotFinite(_))
        ));
        assert!(matches!(
            parse_range("0:1e9:1"),
            Err(RangeError::TooMany { .. })
        ));
    }

    proptest! {
        #[test]
        fn any_text_gives_values_in_order_or_an_error(s in ".{0,30}") {
            if let Ok(v) = parse_range(&s) {
                prop_assert!(!v.is_empty() && v.len() <= MAX_VALUES);
                prop_assert!(v.windows(2).all(|w| w[0] < w[1]));
            }
        }

        #[test]
        fn every_value_lies_within_the_range(from in -1e3f64..1e3, span in 0f64..1e3, step in 1e-2f64..1e2) {
            let to = from + span;
            match parse_range(&format!("{from}:{to}:{step}")) {
                Ok(v) => {
                    prop_assert!((v[0] - from).abs() < 1e-6);
                    prop_assert!(v.iter().all(|&x| x >= from - 1e-6 && x <= to + 1e-6));
                    let last = v[v.len() - 1];
                    prop_assert!(to - last < step + 1e-6);
                }
                Err(e) => {
                    let too_many = matches!(e, RangeError::TooMany { .. });
                    prop_assert!(too_many, "{}", e);
                }
            }
        }
    }
}
