//! Gymnasium's CliffWalking (`CliffWalking-v1`, `CliffWalkingSlippery-v1`; matched
//! against gymnasium 1.4.0, `gymnasium/envs/toy_text/cliffwalking.py`), Sutton & Barto
//! (2018) Example 6.6, with Gymnasium's numbering.
//!
//! A 4 x 12 grid, state `row * 12 + col` (row 0 at the top), start 36 (row 3, column
//! 0), goal 47 (row 3, column 11), the cliff row 3, columns 1 to 10. Actions UP 0,
//! RIGHT 1, DOWN 2, LEFT 3; a move off the grid leaves the agent in place. Every move
//! costs -1, the move into the goal too (it ends the episode); a move into the cliff
//! costs -100 and puts the agent back on the start without ending the episode. With
//! `is_slippery` action `a` moves in direction `a - 1`, `a`, `a + 1` (mod 4), each with
//! probability `1 / 3` (Gymnasium's `P[s][a]` order). Gymnasium registers no time
//! limit, so there is no default episode cap. How this differs from a `grid_map` cliff:
//! `docs/src/gymnasium.md`.
//!
//! Random numbers per step: one `uniform()` when `(s, a)` has more than one distinct
//! outcome (slippery only).

use crate::run::env::Layout;
use crate::run::env::table_env::TableEnv;
use crate::run::env::tables::Tables;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

const ROWS: usize = 4;
const COLS: usize = 12;
/// Gymnasium's start state.
pub const START: usize = 36;
/// Gymnasium's goal state.
pub const GOAL: usize = 47;

/// Parameters of cliff_walking (Gymnasium's `CliffWalkingEnv` arguments).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CliffWalkingParams {
    /// Each move goes in the intended or either perpendicular direction, 1/3 each
    /// (`CliffWalkingSlippery-v1`).
    #[serde(default)]
    pub is_slippery: bool,
}

impl CliffWalkingParams {
    /// Semantic problems (none: every setting is valid).
    pub fn problems(&self) -> Vec<(String, String)> {
        Vec::new()
    }
}

/// `(drow, dcol)` of UP, RIGHT, DOWN, LEFT.
const MOVES: [(i64, i64); 4] = [(-1, 0), (0, 1), (1, 0), (0, -1)];

fn is_cliff(s: usize) -> bool {
    s / COLS == ROWS - 1 && (1..COLS - 1).contains(&(s % COLS))
}

/// The built environment.
#[derive(Clone, Debug)]
pub struct CliffWalking {
    tables: Tables,
}

impl CliffWalking {
    /// Build from parameters.
    pub fn new(p: &CliffWalkingParams) -> Self {
        let terminal: Vec<bool> = (0..ROWS * COLS).map(|s| s == GOAL).collect();
        let go = |s: usize, d: usize| -> (usize, f64) {
            let (r, c) = ((s / COLS) as i64, (s % COLS) as i64);
            let (dr, dc) = MOVES[d];
            let nr = (r + dr).clamp(0, ROWS as i64 - 1) as usize;
            let nc = (c + dc).clamp(0, COLS as i64 - 1) as usize;
            let n = nr * COLS + nc;
            if is_cliff(n) {
                (START, -100.0)
            } else {
                (n, -1.0)
            }
        };
        let tables = Tables::from_outcomes(4, terminal, &[(START, 1.0)], |s, a, out| {
            if p.is_slippery {
                for b in [(a + 3) % 4, a, (a + 1) % 4] {
                    let (n, r) = go(s, b);
                    out.push((1.0 / 3.0, n, r));
                }
            } else {
                let (n, r) = go(s, a);
                out.push((1.0, n, r));
            }
        });
        CliffWalking { tables }
    }
}

impl TableEnv for CliffWalking {
    const ACTIONS: Option<usize> = Some(4);
    #[inline(always)]
    fn tables(&self) -> &Tables {
        &self.tables
    }
    fn drawing(&self) -> Option<Layout> {
        let xy = |s: usize| (s % COLS, ROWS - 1 - s / COLS);
        Some(Layout {
            width: COLS,
            height: ROWS,
            cells: (0..ROWS * COLS).map(xy).collect(),
            start: xy(START),
            goals: vec![(xy(GOAL), -1.0)],
            walls: Vec::new(),
            cliffs: (0..ROWS * COLS).filter(|&s| is_cliff(s)).map(xy).collect(),
            holes: false,
            wind: Vec::new(),
            actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Environment;
    use crate::run::rng::RunRng;

    #[test]
    fn the_book_s_cliff_by_hand() {
        let env = CliffWalking::new(&CliffWalkingParams::default());
        let mut rng = RunRng::seed_from_u64(0);
        assert_eq!(env.reset(&mut rng), 36);
        // RIGHT from the start falls off: -100, back to 36, not terminal.
        let st = env.step(36, 1, &mut rng);
        assert_eq!((st.next, st.reward, st.terminal), (36, -100.0, false));
        // UP from the start: 24, -1.
        assert_eq!(env.step(36, 0, &mut rng).next, 24);
        // DOWN from 35 reaches the goal with -1 and ends.
        let st = env.step(35, 2, &mut rng);
        assert_eq!((st.next, st.reward, st.terminal), (47, -1.0, true));
        // LEFT from 36 stays.
        assert_eq!(env.step(36, 3, &mut rng).next, 36);
        assert_eq!(env.layout().unwrap().cliffs.len(), 10);
        let slippery = CliffWalking::new(&CliffWalkingParams { is_slippery: true });
        assert_eq!(slippery.model().outcomes(36, 0).len(), 3);
    }
}
