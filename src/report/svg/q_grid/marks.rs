//! A grid's positions and marked cells: which state each position holds, and the walls,
//! cliffs and goals the grid figures mark.

use crate::analysis::GridLayout;
use crate::report::svg::Svg;

/// What each grid position holds.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Cell {
    None,
    State(usize),
}

/// Per grid position `(x, y)`, the state there (row-major from the bottom).
pub(super) fn cell_index(l: &GridLayout) -> Vec<Cell> {
    let mut idx = vec![Cell::None; l.width.saturating_mul(l.height)];
    for (st, &(x, y)) in l.cells.iter().enumerate() {
        if x < l.width && y < l.height {
            idx[y * l.width + x] = Cell::State(st);
        }
    }
    idx
}

/// The cells a grid's figures mark: walls dark, cliffs orange, goals green (cells outside
/// the `w x h` grid are skipped). `cx`, `cy` give a cell's top-left corner.
pub(in crate::report::svg) fn cell_marks(
    s: &mut Svg,
    l: &GridLayout,
    cell: f64,
    cx: impl Fn(usize) -> f64,
    cy: impl Fn(usize) -> f64,
) {
    let (w, h) = (l.width.max(1), l.height.max(1));
    for &(x, y) in &l.walls {
        if x < w && y < h {
            s.rect(cx(x), cy(y), cell, cell, r##"fill="#555555""##);
        }
    }
    for &(x, y) in &l.cliffs {
        if x < w && y < h {
            s.rect(
                cx(x),
                cy(y),
                cell,
                cell,
                r##"fill="#D55E00" fill-opacity="0.35""##,
            );
        }
    }
    for &((x, y), _) in &l.goals {
        if x < w && y < h {
            s.rect(
                cx(x),
                cy(y),
                cell,
                cell,
                r##"fill="#009E73" fill-opacity="0.35""##,
            );
        }
    }
}
