//! Smoothing filters for learning curves: Savitzky-Golay (matching
//! `scipy.signal.savgol_filter` with its default `mode='interp'`) and a centred moving
//! average.
//!
//! Both filters are linear with fixed coefficients, so smoothing each repetition's curve
//! and averaging gives the same curve as smoothing the mean curve; the analysis relies on
//! this to draw confidence bands of the smoothed curves. Smoothed values are computed only
//! at the plotted points ([`Smoother`]), which keeps a 50 000-step curve with a 1001-point
//! window cheap (400 points x 1001 coefficients per repetition).
//!
//! ## Validation and fallback
//! [`savgol_filter`] and [`moving_average`] reject a window that is even, not larger than
//! the polynomial order, or longer than the data ([`SmoothError`]). The analysis instead
//! uses [`effective`]: the window is shortened to the curve length (and made odd by
//! subtracting one) and, when no valid Savitzky-Golay window remains (window <= order),
//! the curve is left unsmoothed. The smoothing actually applied is recorded in the results.
//!
//! ## Layout
//! This file holds the errors, the whole-curve filters and the choice of the smoothing
//! applied ([`effective`]); `smoother.rs` holds the [`Smoother`] evaluated at chosen points
//! and its lane kernels; `savgol.rs` holds the Savitzky-Golay coefficients.

mod savgol;
mod smoother;

pub use smoother::Smoother;

use crate::suite::model::{Smoothing, SmoothingMethod};
use serde::{Deserialize, Serialize};
use std::fmt;

/// An invalid smoothing request.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SmoothError {
    EvenWindow(usize),
    WindowNotAboveOrder { window: usize, order: usize },
    WindowTooLong { window: usize, len: usize },
}

impl fmt::Display for SmoothError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SmoothError::EvenWindow(w) => write!(f, "smoothing window {w} must be odd"),
            SmoothError::WindowNotAboveOrder { window, order } => write!(
                f,
                "smoothing window {window} must be larger than the polynomial order {order}"
            ),
            SmoothError::WindowTooLong { window, len } => write!(
                f,
                "smoothing window {window} is longer than the curve ({len} points)"
            ),
        }
    }
}

impl std::error::Error for SmoothError {}

/// Check a Savitzky-Golay window for data of length `len`.
pub fn validate_savgol(window: usize, order: usize, len: usize) -> Result<(), SmoothError> {
    if window.is_multiple_of(2) {
        return Err(SmoothError::EvenWindow(window));
    }
    if window <= order {
        return Err(SmoothError::WindowNotAboveOrder { window, order });
    }
    if window > len {
        return Err(SmoothError::WindowTooLong { window, len });
    }
    Ok(())
}

/// Savitzky-Golay filter of `x`, as `scipy.signal.savgol_filter(x, window, order)`
/// (`deriv=0`, `mode='interp'`): interior points use the convolution coefficients; the
/// first and last `window/2` points are the values of the polynomial fitted to the first
/// (last) `window` points.
pub fn savgol_filter(x: &[f64], window: usize, order: usize) -> Result<Vec<f64>, SmoothError> {
    validate_savgol(window, order, x.len())?;
    let idx: Vec<usize> = (0..x.len()).collect();
    Ok(Smoother::savgol(window, order, x.len(), &idx).apply(x))
}

/// Centred moving average with an odd `window`; near the ends the window is truncated to
/// the available points (the mean of `x[i-h ..= i+h]` clipped to the data).
pub fn moving_average(x: &[f64], window: usize) -> Result<Vec<f64>, SmoothError> {
    if window.is_multiple_of(2) {
        return Err(SmoothError::EvenWindow(window));
    }
    if window > x.len() {
        return Err(SmoothError::WindowTooLong {
            window,
            len: x.len(),
        });
    }
    let idx: Vec<usize> = (0..x.len()).collect();
    Ok(Smoother::moving_average(window, x.len(), &idx).apply(x))
}

/// The smoothing actually applied to a curve of a given length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AppliedSmoothing {
    pub method: SmoothingMethod,
    pub window: usize,
    pub order: usize,
}

