//! Virtual rotation: the "rows" of a rotated (and possibly flipped) image, without resampling.
//!
//! Rotating the depth image by −θ about the principal point and reading its rows is the same
//! as grouping the original pixels by ρ = −sin θ·(u − c_x) + cos θ·(v − c_y). We do the
//! latter: every pixel keeps its reading, none is lost at the border (a resampled rotation
//! into a same-size canvas would drop the corners and pad with zeros, and the number of
//! pixels would change with θ, biasing the histogram score), and the mask is produced in the
//! original image directly, so "mapping the mask back" is exact. A flip upside down reverses
//! the row order.

/// The row index of every pixel under a rotation by θ and an optional flip.
///
/// ```
/// let m = detector::rotate::RowMap::identity(640, 480);
/// assert_eq!(m.rows(), 480);
/// assert_eq!(m.row_of(17.0, 33.0), 33);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowMap {
    theta: f64,
    flipped: bool,
    a: f64,
    b: f64,
    off: f64,
    cx: f64,
    cy: f64,
    rows: usize,
}

impl RowMap {
    /// Plain image rows.
    pub fn identity(width: usize, height: usize) -> Self {
        Self::new(0.0, false, width, height, 0.0, 0.0)
    }

    /// Rows of the image rotated by −`theta` (radians) about (`cx`, `cy`), flipped upside
    /// down when `flipped`. `theta` is the angle of the lines that become rows, measured from
    /// image +x toward image +y.
    pub fn new(theta: f64, flipped: bool, width: usize, height: usize, cx: f64, cy: f64) -> Self {
        let (s, c) = theta.sin_cos();
        let (a, b) = (-s, c);
        let w = width.max(1) as f64 - 1.0;
        let h = height.max(1) as f64 - 1.0;
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (u, v) in [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)] {
            let r = a * (u - cx) + b * (v - cy);
            lo = lo.min(r);
            hi = hi.max(r);
        }
        let rows = ((hi - lo) + 0.5).floor() as usize + 1;
        let mut m = Self {
            theta,
            flipped: false,
            a,
            b,
            off: -lo,
            cx,
            cy,
            rows,
        };
        if flipped {
            m.a = -m.a;
            m.b = -m.b;
            m.off = (rows - 1) as f64 - m.off;
            m.flipped = true;
        }
        m
    }

    /// The same rotation with the flip toggled.
    pub fn toggled_flip(&self, width: usize, height: usize) -> Self {
        Self::new(self.theta, !self.flipped, width, height, self.cx, self.cy)
    }

    /// The rotation angle, radians.
    pub fn theta(&self) -> f64 {
        self.theta
    }

    /// Whether rows run upside down.
    pub fn flipped(&self) -> bool {
        self.flipped
    }

    /// True for plain image rows.
    pub fn is_identity(&self) -> bool {
        self.theta == 0.0 && !self.flipped
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Continuous row coordinate of pixel (`u`, `v`).
    pub fn rho(&self, u: f64, v: f64) -> f64 {
        self.a * (u - self.cx) + self.b * (v - self.cy) + self.off
    }

    /// Row index of pixel (`u`, `v`), clamped into range.
    pub fn row_of(&self, u: f64, v: f64) -> usize {
        let r = (self.rho(u, v) + 0.5).floor();
        (r.max(0.0) as usize).min(self.rows - 1)
    }

    /// Fixed-point (16.16) start value and per-column step of the row coordinate along image
    /// row `v`, with the +0.5 of rounding folded in: the row of column u is
    /// `((start + u·step).max(0) >> 16).min(rows − 1)`.
    pub fn fixed_point_row(&self, v: usize) -> (i64, i64) {
        let start = self.rho(0.0, v as f64) + 0.5;
        (
            (start * 65536.0).round() as i64,
            (self.a * 65536.0).round() as i64,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_makes_columns_rows() {
        let m = RowMap::new(std::f64::consts::FRAC_PI_2, false, 640, 480, 319.5, 239.5);
        assert_eq!(m.rows(), 640);
        // ρ = −(u − cx): column 639 is row 0, column 0 is row 639.
        assert_eq!(m.row_of(639.0, 10.0), 0);
        assert_eq!(m.row_of(0.0, 470.0), 639);
    }

    #[test]
    fn flip_reverses_rows() {
        let m = RowMap::new(0.0, true, 640, 480, 319.5, 239.5);
        assert_eq!(m.rows(), 480);
        assert_eq!(m.row_of(5.0, 0.0), 479);
        assert_eq!(m.row_of(5.0, 479.0), 0);
    }

    #[test]
    fn fixed_point_matches_float() {
        let m = RowMap::new(0.3, true, 64, 48, 31.5, 23.5);
        for v in [0usize, 17, 47] {
            let (s, d) = m.fixed_point_row(v);
            for u in 0..64usize {
                let fp = (((s + u as i64 * d).max(0) >> 16) as usize).min(m.rows() - 1);
                let fl = m.row_of(u as f64, v as f64);
                assert!(fp.abs_diff(fl) <= 1, "{u},{v}: {fp} vs {fl}");
            }
        }
    }
}
