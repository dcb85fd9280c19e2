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

/// A linear smoother evaluated at chosen indices of curves of one fixed length.
#[derive(Clone, Debug)]
pub struct Smoother {
    len: usize,
    /// Coefficient rows.
    rows: Vec<Vec<f64>>,
    /// Per output point: `(start, row)`: value = `rows[row] . x[start .. start + row.len()]`,
    /// or `row == usize::MAX` for the identity (`x[start]`).
    points: Vec<(usize, usize)>,
    /// Per row: all its coefficients are `1 / n` (a moving average's, and the interior
    /// row of a Savitzky-Golay filter of order 0 or 1): such a point is a window sum
    /// divided by `n`, taken from the sums between consecutive window edges.
    uniform: Vec<bool>,
    /// The sorted, distinct window edges of the uniform points.
    edges: Vec<usize>,
    /// Per point with a uniform row: its window's first and last edge, as indices into
    /// `edges` (unused for the others).
    spans: Vec<(usize, usize)>,
    /// The running sums at the edges of the curve being smoothed (reused between calls).
    at_edges: std::cell::RefCell<Vec<f64>>,
}

/// Points evaluated together by [`Smoother::apply_with`].
const LANES: usize = 8;

impl Smoother {
    /// The smoother `applied` for curves of length `len`, evaluated at `indices`.
    pub fn new(applied: &AppliedSmoothing, len: usize, indices: &[usize]) -> Self {
        match applied.method {
            SmoothingMethod::SavitzkyGolay => {
                Self::savgol(applied.window, applied.order, len, indices)
            }
            SmoothingMethod::MovingAverage => Self::moving_average(applied.window, len, indices),
            SmoothingMethod::None => Smoother::with_rows(
                len,
                Vec::new(),
                indices.iter().map(|&i| (i, usize::MAX)).collect(),
            ),
        }
    }

    /// Savitzky-Golay coefficients (window must be valid for `len`).
    fn savgol(window: usize, order: usize, len: usize, indices: &[usize]) -> Self {
        let h = window / 2;
        let mut rows: Vec<Vec<f64>> = Vec::new();
        // Row index of the fit evaluated at window position j (0..window), built lazily.
        let mut row_of: Vec<Option<usize>> = vec![None; window];
        let mut points = Vec::with_capacity(indices.len());
        for &i in indices {
            assert!(i < len, "index {i} out of range {len}");
            let (start, j) = if i < h {
                (0, i)
            } else if i + h >= len {
                (len - window, i + window - len)
            } else {
                (i - h, h)
            };
            let r = *row_of[j].get_or_insert_with(|| {
                rows.push(savgol_row(window, order, j));
                rows.len() - 1
            });
            points.push((start, r));
        }
        Smoother::with_rows(len, rows, points)
    }

    fn moving_average(window: usize, len: usize, indices: &[usize]) -> Self {
        let h = window / 2;
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut row_of_len: Vec<Option<usize>> = vec![None; window + 1];
        let mut points = Vec::with_capacity(indices.len());
        for &i in indices {
            assert!(i < len, "index {i} out of range {len}");
            let start = i.saturating_sub(h);
            let end = (i + h + 1).min(len);
            let n = end - start;
            let r = *row_of_len[n].get_or_insert_with(|| {
                rows.push(vec![1.0 / n as f64; n]);
                rows.len() - 1
            });
            points.push((start, r));
        }
        Smoother::with_rows(len, rows, points)
    }

    fn with_rows(len: usize, rows: Vec<Vec<f64>>, points: Vec<(usize, usize)>) -> Self {
        let uniform: Vec<bool> = rows
            .iter()
            .map(|row| {
                let w = 1.0 / row.len() as f64;
                row.len() > 1 && row.iter().all(|&c| (c - w).abs() <= 1e-12 * w)
            })
            .collect();
        let is_uniform = |&(_, r): &(usize, usize)| r != usize::MAX && uniform[r];
        let mut edges: Vec<usize> = points
            .iter()
            .filter(|p| is_uniform(p))
            .flat_map(|&(start, r)| [start, start + rows[r].len()])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let spans = points
            .iter()
            .map(|p| {
                if !is_uniform(p) {
                    return (0, 0);
                }
                let (start, n) = (p.0, rows[p.1].len());
                let at = |e: usize| edges.binary_search(&e).unwrap_or(0);
                (at(start), at(start + n))
            })
            .collect();
        Smoother {
            len,
            rows,
            points,
            uniform,
            edges,
            spans,
            at_edges: std::cell::RefCell::new(Vec::new()),
        }
    }

