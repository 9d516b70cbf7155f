//! Range-dependent quantities tabulated per millimetre, so the per-pixel pass looks them up
//! instead of calling `powf`.
//!
//! A dropout probability only enters through a blob field's quantile (steps of 1/2048), and
//! over half a millimetre the tabulated functions change by far less than that, so reading
//! the table at the nearest millimetre decides the same pixels except on a vanishing set of
//! boundaries. Beyond [`TABLE_MAX_MM`] the function is evaluated directly.

/// Last tabulated range, millimetres (twice the Kinect's 5 m cap: the range limit may be off).
pub const TABLE_MAX_MM: usize = 10_000;

/// `f(z)` tabulated at z = 0, 1, …, [`TABLE_MAX_MM`] mm.
#[derive(Debug, Clone)]
pub struct ByRange {
    values: Vec<f64>,
}

impl ByRange {
    /// Tabulates `f` (a function of the range in metres).
    pub fn new(f: impl Fn(f64) -> f64) -> Self {
        ByRange {
            values: (0..=TABLE_MAX_MM).map(|mm| f(mm as f64 * 1e-3)).collect(),
        }
    }

    /// `f` at the millimetre nearest `z_m` (> 0); `direct` is `f` itself, for ranges beyond the
    /// table.
    #[inline]
    pub fn at(&self, z_m: f64, direct: impl Fn(f64) -> f64) -> f64 {
        let mm = (z_m * 1e3 + 0.5) as usize;
        match self.values.get(mm) {
            Some(&v) => v,
            None => direct(z_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_nearest_millimetre_and_falls_back_beyond_the_table() {
        let t = ByRange::new(|z| z * z);
        assert_eq!(t.at(1.0004, |_| f64::NAN), 1.0);
        assert_eq!(t.at(1.0006, |_| f64::NAN), (1001.0 * 1e-3f64).powi(2));
        assert_eq!(t.at(12.0, |z| z * z), 144.0);
    }
}
