//! The [`Smoother`]: a linear smoother evaluated at chosen indices of curves of one fixed
//! length (Savitzky-Golay, moving average or identity rows), with its lane kernels
//! (`lane_sum`, `dot_shared`, `dot_lanes`) that fix the order of every addition.

use super::AppliedSmoothing;
use super::savgol::savgol_row;
use crate::suite::model::SmoothingMethod;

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
    pub(super) fn savgol(window: usize, order: usize, len: usize, indices: &[usize]) -> Self {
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

    pub(super) fn moving_average(window: usize, len: usize, indices: &[usize]) -> Self {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
