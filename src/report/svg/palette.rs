//! Colours and dash patterns: distinct colours for categories (Okabe & Ito's
//! colour-blind-friendly set), ordered light-to-dark scales for ordered parameters (one
//! hue per family), and dash patterns per family so curves differ without colour too.

/// Okabe-Ito palette (black moved last, yellow left out: it is faint on white).
pub const CATEGORICAL: [&str; 7] = [
    "#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#000000",
];

/// Dash patterns per family: solid, dashed, dotted, dash-dot.
pub const DASHES: [Option<&str>; 4] = [None, Some("7 3"), Some("2 2.5"), Some("8 3 2 3")];

/// Ordered scales: `(lightest, darkest)` of one hue per family (blue, orange, green,
/// purple). The lightest stays dark enough to read on white.
type Rgb = (u8, u8, u8);
const SCALES: [(Rgb, Rgb); 4] = [
    ((0x5A, 0xA8, 0xE0), (0x08, 0x2A, 0x6B)),
    ((0xE8, 0x96, 0x2E), (0x7A, 0x2A, 0x00)),
    ((0x4F, 0xB8, 0x7A), (0x00, 0x44, 0x22)),
    ((0xC0, 0x7C, 0xCC), (0x4A, 0x10, 0x5A)),
];

/// The colour of position `i` of `n` ordered values in the scale of `family`.
pub fn ordered(family: usize, i: usize, n: usize) -> String {
    let (a, b) = SCALES[family % SCALES.len()];
    let t = if n <= 1 {
        1.0
    } else {
        i as f64 / (n - 1) as f64
    };
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
    format!(
        "#{:02X}{:02X}{:02X}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// The `i`-th categorical colour.
pub fn categorical(i: usize) -> &'static str {
    CATEGORICAL[i % CATEGORICAL.len()]
}

/// The dash pattern of family `i`.
pub fn dash(i: usize) -> Option<&'static str> {
    DASHES[i % DASHES.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_run_light_to_dark() {
        assert_eq!(ordered(0, 0, 3), "#5AA8E0");
        assert_eq!(ordered(0, 2, 3), "#082A6B");
        assert_eq!(ordered(1, 0, 1), "#7A2A00");
        assert_eq!(dash(1), Some("7 3"));
    }
}
