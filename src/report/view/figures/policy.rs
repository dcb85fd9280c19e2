//! The drawings of greedy policies: as panels (Taxi, Blackjack) or as a policy map on a
//! grid, and the size limits past which neither is drawn.

use crate::report::svg::{self, PolicyMap, PolicyPanels};
use crate::run::env::panels::{PanelAction, Panels};

/// Grids up to this many columns and rows get a policy map (and the text policy).
pub const POLICY_MAX_SIDE: usize = 70;
/// A drawing as panels is drawn with at most this many panels.
pub const MAX_PANELS: usize = 64;

/// A greedy policy's drawing titled `title`: as panels (Taxi, Blackjack) when they fit
/// ([`panels_fit`]), else as a policy map on a grid of at most [`POLICY_MAX_SIDE`]
/// cells a side; `None` when neither is there or fits.
pub fn greedy_policy_svg(
    title: &str,
    panels: Option<&Panels>,
    layout: Option<&crate::analysis::GridLayout>,
    n_actions: usize,
    greedy: &[Vec<usize>],
) -> Option<String> {
    if let Some(panels) = panels {
        return panels_fit(panels).then(|| {
            svg::policy_panels(&PolicyPanels {
                title: title.into(),
                panels,
                n_actions,
                greedy,
            })
        });
    }
    let layout = layout?;
    (layout.width.max(layout.height) <= POLICY_MAX_SIDE).then(|| {
        svg::policy_map(&PolicyMap {
            title: title.into(),
            layout,
            n_actions,
            greedy,
        })
    })
}

/// The drawing of a DP result's greedy policy ([`greedy_policy_svg`]).
pub(super) fn dp_policy_svg(dp: &crate::analysis::DpSummary, title: &str) -> Option<String> {
    if dp.greedy.is_empty() {
        return None;
    }
    let (panels, layout) = (dp.panels.as_ref(), dp.layout.as_ref());
    greedy_policy_svg(title, panels, layout, dp.n_actions, &dp.greedy)
}

/// Whether a drawing as panels is small enough to draw: at most [`MAX_PANELS`] panels of
/// a grid at most [`POLICY_MAX_SIDE`] a side, no more cells, marks, walls or labels than
/// the grid has places for, and short letters and names (a `results.json` read back by
/// `rlsuite report` may hold anything).
pub fn panels_fit(p: &Panels) -> bool {
    let places = p.width.saturating_mul(p.height);
    let short = |t: &str| t.chars().count() <= 40;
    p.width <= POLICY_MAX_SIDE
        && p.height <= POLICY_MAX_SIDE
        && (1..=MAX_PANELS).contains(&p.panels.len())
        && p.fences.len() <= 2 * places
        && p.labels.len() <= places
        && p.labels.iter().all(|l| short(&l.1))
        && p.x_labels.len() <= p.width
        && p.y_labels.len() <= p.height
        && p.actions.len() <= 64
        && p.actions.iter().all(|a| match a {
            PanelAction::Arrow { name, .. } => short(name),
            PanelAction::Letter { name, letter } => short(name) && letter.chars().count() <= 3,
        })
        && p.panels.iter().all(|q| {
            q.cells.len() <= places && q.outlined.len() <= places && q.filled.len() <= places
        })
}
