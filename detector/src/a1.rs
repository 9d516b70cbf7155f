//! A1, fixed pitch (thesis 3.1.1): a reference ground curve C_R calibrated once on a
//! ground-only frame; a pixel is ground when |D − C_R(row)| < T.

use crate::curve::{self, CurveFit, FitError};
use crate::frame::DepthFrame;

/// Calibrates C_R on a ground-only frame: the mean of each row's valid readings (the
/// thesis's "average vertical line") over rows with readings in at least a tenth of the
/// columns, fitted with [`curve::fit`]. Allocates (calibration runs once).
///
/// ```
/// use detector::{DepthFrame, Intrinsics};
/// let (w, h) = (64, 48);
/// let data: Vec<u16> = (0..w * h).map(|i| 1000 + 20 * (i / w) as u16).collect();
/// let f = DepthFrame::new(&data, w, h, Intrinsics::kinect_scaled(w, h)).unwrap();
/// let cal = detector::a1::calibrate(&f, 5000).unwrap();
/// assert!((cal.curve.eval(10.0) - 1200.0).abs() < 5.0);
/// ```
pub fn calibrate(frame: &DepthFrame<'_>, max_mm: u16) -> Result<CurveFit, FitError> {
    let mut rows = Vec::with_capacity(frame.height());
    let mut z = Vec::with_capacity(frame.height());
    let need = (frame.width() / 10).max(1);
    for v in 0..frame.height() {
        let (mut s, mut n) = (0u64, 0usize);
        for &d in frame.row(v) {
            if d != 0 && d <= max_mm {
                s += u64::from(d);
                n += 1;
            }
        }
        if n >= need {
            rows.push(v as f64);
            z.push(s as f64 / n as f64);
        }
    }
    curve::fit(&rows, &z)
}
