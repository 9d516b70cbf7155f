//! Parser of ArduPilot `.parm` text: `NAME VALUE` (Mission Planner also writes `NAME,VALUE`).
//! ArduCopter 2.9-era names (`STB_*`, `RATE_*`) are mapped onto today's ([`super::legacy`]).

use std::path::Path;

use super::ParamError;

/// One `NAME VALUE` line.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    pub name: String,
    pub value: f64,
    pub line: usize,
}

/// Parse every non-empty, non-comment line; names are checked against the table.
pub(crate) fn parse(text: &str, origin: &Path) -> Result<Vec<Entry>, ParamError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let err = |message: String| ParamError::Line {
            file: origin.to_path_buf(),
            line,
            message,
        };
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let mut fields = content
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty());
        let (Some(name), Some(value_text)) = (fields.next(), fields.next()) else {
            return Err(err(format!("expected `NAME VALUE`, found `{content}`")));
        };
        if fields.next().is_some() {
            return Err(err(format!("expected `NAME VALUE`, found `{content}`")));
        }
        let (name, divisor) = if super::Params::index_of(name).is_some() {
            (name, 1.0)
        } else if let Some(modern) = super::legacy::modern_name(name) {
            modern
        } else {
            return Err(err(format!("unknown parameter {name}")));
        };
        let value: f64 = value_text
            .parse()
            .map_err(|_| err(format!("{name}: `{value_text}` is not a number")))?;
        out.push(Entry {
            name: name.to_string(),
            value: value / divisor,
            line,
        });
    }
    Ok(out)
}
