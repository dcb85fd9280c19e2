//! Gymnasium's FrozenLake (`FrozenLake-v1`, `FrozenLake8x8-v1`; matched against gymnasium
//! 1.4.0, `gymnasium/envs/toy_text/frozen_lake.py`), with Gymnasium's numbering.
//!
//! The map is rows of `S` (start), `F` (frozen), `H` (hole) and `G` (goal), the first row
//! at the top. State `row * ncol + col`; actions LEFT 0, DOWN 1, RIGHT 2, UP 3. A move
//! off the map leaves the agent in place. Entering `G` or `H` ends the episode; the
//! reward for entering a cell is `reward_schedule = [goal, hole, frozen]` (`S` counts as
//! frozen), Gymnasium's default `[1, 0, 0]`. On slippery ice (`is_slippery`) action `a`
//! moves in direction `a - 1`, `a`, `a + 1` (mod 4) with probabilities
//! `(1 - success_rate) / 2`, `success_rate`, `(1 - success_rate) / 2` (Gymnasium's
//! `P[s][a]` order; default `success_rate` 1/3). Episodes start uniformly on the `S`
//! cells. The exact model is Gymnasium's `P` with duplicate outcomes merged (`docs/src/gymnasium.md`);
//! the default episode cap is Gymnasium's time limit, 100 steps (200 for the 8x8 map).
//!
//! Random numbers per step: one `uniform()` when `(s, a)` has more than one distinct
//! outcome; one `uniform()` at a reset when the map has more than one `S`.

use crate::run::env::Layout;
use crate::run::env::table_env::TableEnv;
use crate::run::env::tables::Tables;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Gymnasium's named maps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum MapName {
    /// `["SFFF", "FHFH", "FFFH", "HFFG"]`, FrozenLake-v1 (time limit 100).
    #[default]
    #[serde(rename = "4x4")]
    FourByFour,
    /// Gymnasium's 8 x 8 map, FrozenLake8x8-v1 (time limit 200).
    #[serde(rename = "8x8")]
    EightByEight,
}

/// Gymnasium's 4 x 4 map.
pub const MAP_4X4: [&str; 4] = ["SFFF", "FHFH", "FFFH", "HFFG"];
/// Gymnasium's 8 x 8 map.
pub const MAP_8X8: [&str; 8] = [
    "SFFFFFFF", "FFFFFFFF", "FFFHFFFF", "FFFFFHFF", "FFFHFFFF", "FHHFFFHF", "FHFFHFHF", "FFFHFFFG",
];

/// Parameters of frozen_lake (Gymnasium's `FrozenLakeEnv` arguments).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrozenLakeParams {
    /// Gymnasium's `map_name`: `4x4` or `8x8` (not used when `desc` is given).
    #[serde(default)]
    pub map_name: MapName,
    /// A custom map (Gymnasium's `desc`): rows of `S`, `F`, `H`, `G`, top row first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub desc: Option<Vec<String>>,
    /// Slippery ice: the move goes astray to either side with `(1 - success_rate) / 2`.
    #[serde(default = "yes")]
    pub is_slippery: bool,
    /// On slippery ice, the probability of moving in the intended direction (Gymnasium's default 1/3).
    #[serde(default = "third")]
    pub success_rate: f64,
    /// Rewards for entering a goal, a hole, a frozen cell (Gymnasium's default `[1, 0, 0]`).
    #[serde(default = "schedule")]
    pub reward_schedule: [f64; 3],
}

fn yes() -> bool {
    true
}
fn third() -> f64 {
    1.0 / 3.0
}
fn schedule() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

impl FrozenLakeParams {
    /// The rows of the map.
    pub fn rows(&self) -> Vec<String> {
        match (&self.desc, self.map_name) {
            (Some(d), _) => d.clone(),
            (None, MapName::FourByFour) => MAP_4X4.iter().map(|r| r.to_string()).collect(),
            (None, MapName::EightByEight) => MAP_8X8.iter().map(|r| r.to_string()).collect(),
        }
    }

    /// Gymnasium's time limit for this map (`max_episode_steps` of its registration).
    pub fn default_max_episode_length(&self) -> u64 {
        match (&self.desc, self.map_name) {
            (None, MapName::EightByEight) => 200,
            _ => 100,
        }
    }

    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let rows = self.rows();
        let path = if self.desc.is_some() {
            "desc"
        } else {
            "map_name"
        };
        if rows.is_empty() || rows[0].is_empty() {
            out.push((
                path.to_string(),
                "the map is empty: needs at least one row and one column".to_string(),
            ));
            return out;
        }
        let w = rows[0].chars().count();
        if let Some(m) = crate::run::env::too_many_states(w, rows.len()) {
            out.push((path.to_string(), m));
            return out;
        }
        let mut starts = 0;
        for (r, row) in rows.iter().enumerate() {
            let len = row.chars().count();
            if len != w {
                out.push((
                    format!("desc[{r}]"),
                    format!("ragged map: row {r} has {len} characters, row 0 has {w}"),
                ));
            }
            for (c, ch) in row.chars().enumerate() {
                match ch {
                    'S' => starts += 1,
                    'F' | 'H' | 'G' => {}
                    _ => out.push((
                        format!("desc[{r}]"),
                        format!(
                            "unknown character {:?} at row {r}, column {c} (expected one of S F H G)",
                            ch
                        ),
                    )),
                }
            }
        }
        if starts == 0 {
            out.push((path.to_string(), "no start cell 'S'".to_string()));
        }
        if !(0.0..=1.0).contains(&self.success_rate) {
            out.push((
                "success_rate".into(),
                format!(
                    "must be a probability in [0, 1], found {}",
                    self.success_rate
                ),
            ));
        }
        for (i, v) in self.reward_schedule.iter().enumerate() {
            if !v.is_finite() {
                out.push((
                    format!("reward_schedule[{i}]"),
                    format!("must be finite, found {v}"),
                ));
            }
        }
        out
    }
}

