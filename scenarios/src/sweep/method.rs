//! The methods a threshold sweep runs, by CLI name.

use detector::Method;

/// One method of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepMethod {
    /// A [`detector::Detector`] method exactly as `landsim detect --method` runs it
    /// (`a1` is calibrated once on the dataset's frame with the most floor).
    Detector(Method),
    /// The forward-view ground model ([`detector::forward`]) that `landsim eval` runs as
    /// `a2` / `a3` (`roll` = the A3 roll search first).
    Forward {
        /// Search the roll first (A3).
        roll: bool,
    },
}

/// Every name [`parse_methods`] knows, in table order.
pub const KNOWN: [&str; 9] = [
    "a1",
    "a2",
    "a3",
    "lz",
    "lz-attitude",
    "vdisp",
    "ransac",
    "a2-forward",
    "a3-forward",
];

impl SweepMethod {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            SweepMethod::Detector(m) => m.name(),
            SweepMethod::Forward { roll: false } => "a2-forward",
            SweepMethod::Forward { roll: true } => "a3-forward",
        }
    }

    /// Parses one CLI name.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "a2-forward" => Some(SweepMethod::Forward { roll: false }),
            "a3-forward" => Some(SweepMethod::Forward { roll: true }),
            other => other.parse::<Method>().ok().map(SweepMethod::Detector),
        }
    }
}

/// Why a method list was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MethodError {
    /// A name that is no method.
    #[error("unknown method `{0}` (known: {known})", known = KNOWN.join(", "))]
    Unknown(String),
    /// A method listed twice.
    #[error("method `{0}` is listed twice")]
    Twice(String),
    /// An empty list.
    #[error("no method given (known: {known})", known = KNOWN.join(", "))]
    Empty,
}

/// Parses a comma-separated method list, keeping its order.
///
/// ```
/// use scenarios::sweep::method::parse_methods;
/// let m = parse_methods("a2,vdisp").unwrap();
/// assert_eq!(m.iter().map(|m| m.name()).collect::<Vec<_>>(), ["a2", "vdisp"]);
/// assert!(parse_methods("a2,a9").is_err());
/// ```
pub fn parse_methods(list: &str) -> Result<Vec<SweepMethod>, MethodError> {
    let mut out: Vec<SweepMethod> = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let m = SweepMethod::parse(name).ok_or_else(|| MethodError::Unknown(name.to_string()))?;
        if out.contains(&m) {
            return Err(MethodError::Twice(name.to_string()));
        }
        out.push(m);
    }
    if out.is_empty() {
        return Err(MethodError::Empty);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn any_list_parses_to_known_methods_or_an_error(list in "[a-z0-9,-]{0,40}") {
            if let Ok(m) = parse_methods(&list) {
                proptest::prop_assert!(m.iter().all(|m| KNOWN.contains(&m.name())));
            }
        }
    }

    #[test]
    fn every_known_name_round_trips() {
        for name in KNOWN {
            assert_eq!(SweepMethod::parse(name).map(|m| m.name()), Some(name));
        }
    }

    #[test]
    fn errors_name_the_method_and_the_known_ones() {
        let e = parse_methods("a2,bogus").unwrap_err();
        assert_eq!(e, MethodError::Unknown("bogus".into()));
        assert!(e.to_string().contains("a2-forward"));
        assert_eq!(parse_methods("a2,a2"), Err(MethodError::Twice("a2".into())));
        assert_eq!(parse_methods(" , "), Err(MethodError::Empty));
    }
}
