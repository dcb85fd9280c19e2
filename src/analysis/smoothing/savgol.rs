//! Savitzky-Golay coefficients: the row of the least-squares hat matrix that gives the
//! fitted polynomial's value at one window position.

/// Coefficients giving the value at window position `j` of the least-squares polynomial of
/// degree `order` fitted to a window of `window` points: row `j` of the hat matrix
/// `A (A^T A)^-1 A^T`, with positions scaled to [-1, 1] for conditioning.
#[allow(clippy::needless_range_loop)]
pub(super) fn savgol_row(window: usize, order: usize, j: usize) -> Vec<f64> {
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
