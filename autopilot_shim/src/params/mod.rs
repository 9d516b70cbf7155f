//! Parameters with ArduCopter names: one table ([`table::TABLE`]), range-checked setters and
//! an ArduPilot `.parm` loader.
//!
//! ```
//! use autopilot_shim::params::Params;
//! let mut p = Params::defaults();
//! assert_eq!(p.get("ATC_ANG_RLL_P"), Some(4.5));
//! p.set("LAND_SPEED", 40.0).unwrap();
//! assert!(p.set("LAND_SPEED", 1.0e6).is_err());
//! ```

pub mod legacy;
mod parm_file;
pub mod table;

use std::path::PathBuf;

pub use table::{ParamInfo, P, TABLE};

/// Why a parameter could not be set or loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// No parameter has this name.
    #[error("unknown parameter {0}")]
    Unknown(String),
    /// The value is NaN or infinite.
    #[error("{name}: value {value} is not finite")]
    NotFinite {
        /// Parameter name.
        name: String,
        /// Offending value.
        value: f64,
    },
    /// The value lies outside the documented range.
    #[error("{name}: {value} outside [{min}, {max}] {unit}")]
    OutOfRange {
        /// Parameter name.
        name: String,
        /// Offending value.
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
        /// Unit of the bounds.
        unit: &'static str,
    },
    /// The value is valid alone but contradicts another parameter.
    #[error("{name}: {message}")]
    Inconsistent {
        /// Parameter name.
        name: String,
        /// The contradiction.
        message: String,
    },
    /// A `.parm` file could not be read.
    #[error("{file}: {message}")]
    Io {
        /// File path.
        file: PathBuf,
        /// The OS error.
        message: String,
    },
    /// A line of a `.parm` file is malformed or sets a bad value.
    #[error("{}:{line}: {message}", file.display())]
    Line {
        /// File path.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong, e.g. "unknown parameter ATC_FOO".
        message: String,
    },
}

/// The largest `.parm` file read: 1 MiB. A full ArduCopter parameter dump is about 40 KiB
/// (some 1 300 lines); anything near a mebibyte is not a parameter file.
pub const PARM_FILE_LIMIT: landsim_files::Limit =
    landsim_files::Limit::new(landsim_files::MIB, "a parm file");

/// The current value of every parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    values: Vec<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Params::defaults()
    }
}

impl Params {
    /// Every parameter at its default.
    pub fn defaults() -> Params {
        Params {
            values: TABLE.iter().map(|i| i.default).collect(),
        }
    }

    /// Number of parameters.
    pub fn count(&self) -> usize {
        self.values.len()
    }

    /// Value by name (exact ArduCopter spelling).
    pub fn get(&self, name: &str) -> Option<f64> {
        Self::index_of(name).map(|i| self.values[i])
    }

    /// Value by typed id; never fails.
    pub fn v(&self, id: P) -> f64 {
        self.values[id as usize]
    }

    /// Index of `name` in the table.
    pub fn index_of(name: &str) -> Option<usize> {
        TABLE.iter().position(|i| i.name == name)
    }

    /// Name, value and metadata at `index`.
    pub fn at(&self, index: usize) -> Option<(&'static str, f64, &'static ParamInfo)> {
        let info = TABLE.get(index)?;
        Some((info.name, self.values[index], info))
    }

