//! The method list of a threshold sweep: names of [`detector::Method`]'s registry.

use detector::Method;

/// Why a method list was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MethodError {
    /// A name that is no method, or a retired one (the error names its successor).
    #[error(transparent)]
    Unknown(#[from] detector::MethodError),
    /// A method listed twice.
    #[error("method `{0}` is listed twice")]
    Twice(String),
    /// An empty list.
    #[error("no method given (known: {known})", known = Method::names().join(", "))]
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
pub fn parse_methods(list: &str) -> Result<Vec<Method>, MethodError> {
    let mut out: Vec<Method> = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let m: Method = name.parse()?;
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
        fn any_list_parses_to_registry_methods_or_an_error(list in "[a-z0-9,-]{0,40}") {
            if let Ok(m) = parse_methods(&list) {
                proptest::prop_assert!(m.iter().all(|m| Method::ALL.contains(m)));
            }
        }
    }

    #[test]
    fn every_registry_name_parses() {
        let all = Method::names().join(",");
        assert_eq!(parse_methods(&all).unwrap(), Method::ALL);
    }

    #[test]
    fn errors_name_the_method_and_the_known_ones() {
        let e = parse_methods("a2,bogus").unwrap_err();
        assert!(matches!(e, MethodError::Unknown(_)));
        assert!(e.to_string().contains("`bogus`"), "{e}");
        assert!(e.to_string().contains("forward-level"), "{e}");
        let e = parse_methods("a3-forward").unwrap_err();
        assert!(e.to_string().contains("`forward`"), "{e}");
        assert_eq!(parse_methods("a2,a2"), Err(MethodError::Twice("a2".into())));
        assert_eq!(parse_methods(" , "), Err(MethodError::Empty));
    }
}