    /// The curve length this smoother is for.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The smoothed values of `x` (of length [`Self::len`]) at the chosen indices.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.points.len());
        self.apply_with(x, |_, v| out.push(v));
        out
    }

    /// Call `f(k, value)` for the k-th chosen index, in order.
    ///
    /// Each value is the dot product of its row with its window, summed strictly from the
    /// first term to the last (the order that fixes its bits); a point whose row is uniform
    /// (all `1 / n`) is the difference of two running sums at its window's edges divided
    /// by `n` (the stretches between edges summed in lanes, then in order): the same
    /// average, with each value of `x` added once for all the points. Consecutive points whose
    /// rows have the same length (every point of a Savitzky-Golay filter, the interior
    /// of a moving average) are evaluated `LANES` at a time with interleaved but
    /// separate accumulators: the same additions in the same order per point, without
    /// one long chain of dependent additions (a group short of `LANES` points repeats
    /// its last point in the spare lanes, whose values are dropped).
    pub fn apply_with(&self, x: &[f64], mut f: impl FnMut(usize, f64)) {
        debug_assert_eq!(x.len(), self.len);
        // Running sums at the window edges: each stretch between consecutive edges summed
        // in lanes (a fixed order), the stretches added in order.
        let mut at_edges = self.at_edges.borrow_mut();
        at_edges.clear();
        if !self.edges.is_empty() {
            at_edges.push(0.0);
            let mut acc = 0.0;
            for w in self.edges.windows(2) {
                acc += lane_sum(&x[w[0]..w[1]]);
                at_edges.push(acc);
            }
        }
        let mut k = 0;
        while k < self.points.len() {
            let (start, r) = self.points[k];
            if r == usize::MAX {
                f(k, x[start]);
                k += 1;
                continue;
            }
            let n = self.rows[r].len();
            if self.uniform[r] {
                let (a, b) = self.spans[k];
                f(k, (at_edges[b] - at_edges[a]) / n as f64);
                k += 1;
                continue;
            }
            let m = self.points[k..]
                .iter()
                .take(LANES)
                .take_while(|p| {
                    p.1 != usize::MAX && !self.uniform[p.1] && self.rows[p.1].len() == n
                })
                .count();
            let group = &self.points[k..k + m];
            let lane = |l: usize| group[l.min(m - 1)];
            let windows: [&[f64]; LANES] = std::array::from_fn(|l| {
                let s = lane(l).0;
                &x[s..s + n]
            });
            let acc = if group.iter().all(|p| p.1 == r) {
                dot_shared(&self.rows[r], windows)
            } else {
                dot_lanes(std::array::from_fn(|l| &self.rows[lane(l).1][..]), windows)
            };
            for (l, &v) in acc[..m].iter().enumerate() {
                f(k + l, v);
            }
            k += m;
        }
    }
}

/// The sum of `x` in [`LANES`] interleaved partial sums, added together in lane order.
#[inline(always)]
fn lane_sum(x: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let chunks = x.chunks_exact(LANES);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..LANES {
            acc[l] += c[l];
        }
    }
    for (l, &v) in rest.iter().enumerate() {
        acc[l] += v;
    }
    acc.iter().sum()
}

/// `row . w[l]` for every lane, each summed from the first term to the last (from `-0.0`,
/// as `Iterator::sum`); every `w[l]` has `row.len()` values.
#[inline(always)]
fn dot_shared(row: &[f64], w: [&[f64]; LANES]) -> [f64; LANES] {
    let n = row.len();
    let w: [&[f64]; LANES] = std::array::from_fn(|l| &w[l][..n]);
    let mut acc = [-0.0f64; LANES];
    for (j, &c) in row.iter().enumerate() {
        for l in 0..LANES {
            acc[l] += c * w[l][j];
        }
    }
    acc
}

