//! The drawing of an environment whose grid cells hold several states: a set of panels
//! over one grid, each a slice of the states with one state per cell.
//!
//! A [`super::Layout`] maps every state to its own cell, which suits gridworlds. Taxi's
//! 5 x 5 cells hold 20 states each (one per passenger location and destination), and a
//! Blackjack state is a player sum and a dealer card with or without a usable ace. Such
//! an environment describes its drawing as [`Panels`] instead: Taxi one panel per
//! passenger location and destination, Blackjack one per usable ace (Sutton & Barto
//! 2018, Figure 5.2). The report draws the greedy policy of each panel's states.

use serde::{Deserialize, Serialize};

/// A grid drawn several times, each time with another slice of the states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Panels {
    /// The grid's size in cells; `(x, y)` below count from the left and from the bottom.
    pub width: usize,
    pub height: usize,
    /// Tick labels of the columns (left to right) and of the rows (bottom to top); an
    /// empty list numbers them from 0.
    pub x_labels: Vec<String>,
    pub y_labels: Vec<String>,
    /// What the columns and the rows are ("dealer showing", "player sum"); may be empty.
    pub x_title: String,
    pub y_title: String,
    /// Walls between two adjacent cells, drawn on every panel.
    pub fences: Vec<[(usize, usize); 2]>,
    /// Short labels drawn in a corner of cells on every panel (Taxi's depots).
    pub labels: Vec<((usize, usize), String)>,
    /// What the labels are, for the legend ("R, G, Y, B: the depots"); may be empty.
    pub labels_mean: String,
    /// How each action is drawn, indexed by action.
    pub actions: Vec<PanelAction>,
    /// What a panel's outlined and its filled cells are, for the legend.
    pub outlined_means: String,
    pub filled_means: String,
    /// Panels per row of the figure.
    pub columns: usize,
    pub panels: Vec<Panel>,
}

/// One slice of the states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Panel {
    pub title: String,
    /// `((x, y), state)`: the state drawn in each cell it covers. The panel spans the
    /// rows and columns its cells reach.
    pub cells: Vec<((usize, usize), usize)>,
    /// Cells drawn outlined (Taxi: where the passenger waits) and filled (the destination).
    pub outlined: Vec<(usize, usize)>,
    pub filled: Vec<(usize, usize)>,
}

/// How an action is drawn in a cell where it is greedy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "draw", rename_all = "snake_case")]
pub enum PanelAction {
    /// An arrow in direction `(dx, dy)` (y up).
    Arrow { name: String, dx: i32, dy: i32 },
    /// A letter; the cell is tinted in the action's colour when it is the only greedy one.
    Letter { name: String, letter: String },
}

impl PanelAction {
    pub fn name(&self) -> &str {
        match self {
            PanelAction::Arrow { name, .. } | PanelAction::Letter { name, .. } => name,
        }
    }
}

impl Panels {
    /// The states drawn, in panel order (each at most once in a well-formed drawing).
    pub fn states(&self) -> impl Iterator<Item = usize> + '_ {
        self.panels.iter().flat_map(|p| p.cells.iter().map(|c| c.1))
    }
}
