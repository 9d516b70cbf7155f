//! Value parsers for numeric command-line arguments: every number is range-checked while the
//! command line is parsed, before any work, so `--speedup NaN` or `--seeds 18446744073709551615`
//! is exit 2 with a message naming the flag and its range, e.g.
//! `invalid value 'NaN' for '--speedup <SPEEDUP>': expected a value in [0.01, 1000], got NaN`.
//!
//! A real-valued flag takes `#[arg(value_parser = args::real(RANGE))]` with one of
//! [`sim::limits`]' ranges or one below; an integer flag takes a clap ranged parser, e.g.
//! [`seeds`].

use clap::builder::RangedU64ValueParser;
use sim::limits::Range;

/// A parser for an `f64` flag that must lie in `range` (NaN and ±∞ are never inside).
pub fn real(range: Range) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |text: &str| {
        let value: f64 = text
            .trim()
            .parse()
            .map_err(|_| format!("expected a number in {range}"))?;
        range.check(value)?;
        Ok(value)
    }
}

/// `serve --speedup`: simulated seconds per wall-clock second.
pub const SPEEDUP: Range = Range::closed(0.01, 1_000.0, "");

/// `serve --companion-timeout`: the longest wall-clock wait for a companion, seconds.
pub const COMPANION_TIMEOUT_S: Range = Range::closed(0.01, 3_600.0, "s");

/// `detect --depth-scale`: depth units per metre in a PNG (1000 = mm, 5000 = TUM RGB-D).
pub const DEPTH_SCALE: Range = Range::closed(1.0, 100_000.0, "units/m");

/// `detect --cx/--cy`: a principal point in pixels (the detector also wants it near the image).
pub const PRINCIPAL_PX: Range = Range::closed(-100_000.0, 100_000.0, "px");

/// `detect --roll-deg`: the vehicle's roll at capture.
pub const ROLL_DEG: Range = Range::closed(-180.0, 180.0, "°");

/// `detect --pitch-deg`: the vehicle's pitch at capture.
pub const PITCH_DEG: Range = Range::closed(-90.0, 90.0, "°");

/// `sweep --growth`: the depth growth k of T(z) = max(T0, k z²), mm/m².
pub const GROWTH_MM_PER_M2: Range = Range::closed(0.0, 1_000.0, "mm/m²");

/// A fraction such as an IoU target.
pub const FRACTION: Range = Range::closed(0.0, 1.0, "");

/// Most seeds per scenario (`suite --seeds`, `sweep --seeds`).
pub fn seeds() -> RangedU64ValueParser<u64> {
    RangedU64ValueParser::<u64>::new().range(1..=scenarios::suite::MAX_SEEDS)
}

/// Worker threads (`--jobs`).
pub fn jobs() -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(1..=1024)
}

/// Frames per input (`dataset --frames`), as a dataset scene's `frames`.
pub fn frames() -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(1..=100_000)
}

/// Timed repetitions (`bench --repeats`).
pub fn repeats() -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(1..=1_000)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_refuses_non_finite_and_out_of_range() {
        let p = real(SPEEDUP);
        assert_eq!(p("2.5"), Ok(2.5));
        for bad in ["NaN", "inf", "-inf", "1e-308", "1e9", "fast", ""] {
            let e = p(bad).unwrap_err();
            assert!(e.contains("[0.01, 1000]"), "{bad}: {e}");
        }
    }
}