/// As [`dot_shared`] with a row per lane (all of one length).
#[inline(always)]
fn dot_lanes(rows: [&[f64]; LANES], w: [&[f64]; LANES]) -> [f64; LANES] {
    let n = rows[0].len();
    let rows: [&[f64]; LANES] = std::array::from_fn(|l| &rows[l][..n]);
    let w: [&[f64]; LANES] = std::array::from_fn(|l| &w[l][..n]);
    let mut acc = [-0.0f64; LANES];
    for j in 0..n {
        for l in 0..LANES {
            acc[l] += rows[l][j] * w[l][j];
        }
    }
    acc
}

/// Coefficients giving the value at window position `j` of the least-squares polynomial of
/// degree `order` fitted to a window of `window` points: row `j` of the hat matrix
/// `A (A^T A)^-1 A^T`, with positions scaled to [-1, 1] for conditioning.
#[allow(clippy::needless_range_loop)]
fn savgol_row(window: usize, order: usize, j: usize) -> Vec<f64> {
    let h = (window / 2) as f64;
    let scale = if h > 0.0 { h } else { 1.0 };
    let m = order + 1;
    let u = |k: usize| (k as f64 - h) / scale;
    // Gram matrix G = A^T A and the right-hand side a(u_j).
    let mut g = vec![vec![0.0; m + 1]; m];
    for k in 0..window {
        let uk = u(k);
        let mut pw = vec![1.0; 2 * m - 1];
        for p in 1..pw.len() {
            pw[p] = pw[p - 1] * uk;
        }
        for (r, row) in g.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().take(m).enumerate() {
                *cell += pw[r + c];
            }
        }
    }
    let uj = u(j);
    let mut p = 1.0;
    for row in g.iter_mut() {
        row[m] = p;
        p *= uj;
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&a, &b| g[a][col].abs().total_cmp(&g[b][col].abs()))
            .unwrap();
        g.swap(col, piv);
        for r in col + 1..m {
            let f = g[r][col] / g[col][col];
            if f != 0.0 {
                for c in col..=m {
                    g[r][c] -= f * g[col][c];
                }
            }
        }
    }
    let mut sol = vec![0.0; m];
    for r in (0..m).rev() {
        let mut s = g[r][m];
        for c in r + 1..m {
            s -= g[r][c] * sol[c];
        }
        sol[r] = s / g[r][r];
    }
    (0..window)
        .map(|k| {
            let uk = u(k);
            let mut p = 1.0;
            let mut v = 0.0;
            for s in &sol {
                v += s * p;
                p *= uk;
            }
            v
        })
        .collect()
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
    fn grouped_and_prefix_sum_evaluation_match_the_plain_dot_product() {
        let len = 3000;
        let x: Vec<f64> = (0..len)
            .map(|i| match i % 7 {
                0 => -0.0,
                1 => 35.0,
                _ => ((i * 7919) % 1000) as f64 / 997.0 - 0.5,
            })
            .collect();
        let indices = crate::analysis::plot_indices(len, 400);
        for (method, window, order) in [
            (SmoothingMethod::SavitzkyGolay, 101, 1),
            (SmoothingMethod::SavitzkyGolay, 31, 3),
            (SmoothingMethod::MovingAverage, 51, 0),
        ] {
            let s = Smoother::new(
                &AppliedSmoothing {
                    method,
                    window,
                    order,
                },
                len,
                &indices,
            );
            let got = s.apply(&x);
            let mut uniform = 0;
            for (k, &(start, r)) in s.points.iter().enumerate() {
                let row = &s.rows[r];
                let v: f64 = row
                    .iter()
                    .zip(&x[start..start + row.len()])
                    .map(|(c, v)| c * v)
                    .sum();
                if s.uniform[r] {
                    // the prefix-sum average agrees with the dot product to rounding
                    uniform += 1;
                    assert!(
                        (got[k] - v).abs() <= 1e-12 * (1.0 + v.abs()),
                        "{k}: {} vs {v}",
                        got[k]
                    );
                } else {
                    assert_eq!(got[k].to_bits(), v.to_bits(), "point {k}");
                }
            }
            // the interior of a moving average and of an order-1 filter are uniform rows
            assert_eq!(uniform > 0, order <= 1, "{method:?} {window} {order}");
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