impl AppliedSmoothing {
    /// Human description, e.g. `Savitzky-Golay (window 1001, order 1)`.
    pub fn describe(&self) -> String {
        match self.method {
            SmoothingMethod::SavitzkyGolay => format!(
                "Savitzky-Golay (window {}, polynomial order {})",
                self.window, self.order
            ),
            SmoothingMethod::MovingAverage => {
                format!("centred moving average (window {})", self.window)
            }
            SmoothingMethod::None => "none".to_string(),
        }
    }
}

/// The smoothing to apply to a curve of `len` points: `spec` with its window shortened
/// to fit (see the module documentation).
pub fn effective(spec: &Smoothing, len: usize) -> AppliedSmoothing {
    let none = AppliedSmoothing {
        method: SmoothingMethod::None,
        window: 1,
        order: 0,
    };
    if len == 0 {
        return none;
    }
    let mut w = spec.window.min(len).max(1);
    if w.is_multiple_of(2) {
        w -= 1;
    }
    match spec.method {
        SmoothingMethod::None => none,
        SmoothingMethod::MovingAverage if w > 1 => AppliedSmoothing {
            method: SmoothingMethod::MovingAverage,
            window: w,
            order: 0,
        },
        SmoothingMethod::SavitzkyGolay if w > spec.order && w > 1 => AppliedSmoothing {
            method: SmoothingMethod::SavitzkyGolay,
            window: w,
            order: spec.order,
        },
        _ => none,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Input of the fixtures below.
    const X: [f64; 23] = [
        -1.0, -1.0, -1.0, 35.0, -1.0, -1.0, 2.0, -1.0, -1.0, -1.0, 35.0, -1.0, 0.5, -1.0, -1.0,
        3.0, -1.0, -1.0, -1.0, -1.0, 35.0, -1.0, -1.5,
    ];

    // Fixtures produced once with scipy 1.17.1 / numpy:
    //   scipy.signal.savgol_filter(X, window, order)   (defaults: deriv=0, mode='interp')
    // printed with repr(float(v)). CI does not need scipy.
    const W5O1: [f64; 23] = [
        -0.9999999999999982,
        2.6000000000000028,
        6.199999999999999,
        6.199999999999999,
        6.799999999999999,
        6.799999999999999,
        -0.39999999999999986,
        -0.3999999999999999,
        6.799999999999999,
        6.199999999999999,
        6.5,
        6.499999999999999,
        6.499999999999998,
        0.09999999999999995,
        0.09999999999999998,
        -0.19999999999999984,
        -0.19999999999999996,
        -0.19999999999999998,
        6.199999999999999,
        6.199999999999999,
        6.1,
        5.999999999999998,
        5.899999999999998,
    ];
    const W7O2: [f64; 23] = [
        -4.071428571428589,
        3.9285714285714253,
        8.857142857142863,
        10.714285714285722,
        9.714285714285722,
        5.0000000000000036,
        -3.428571428571431,
        -3.5714285714285734,
        4.571428571428576,
        8.857142857142865,
        11.214285714285722,
        9.714285714285724,
        4.261904761904765,
        -3.42857142857143,
        0.35714285714285743,
        0.19047619047619058,
        0.14285714285714296,
        -3.8571428571428594,
        3.7619047619047654,
        9.333333333333341,
        9.249999999999996,
        6.535714285714274,
        1.1904761904761685,
    ];
    const W9O3: [f64; 23] = [
        -5.121212121212127,
        5.242424242424236,
        9.91125541125541,
        10.324675324675336,
        7.9220779220779125,
        5.779220779220771,
        -1.3246753246753238,
        -1.3896103896103889,
        5.4480519480519405,
        7.688311688311679,
        8.175324675324669,
        7.402597402597394,
        5.703463203463196,
        2.2077922077922043,
        -3.084415584415581,
        0.11255411255411268,
        -3.4740259740259702,
        1.8571428571428539,
        5.365800865800859,
        10.099567099567102,
        11.98268398268399,
        8.757575757575811,
        -1.8333333333332225,
    ];
    // Window equal to the length: every point is on the single fitted line.
    const W23O1_FIRST_LAST: (f64, f64) = (4.076086956521738, 4.01086956521739);
    const W3O0: [f64; 23] = [
        -1.0000000000000002,
        -1.0,
        11.0,
        11.000000000000002,
        11.0,
        0.0,
        0.0,
        0.0,
        -1.0,
        11.0,
        11.000000000000002,
        11.5,
        -0.5,
        -0.5,
        0.33333333333333337,
        0.33333333333333326,
        0.33333333333333337,
        -1.0,
        -1.0,
        11.0,
        11.000000000000002,
        10.833333333333334,
        10.833333333333332,
    ];

    fn assert_close(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len());
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-9, "point {i}: {g} vs {w}");
        }
    }

    #[test]
    fn savgol_matches_scipy() {
        assert_close(&savgol_filter(&X, 5, 1).unwrap(), &W5O1);
        assert_close(&savgol_filter(&X, 7, 2).unwrap(), &W7O2);
        assert_close(&savgol_filter(&X, 9, 3).unwrap(), &W9O3);
        assert_close(&savgol_filter(&X, 3, 0).unwrap(), &W3O0);
        let y = savgol_filter(&X, 23, 1).unwrap();
        assert!((y[0] - W23O1_FIRST_LAST.0).abs() < 1e-9);
        assert!((y[22] - W23O1_FIRST_LAST.1).abs() < 1e-9);
    }

    #[test]
    fn savgol_at_selected_points_equals_full_filter() {
        let full = savgol_filter(&X, 7, 2).unwrap();
        let idx = [0, 2, 3, 11, 19, 20, 22];
        let s = Smoother::new(
            &AppliedSmoothing {
                method: SmoothingMethod::SavitzkyGolay,
                window: 7,
                order: 2,
            },
            X.len(),
            &idx,
        );
        let part = s.apply(&X);
        for (k, &i) in idx.iter().enumerate() {
            assert_eq!(part[k], full[i]);
        }
    }

    #[test]
    fn savgol_validation() {
        assert_eq!(savgol_filter(&X, 4, 1), Err(SmoothError::EvenWindow(4)));
        assert_eq!(
            savgol_filter(&X, 3, 3),
            Err(SmoothError::WindowNotAboveOrder {
                window: 3,
                order: 3
            })
        );
        assert_eq!(
            savgol_filter(&X, 25, 1),
            Err(SmoothError::WindowTooLong {
                window: 25,
                len: 23
            })
        );
    }

    #[test]
    fn moving_average_by_hand() {
        let y = moving_average(&[1.0, 2.0, 6.0, 3.0, 8.0], 3).unwrap();
        assert_close(&y, &[1.5, 3.0, 11.0 / 3.0, 17.0 / 3.0, 5.5]);
        assert!(moving_average(&[1.0, 2.0], 3).is_err());
    }

    #[test]
    fn effective_fallbacks() {
        let sg = Smoothing {
            method: SmoothingMethod::SavitzkyGolay,
            window: 1001,
            order: 1,
        };
        assert_eq!(effective(&sg, 50_000).window, 1001);
        let e = effective(&sg, 500);
        assert_eq!((e.method, e.window), (SmoothingMethod::SavitzkyGolay, 499));
        assert_eq!(effective(&sg, 1).method, SmoothingMethod::None);
        let sg3 = Smoothing {
            method: SmoothingMethod::SavitzkyGolay,
            window: 5,
            order: 3,
        };
        assert_eq!(effective(&sg3, 3).method, SmoothingMethod::None);
    }

    #[test]
    fn smoothing_is_linear_mean_of_smoothed_is_smoothed_mean() {
        let a: Vec<f64> = X.to_vec();
        let b: Vec<f64> = X.iter().rev().map(|v| v * 0.5 + 1.0).collect();
        let m: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (x + y) / 2.0).collect();
        let sa = savgol_filter(&a, 9, 3).unwrap();
        let sb = savgol_filter(&b, 9, 3).unwrap();
        let sm = savgol_filter(&m, 9, 3).unwrap();
        for i in 0..m.len() {
            assert!(((sa[i] + sb[i]) / 2.0 - sm[i]).abs() < 1e-12);
        }
    }
}
