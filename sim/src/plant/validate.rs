//! Parameter validation helpers shared by the plant and sensor configurations.

/// A parameter outside its meaningful range; `field` is a dotted path such as
/// `airframe.mass_kg`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ParamError {
    /// Dotted path of the offending field.
    pub field: String,
    /// What was expected.
    pub message: String,
}

impl ParamError {
    /// A new error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        ParamError {
            field: field.into(),
            message: message.into(),
        }
    }
}

pub(crate) fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// `value` must be finite and strictly positive.
pub fn positive(prefix: &str, name: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(join(prefix, name), "expected a value > 0"))
    }
}

/// `value` must lie in the closed interval [lo, hi].
pub fn in_range(prefix: &str, name: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    within(
        prefix,
        name,
        &crate::limits::Range::closed(lo, hi, ""),
        value,
    )
}

/// `value` must lie in `range` (one of [`crate::limits`]'s physical ranges).
pub fn within(
    prefix: &str,
    name: &str,
    range: &crate::limits::Range,
    value: f64,
) -> Result<(), ParamError> {
    range
        .check(value)
        .map_err(|message| ParamError::new(join(prefix, name), message))
}