    /// Set a parameter, range-checked against its table entry.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let i = Self::index_of(name).ok_or_else(|| ParamError::Unknown(name.to_string()))?;
        let info = &TABLE[i];
        if !value.is_finite() {
            return Err(ParamError::NotFinite {
                name: name.to_string(),
                value,
            });
        }
        if value < info.min || value > info.max {
            return Err(ParamError::OutOfRange {
                name: name.to_string(),
                value,
                min: info.min,
                max: info.max,
                unit: info.unit,
            });
        }
        self.values[i] = value;
        Ok(())
    }

    /// Set by typed id, clamped into range (used for learned values such as MOT_THST_HOVER).
    pub fn set_clamped(&mut self, id: P, value: f64) {
        let info = id.info();
        if value.is_finite() {
            self.values[id as usize] = value.clamp(info.min, info.max);
        }
    }

    /// Iterate `(name, value, info)` in table order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64, &'static ParamInfo)> + '_ {
        TABLE
            .iter()
            .zip(self.values.iter())
            .map(|(info, v)| (info.name, *v, info))
    }

    /// Load an ArduPilot `.parm` file (`NAME VALUE` or `NAME,VALUE` per line, `#` comments).
    ///
    /// The file must be a regular file of at most [`PARM_FILE_LIMIT`] (a FIFO or a device
    /// is refused without reading it).
    ///
    /// Returns how many parameters were set. The whole file is checked first: on any error
    /// nothing is applied, and the error names the file and line
    /// (`x.parm:12: unknown parameter ATC_FOO`).
    pub fn load_parm_file(&mut self, path: &std::path::Path) -> Result<usize, ParamError> {
        let text = landsim_files::read_text_limited(path, PARM_FILE_LIMIT).map_err(|e| {
            ParamError::Io {
                file: path.to_path_buf(),
                message: e.reason(),
            }
        })?;
        self.load_parm_str(&text, path)
    }

    /// Like [`Params::load_parm_file`] on text already in memory; `origin` names it in errors.
    pub fn load_parm_str(
        &mut self,
        text: &str,
        origin: &std::path::Path,
    ) -> Result<usize, ParamError> {
        let entries = parm_file::parse(text, origin)?;
        let mut staged = self.clone();
        for e in &entries {
            staged
                .set(&e.name, e.value)
                .map_err(|err| ParamError::Line {
                    file: origin.to_path_buf(),
                    line: e.line,
                    message: err.to_string(),
                })?;
        }
        *self = staged;
        Ok(entries.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn no_parm_text_panics_and_errors_name_a_line(text in "[A-Z_ ,.#0-9a-z\n-]{0,200}") {
            let mut p = Params::defaults();
            match p.load_parm_str(&text, std::path::Path::new("t.parm")) {
                Ok(_) => {}
                Err(e) => prop_assert!(e.to_string().starts_with("t.parm:"), "{}", e),
            }
        }
    }

    #[test]
    fn defaults_lie_inside_their_ranges_and_names_fit_mavlink() {
        for (name, v, info) in Params::defaults().iter() {
            assert!(v >= info.min && v <= info.max, "{name}");
            assert!(name.len() <= 16, "{name} longer than a PARAM_VALUE id");
            assert!(!info.description.is_empty());
        }
    }

    #[test]
    fn names_are_unique() {
        let mut names: Vec<_> = TABLE.iter().map(|i| i.name).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len());
    }

    #[test]
    fn set_rejects_nan_and_out_of_range() {
        let mut p = Params::defaults();
        assert!(matches!(
            p.set("ATC_INPUT_TC", f64::NAN),
            Err(ParamError::NotFinite { .. })
        ));
        assert!(matches!(
            p.set("ATC_INPUT_TC", 5.0),
            Err(ParamError::OutOfRange { .. })
        ));
        assert!(matches!(p.set("NOPE", 1.0), Err(ParamError::Unknown(_))));
        assert_eq!(p.get("ATC_INPUT_TC"), Some(0.15));
    }

    #[test]
    fn parm_file_loads_and_reports_line_of_unknown_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.parm");
        std::fs::write(
            &path,
            "# tuned\nATC_RAT_RLL_P 0.2\nLAND_SPEED,40\n\nATC_FOO 1\n",
        )
        .unwrap();
        let mut p = Params::defaults();
        let err = p.load_parm_file(&path).unwrap_err().to_string();
        assert!(
            err.ends_with("x.parm:5: unknown parameter ATC_FOO"),
            "{err}"
        );
        assert_eq!(
            p.get("ATC_RAT_RLL_P"),
            Some(0.135),
            "nothing applied on error"
        );
        std::fs::write(&path, "ATC_RAT_RLL_P 0.2\nLAND_SPEED,40\n").unwrap();
        assert_eq!(p.load_parm_file(&path), Ok(2));
        assert_eq!(p.get("ATC_RAT_RLL_P"), Some(0.2));
        assert_eq!(p.get("LAND_SPEED"), Some(40.0));
    }
}