/// The built environment.
#[derive(Clone, Debug)]
pub struct FrozenLake {
    nrow: usize,
    ncol: usize,
    cells: Vec<u8>,
    tables: Tables,
}

/// `(drow, dcol)` of LEFT, DOWN, RIGHT, UP.
const MOVES: [(i64, i64); 4] = [(0, -1), (1, 0), (0, 1), (-1, 0)];

impl FrozenLake {
    /// Build from parameters free of problems.
    pub fn new(p: &FrozenLakeParams) -> Self {
        let rows = p.rows();
        let nrow = rows.len();
        let ncol = rows[0].len();
        let cells: Vec<u8> = rows.iter().flat_map(|r| r.bytes()).collect();
        let terminal: Vec<bool> = cells.iter().map(|&c| c == b'G' || c == b'H').collect();
        let k = cells.iter().filter(|&&c| c == b'S').count() as f64;
        let starts: Vec<(usize, f64)> = (0..cells.len())
            .filter(|&s| cells[s] == b'S')
            .map(|s| (s, 1.0 / k))
            .collect();
        let fail = (1.0 - p.success_rate) / 2.0;
        let go = |s: usize, d: usize| -> (usize, f64) {
            let (r, c) = ((s / ncol) as i64, (s % ncol) as i64);
            let (dr, dc) = MOVES[d];
            let nr = (r + dr).clamp(0, nrow as i64 - 1) as usize;
            let nc = (c + dc).clamp(0, ncol as i64 - 1) as usize;
            let n = nr * ncol + nc;
            let reward = match cells[n] {
                b'G' => p.reward_schedule[0],
                b'H' => p.reward_schedule[1],
                _ => p.reward_schedule[2],
            };
            (n, reward)
        };
        let tables = Tables::from_outcomes(4, terminal, &starts, |s, a, out| {
            if p.is_slippery {
                for (b, prob) in [
                    ((a + 3) % 4, fail),
                    (a, p.success_rate),
                    ((a + 1) % 4, fail),
                ] {
                    let (n, r) = go(s, b);
                    out.push((prob, n, r));
                }
            } else {
                let (n, r) = go(s, a);
                out.push((1.0, n, r));
            }
        });
        FrozenLake {
            nrow,
            ncol,
            cells,
            tables,
        }
    }
}

impl TableEnv for FrozenLake {
    const ACTIONS: Option<usize> = Some(4);
    #[inline(always)]
    fn tables(&self) -> &Tables {
        &self.tables
    }
    fn drawing(&self) -> Option<Layout> {
        let (h, w) = (self.nrow, self.ncol);
        let xy = |s: usize| (s % w, h - 1 - s / w);
        let of = |ch: u8| {
            (0..self.cells.len())
                .filter(|&s| self.cells[s] == ch)
                .map(xy)
                .collect::<Vec<_>>()
        };
        Some(Layout {
            width: w,
            height: h,
            cells: (0..self.cells.len()).map(xy).collect(),
            start: xy(self.tables.starts()[0].0),
            goals: of(b'G').into_iter().map(|c| (c, 1.0)).collect(),
            walls: Vec::new(),
            // Holes are drawn as the cliffs are: cells that end badly.
            cliffs: of(b'H'),
            holes: true,
            wind: Vec::new(),
            actions: vec![(-1, 0), (0, -1), (1, 0), (0, 1)],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Environment;

    fn params() -> FrozenLakeParams {
        serde_json::from_value(serde_json::json!({})).unwrap()
    }

    #[test]
    fn the_4x4_map_by_hand() {
        let env = FrozenLake::new(&params());
        assert_eq!((env.n_states(), env.n_actions()), (16, 4));
        assert_eq!(env.starts(), vec![(0, 1.0)]);
        let m = env.model();
        // From 0, LEFT: directions UP, LEFT, DOWN -> 0, 0, 4; merged 0 with 1/3 + 1/3.
        let o = m.outcomes(0, 0);
        assert_eq!(o.len(), 2);
        assert_eq!((o[0].next, o[1].next), (0, 4));
        assert_eq!(o[0].prob, (1.0 - 1.0 / 3.0) / 2.0 + 1.0 / 3.0);
        // 14 RIGHT reaches the goal 15 with reward 1 and ends.
        assert!(
            m.outcomes(14, 2)
                .iter()
                .any(|t| t.next == 15 && t.reward == 1.0)
        );
        assert!(env.is_terminal(15) && env.is_terminal(5) && !env.is_terminal(6));
        let l = env.layout().unwrap();
        assert_eq!((l.cliffs.len(), l.holes), (4, true));
        assert_eq!(l.goals, vec![((3, 0), 1.0)]);
    }

    #[test]
    fn bad_maps_are_located() {
        let mut p = params();
        p.desc = Some(vec!["SFX".into(), "FF".into()]);
        p.success_rate = 2.0;
        let probs = p.problems();
        assert!(
            probs
                .iter()
                .any(|(p, m)| p == "desc[0]" && m.contains("'X'"))
        );
        assert!(
            probs
                .iter()
                .any(|(p, m)| p == "desc[1]" && m.contains("ragged"))
        );
        assert!(probs.iter().any(|(p, _)| p == "success_rate"));
        p.desc = Some(vec!["FFG".into()]);
        p.success_rate = 0.5;
        assert!(p.problems().iter().any(|(_, m)| m.contains("no start")));
        assert!(params().problems().is_empty());
    }
}
