//! Source locations for scenario errors: byte offsets → line and column, and dotted field
//! paths (`world.obstacles[2].size_m`) → the place in the file where that field is written.

use toml::de::{DeTable, DeValue};

/// A 1-based line and column in a text file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LineCol {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
}

/// The line and column of byte `offset` in `source` (clamped to the end of the text).
pub fn line_col(source: &str, offset: usize) -> LineCol {
    let offset = offset.min(source.len());
    let before = source.get(..offset).unwrap_or(source);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    LineCol { line, column }
}

/// One segment of a dotted field path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Segment<'a> {
    Key(&'a str),
    Index(usize),
}

fn parse_path(path: &str) -> Vec<Segment<'_>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            out.push(Segment::Key(key));
        }
        while let Some(close) = rest.find(']') {
            if let Ok(i) = rest[1..close].parse() {
                out.push(Segment::Index(i));
            }
            rest = &rest[close + 1..];
        }
    }
    out
}

/// Where the field at the dotted `path` is written in `source`: the deepest existing prefix of
/// the path is located (so a missing key points at its table). `None` if `source` is not TOML.
pub fn locate_field(source: &str, path: &str) -> Option<LineCol> {
    let root = DeTable::parse(source).ok()?;
    let mut best = root.span().start;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut value: Option<&DeValue<'_>> = None;
    for segment in parse_path(path) {
        match segment {
            Segment::Key(k) => {
                let t = match (table, value) {
                    (Some(t), None) => t,
                    (_, Some(v)) => match v.as_table() {
                        Some(t) => t,
                        None => break,
                    },
                    (None, None) => break,
                };
                match t.get_key_value(k) {
                    Some((key, v)) => {
                        best = key.span().start;
                        value = Some(v.get_ref());
                        table = None;
                    }
                    None => break,
                }
            }
            Segment::Index(i) => {
                let Some(array) = value.and_then(|v| v.as_array()) else {
                    break;
                };
                match array.get(i) {
                    Some(item) => {
                        best = item.span().start;
                        value = Some(item.get_ref());
                    }
                    None => break,
                }
            }
        }
    }
    Some(line_col(source, best))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let s = "a = 1\nbb = 2\n";
        assert_eq!(line_col(s, 0), LineCol { line: 1, column: 1 });
        assert_eq!(line_col(s, 6), LineCol { line: 2, column: 1 });
        assert_eq!(line_col(s, 9), LineCol { line: 2, column: 4 });
    }

    #[test]
    fn locates_nested_array_field() {
        let s = "seed = 1\n\n[[world.obstacles]]\nkind = \"box\"\n\n[[world.obstacles]]\nkind = \"box\"\nsize_m = [1, -1, 1]\n";
        let at = locate_field(s, "world.obstacles[1].size_m").unwrap();
        assert_eq!(at, LineCol { line: 8, column: 1 });
    }

    #[test]
    fn missing_key_points_at_its_parent() {
        let s = "[vehicle]\nstart_yaw_deg = 3\n";
        let at = locate_field(s, "vehicle.airframe.mass_kg").unwrap();
        assert_eq!(at.line, 1);
    }
}
