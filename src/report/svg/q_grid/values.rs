//! The values a Q-value grid shows: a state's greedy actions (ties within 1e-9) and a
//! Q-value as text.

/// The greedy actions of state `s` (all within 1e-9 of the maximum; none when the
/// table has no row for `s`).
pub fn greedy_actions(q: &[f64], n_actions: usize, s: usize) -> Vec<usize> {
    let Some(row) = q.get(s * n_actions..(s + 1) * n_actions) else {
        return Vec::new();
    };
    let m = row.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (0..n_actions)
        .filter(|&a| row[a] >= m - 1e-9 * m.abs().max(1.0))
        .collect()
}

/// A Q-value as text: one decimal (none from 100 on), no negative zero.
pub(super) fn value_text(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let s = if v.abs() >= 99.95 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    };
    match s.as_str() {
        "-0.0" => "0.0".into(),
        "-0" => "0".into(),
        _ => s.replace('-', "−"),
    }
}
