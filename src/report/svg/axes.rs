//! Axes: "nice" ticks, tick labels, and the y-range a chart's panels share.

/// Evenly spaced "nice" ticks (steps of 1, 2 or 5 times a power of ten, about `target`
/// of them) covering `[lo, hi]`.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * 0.75)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    if end.saturating_sub(start) > 1000 {
        return vec![lo, hi];
    }
    (start..=end).map(|k| k as f64 * step).collect()
}

/// Tick label: integers (with a `k` suffix for thousands), else enough decimals for the
/// step; a minus sign, not a hyphen.
pub fn tick_label(v: f64, step: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if step >= 1e6 || (step > 0.0 && step < 1e-4) {
        return if v == 0.0 {
            "0".into()
        } else {
            format!("{v:.1e}").replace('-', "−")
        };
    }
    if step >= 1000.0 && (v / 1000.0).fract() == 0.0 && v != 0.0 {
        return format!("{}k", (v / 1000.0) as i64).replace('-', "−");
    }
    let dec = if step >= 1.0 {
        0
    } else {
        ((-step.log10().floor()) as usize).min(12)
    };
    let s = format!("{v:.dec$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s.replace('-', "−")
    }
}

/// A y-range with what it leaves out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YRange {
    pub lo: f64,
    pub hi: f64,
    /// The lowest mean left below the range, if any.
    pub clipped_low: Option<f64>,
    /// The highest mean left above the range, if any.
    pub clipped_high: Option<f64>,
}

/// The y-range of curves with values `ys` (means of every series of every panel), bands
/// `bands` (`(low, high)`) and reference lines `refs`.
///
/// The range covers the 2nd to 98th percentile of the means and every reference line;
/// it extends to the extreme means unless they lie more than half that span beyond it
/// (one extreme early point does not flatten everything else: it is clipped and
/// reported). Bands widen the range by at most a quarter of the span; wider bands are
/// clipped to the axis. A margin of 4% is added on each side.
pub fn y_range(ys: &[f64], bands: &[(f64, f64)], refs: &[f64]) -> YRange {
    // Values beyond ±1e300 are drawn at ±1e300: spans and margins stay finite.
    const BIG: f64 = 1e300;
    let mut v: Vec<f64> = ys
        .iter()
        .copied()
        .filter(|y| y.is_finite())
        .map(|y| y.clamp(-BIG, BIG))
        .collect();
    v.sort_by(f64::total_cmp);
    let refs: Vec<f64> = refs
        .iter()
        .copied()
        .filter(|y| y.is_finite())
        .map(|y| y.clamp(-BIG, BIG))
        .collect();
    if v.is_empty() && refs.is_empty() {
        return YRange {
            lo: 0.0,
            hi: 1.0,
            clipped_low: None,
            clipped_high: None,
        };
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut full_lo, mut full_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    if !v.is_empty() {
        let n = v.len() - 1;
        lo = v[(n as f64 * 0.02).floor() as usize];
        hi = v[(n as f64 * 0.98).ceil() as usize];
        full_lo = v[0];
        full_hi = v[n];
    }
    for &r in &refs {
        lo = lo.min(r);
        hi = hi.max(r);
        full_lo = full_lo.min(r);
        full_hi = full_hi.max(r);
    }
    let span = (hi - lo).max(1e-9 * hi.abs().max(1.0));
    let (mut clipped_low, mut clipped_high) = (None, None);
    if full_lo >= lo - 0.5 * span {
        lo = full_lo;
    } else {
        clipped_low = Some(full_lo);
    }
    if full_hi <= hi + 0.5 * span {
        hi = full_hi;
    } else {
        clipped_high = Some(full_hi);
    }
    let span = (hi - lo).max(1e-9 * hi.abs().max(1.0));
    let (mut blo, mut bhi) = (lo, hi);
    for &(a, b) in bands {
        if a.is_finite() {
            blo = blo.min(a.clamp(-BIG, BIG));
        }
        if b.is_finite() {
            bhi = bhi.max(b.clamp(-BIG, BIG));
        }
    }
    lo = blo.max(lo - 0.25 * span);
    hi = bhi.min(hi + 0.25 * span);
    if hi - lo < 1e-12 * lo.abs().max(1.0) {
        lo -= 0.5;
        hi += 0.5;
    }
    let pad = (hi - lo) * 0.04;
    YRange {
        lo: lo - pad,
        hi: hi + pad,
        clipped_low,
        clipped_high,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_and_labels() {
        assert_eq!(
            nice_ticks(0.0, 50_000.0, 5),
            vec![0.0, 10_000.0, 20_000.0, 30_000.0, 40_000.0, 50_000.0]
        );
        assert_eq!(nice_ticks(-1.1, 0.6, 6), vec![-1.0, -0.5, 0.0, 0.5]);
        assert_eq!(tick_label(20_000.0, 10_000.0), "20k");
        assert_eq!(tick_label(-0.0, 0.2), "0.0");
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(tick_label(-0.5, 0.5), "−0.5");
        assert_eq!(nice_ticks(0.0, 1e300, 5).len(), 6);
        assert_eq!(tick_label(2e7, 1e7), "2.0e7");
        assert_eq!(tick_label(f64::NAN, 1.0), "");
    }

    #[test]
    fn an_extreme_early_point_is_clipped_and_reported() {
        // Cliff walking: the first episodes reach -470, the rest lie in [-60, -20].
        let mut ys: Vec<f64> = vec![-470.0, -300.0];
        ys.extend((0..500).map(|i| -20.0 - 40.0 * ((i % 7) as f64 / 6.0)));
        let r = y_range(&ys, &[], &[]);
        assert_eq!(r.clipped_low, Some(-470.0));
        assert!(
            r.lo > -70.0 && r.lo < -59.0 && r.hi > -20.0 && r.hi < -18.0,
            "{r:?}"
        );
        // A gradual learning curve keeps its whole range.
        let ys: Vec<f64> = (0..400)
            .map(|i| -1.0 + 1.5 * (i as f64 / 100.0).min(1.0))
            .collect();
        let r = y_range(&ys, &[], &[0.7]);
        assert_eq!((r.clipped_low, r.clipped_high), (None, None));
        assert!(r.lo < -1.0 && r.hi > 0.7);
    }

    #[test]
    fn wide_bands_widen_the_range_a_little_only() {
        let r = y_range(&[-1.0, 0.5], &[(-100.0, 100.0)], &[]);
        // Lines span 1.5: bands add at most 0.375 each side, plus 4%.
        assert!(r.lo > -1.5 && r.hi < 1.0, "{r:?}");
        let r = y_range(&[], &[], &[]);
        assert_eq!((r.lo, r.hi), (0.0, 1.0));
        let r = y_range(&[2.0, 2.0], &[], &[]);
        assert!(r.lo < 2.0 && r.hi > 2.0);
    }
}
