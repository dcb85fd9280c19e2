//! A gridworld drawn as rows of characters in the suite: Cliff Walking, FrozenLake-style
//! lakes, custom mazes.
//!
//! States are numbered like the windy gridworld: `s = x * height + y`, `x` the column
//! from the left, `y` the row from the bottom (the last row of the map is `y = 0`).
//! Every cell is a state (walls are simply never entered). Actions `0` up, `1` right,
//! `2` down, `3` left.
//!
//! One step: the intended move may slip (see [`SlipMode`]); the resulting move into a
//! wall or off the grid leaves the agent in place; into a cliff gives `cliff_reward` and
//! puts the agent back on the start (the episode continues); into a goal gives its reward
//! and ends the episode; otherwise `step_reward`.
//!
//! Random numbers per step: none when `slip_probability` is 0; otherwise one `uniform()`
//! for whether the move slips and, when it does, one `below(2)` (perpendicular mode:
//! `0` -> the action after it clockwise, `1` -> the one before) or `below(3)` (uniform
//! mode: `0` intended, `1` clockwise, `2` anticlockwise).

use crate::run::env::{Environment, Layout, Model, Step, Transition};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// How a slippery move goes astray.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SlipMode {
    /// With probability `slip_probability` the move is replaced by one of the two
    /// perpendicular moves, each with half of it.
    #[default]
    Perpendicular,
    /// With probability `slip_probability` the move is one of the intended and the two
    /// perpendicular moves, uniformly; `slip_probability: 1` is Gymnasium's FrozenLake
    /// (`is_slippery`: each of the three with probability 1/3).
    UniformOfThree,
}

/// Parameters of a drawn grid map.
///
/// Characters: `S` start, `G` goal (reward `goal_reward`, or per-digit goals `1`..`9`
/// with rewards from `goal_rewards`), `#` wall, `C` cliff (reward `cliff_reward`, back to
/// the start), `.` plain cell. The first row is the top of the grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GridMapParams {
    /// The rows of the map, top row first, all of the same length.
    pub rows: Vec<String>,
    /// Reward for entering a `G` cell (the episode ends).
    #[serde(default = "default_goal_reward")]
    pub goal_reward: f64,
    /// Rewards of the digit goals: `goal_rewards[0]` for `1` cells, `[1]` for `2`, ...
    #[serde(default)]
    pub goal_rewards: Vec<f64>,
    /// Reward on every other step.
    #[serde(default = "default_step_reward")]
    pub step_reward: f64,
    /// Reward for stepping into a cliff cell, which sends the agent back to the start.
    #[serde(default = "default_cliff_reward")]
    pub cliff_reward: f64,
    /// Probability that the intended move is replaced by one of the two perpendicular moves
    /// (each with half of it), as in FrozenLake's slippery ice. 0 is deterministic.
    #[serde(default)]
    pub slip_probability: f64,
    /// How a slipping move goes astray (`perpendicular`, or `uniform_of_three` for
    /// Gymnasium's scheme).
    #[serde(default)]
    pub slip_mode: SlipMode,
}

fn default_goal_reward() -> f64 {
    0.0
}
fn default_step_reward() -> f64 {
    -1.0
}
fn default_cliff_reward() -> f64 {
    -100.0
}

impl GridMapParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = Vec::new();
        if self.rows.is_empty() || self.rows[0].is_empty() {
            out.push((
                "rows".into(),
                "the map is empty: needs at least one row and one column".into(),
            ));
            return out;
        }
        let w0 = self.rows[0].chars().count();
        if let Some(m) = crate::run::env::too_many_states(w0, self.rows.len()) {
            out.push(("rows".into(), m));
            return out;
        }
        let mut starts = Vec::new();
        let mut goals = 0;
        for (r, row) in self.rows.iter().enumerate() {
            let len = row.chars().count();
            if len != w0 {
                out.push((
                    format!("rows[{r}]"),
                    format!("ragged map: row {r} has {len} characters, row 0 has {w0}"),
                ));
            }
            for (c, ch) in row.chars().enumerate() {
                match ch {
                    'S' => starts.push((r, c)),
                    'G' => goals += 1,
                    '1'..='9' => {
                        goals += 1;
                        let k = ch as usize - '1' as usize;
                        if k >= self.goal_rewards.len() {
                            out.push((
                                format!("rows[{r}]"),
                                format!(
                                    "goal '{ch}' at row {r}, column {c} has no reward: goal_rewards has {} entries, needs at least {}",
                                    self.goal_rewards.len(),
                                    k + 1
                                ),
                            ));
                        }
                    }
                    '.' | '#' | 'C' => {}
                    _ => out.push((
                        format!("rows[{r}]"),
                        format!("unknown character '{ch}' at row {r}, column {c} (expected one of S G # C . 1-9)"),
                    )),
                }
            }
        }
        match starts.len() {
            0 => out.push(("rows".into(), "no start cell 'S'".into())),
            1 => {}
            n => out.push((
                "rows".into(),
                format!(
                    "{n} start cells 'S', expected one: at {}",
                    starts
                        .iter()
                        .map(|(r, c)| format!("row {r} column {c}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
        if goals == 0 {
            out.push(("rows".into(), "no goal cell ('G' or a digit 1-9)".into()));
        }
        if !(0.0..=1.0).contains(&self.slip_probability) {
            out.push((
                "slip_probability".into(),
                format!(
                    "must be a probability in [0, 1], found {}",
                    self.slip_probability
                ),
            ));
        }
        for (name, v) in [
            ("goal_reward", self.goal_reward),
            ("step_reward", self.step_reward),
            ("cliff_reward", self.cliff_reward),
        ] {
            if !v.is_finite() {
                out.push((name.into(), format!("must be finite, found {v}")));
            }
        }
        for (i, v) in self.goal_rewards.iter().enumerate() {
            if !v.is_finite() {
                out.push((
                    format!("goal_rewards[{i}]"),
                    format!("must be finite, found {v}"),
                ));
            }
        }
        out
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Cell {
    Plain,
    Wall,
    Cliff,
    Goal(f64),
}

/// `(dx, dy)` of the four actions.
const DELTAS: [(i32, i32); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];

/// The built environment.
#[derive(Clone, Debug)]
pub struct GridMap {
    width: usize,
    height: usize,
    start: usize,
    cells: Vec<Cell>,
    terminal: Vec<bool>,
    step_reward: f64,
    cliff_reward: f64,
    slip: f64,
    mode: SlipMode,
    /// `go(s, d)` for every state and direction, precomputed (no division in the loop).
    table: Vec<Step>,
}

impl GridMap {
    /// Build from parameters free of problems.
    pub fn new(p: &GridMapParams) -> Self {
        let height = p.rows.len();
        let width = p.rows[0].chars().count();
        let mut cells = vec![Cell::Plain; width * height];
        let mut start = 0;
        for (r, row) in p.rows.iter().enumerate() {
            let y = height - 1 - r;
            for (x, ch) in row.chars().enumerate() {
                let s = x * height + y;
                cells[s] = match ch {
                    '#' => Cell::Wall,
                    'C' => Cell::Cliff,
                    'G' => Cell::Goal(p.goal_reward),
                    '1'..='9' => Cell::Goal(p.goal_rewards[ch as usize - '1' as usize]),
                    'S' => {
                        start = s;
                        Cell::Plain
                    }
                    _ => Cell::Plain,
                };
            }
        }
        let terminal = cells.iter().map(|c| matches!(c, Cell::Goal(_))).collect();
        let mut env = GridMap {
            width,
            height,
            start,
            cells,
            terminal,
            step_reward: p.step_reward,
            cliff_reward: p.cliff_reward,
            slip: p.slip_probability,
            mode: p.slip_mode,
            table: Vec::new(),
        };
        env.table = (0..width * height * 4)
            .map(|i| env.go(i / 4, i % 4))
            .collect();
        env
    }

    /// The outcome of actually moving in direction `d` from `s`.
    #[inline(always)]
    fn go(&self, s: usize, d: usize) -> Step {
        let (x, y) = ((s / self.height) as i32, (s % self.height) as i32);
        let (dx, dy) = DELTAS[d];
        let (nx, ny) = (x + dx, y + dy);
        let mut next = s;
        if nx >= 0 && ny >= 0 && (nx as usize) < self.width && (ny as usize) < self.height {
            next = nx as usize * self.height + ny as usize;
        }
        match self.cells[next] {
            Cell::Wall => Step {
                next: s,
                reward: self.step_reward,
                terminal: false,
            },
            Cell::Plain => Step {
                next,
                reward: self.step_reward,
                terminal: false,
            },
            Cell::Cliff => Step {
                next: self.start,
                reward: self.cliff_reward,
                terminal: false,
            },
            Cell::Goal(r) => Step {
                next,
                reward: r,
                terminal: true,
            },
        }
    }
}

impl Environment for GridMap {
    fn n_states(&self) -> usize {
        self.width * self.height
    }
    fn n_actions(&self) -> usize {
        4
    }
    fn reset(&self, _rng: &mut RunRng) -> usize {
        self.start
    }
    #[inline(always)]
    fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step {
        let mut d = a;
        if self.slip > 0.0 && rng.bernoulli(self.slip) {
            d = match self.mode {
                SlipMode::Perpendicular => [(a + 1) % 4, (a + 3) % 4][rng.below(2)],
                SlipMode::UniformOfThree => [a, (a + 1) % 4, (a + 3) % 4][rng.below(3)],
            };
        }
        self.table[s * 4 + d]
    }
    fn is_terminal(&self, s: usize) -> bool {
        self.terminal[s]
    }
    fn model(&self) -> Model {
        let p = self.slip;
        Model::from_fn(self.n_states(), 4, self.terminal.clone(), |s, a, out| {
            let mut push = |prob: f64, d: usize| {
                let st = self.go(s, d);
                out.push(Transition {
                    next: st.next,
                    prob,
                    reward: st.reward,
                });
            };
            let (cw, acw) = ((a + 1) % 4, (a + 3) % 4);
            match self.mode {
                SlipMode::Perpendicular => {
                    push(1.0 - p, a);
                    push(p / 2.0, cw);
                    push(p / 2.0, acw);
                }
                SlipMode::UniformOfThree => {
                    push(1.0 - p + p / 3.0, a);
                    push(p / 3.0, cw);
                    push(p / 3.0, acw);
                }
            }
        })
    }
    fn layout(&self) -> Option<Layout> {
        let h = self.height;
        let xy = |s: usize| (s / h, s % h);
        let of = |f: fn(&Cell) -> bool| {
            (0..self.n_states())
                .filter(|&s| f(&self.cells[s]))
                .map(xy)
                .collect::<Vec<_>>()
        };
        Some(Layout {
            width: self.width,
            height: h,
            cells: (0..self.n_states()).map(xy).collect(),
            start: xy(self.start),
            goals: (0..self.n_states())
                .filter_map(|s| match self.cells[s] {
                    Cell::Goal(r) => Some((xy(s), r)),
                    _ => None,
                })
                .collect(),
            walls: of(|c| *c == Cell::Wall),
            cliffs: of(|c| *c == Cell::Cliff),
            holes: false,
            wind: Vec::new(),
            actions: DELTAS.to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(rows: &[&str]) -> GridMapParams {
        GridMapParams {
            rows: rows.iter().map(|r| r.to_string()).collect(),
            goal_reward: 0.0,
            goal_rewards: vec![],
            step_reward: -1.0,
            cliff_reward: -100.0,
            slip_probability: 0.0,
            slip_mode: SlipMode::Perpendicular,
        }
    }

    #[test]
    fn cliff_walls_and_edges() {
        // y: row "S#G" is y = 1, row "C.." is y = 0; height 2
        let env = GridMap::new(&params(&["S#G", "C.."]));
        let mut rng = RunRng::seed_from_u64(0);
        let start = env.reset(&mut rng);
        assert_eq!(start, 1);
        // right from start hits the wall: stay
        assert_eq!(env.step(start, 1, &mut rng).next, start);
        // up from start: off the grid, stay
        assert_eq!(env.step(start, 0, &mut rng).next, start);
        // down from start: cliff -> back to start with -100
        let st = env.step(start, 2, &mut rng);
        assert_eq!((st.next, st.reward, st.terminal), (start, -100.0, false));
        // from (2,0) up: goal (2,1) = state 5
        let st = env.step(2 * 2, 0, &mut rng);
        assert_eq!((st.next, st.reward, st.terminal), (5, 0.0, true));
        let l = env.layout().unwrap();
        assert_eq!(l.walls, vec![(1, 1)]);
        assert_eq!(l.cliffs, vec![(0, 0)]);
        assert_eq!(l.goals, vec![((2, 1), 0.0)]);
    }

    #[test]
    fn problems_name_rows_columns_and_chars() {
        let p = params(&["S..", "..x", "S."]);
        let probs = p.problems();
        assert!(
            probs
                .iter()
                .any(|(p, m)| p == "rows[1]" && m.contains("'x'") && m.contains("row 1, column 2")),
            "{probs:?}"
        );
        assert!(probs.iter().any(|(p, m)| p == "rows[2]"
            && m.contains("row 2 has 2")
            && m.contains("row 0 has 3")));
        assert!(probs.iter().any(|(_, m)| m.contains("2 start cells")));
        assert!(probs.iter().any(|(_, m)| m.contains("no goal")));
        let mut q = params(&["..G"]);
        q.slip_probability = -0.1;
        let probs = q.problems();
        assert!(probs.iter().any(|(_, m)| m.contains("no start")));
        assert!(probs.iter().any(|(p, _)| p == "slip_probability"));
        let mut d = params(&["S.2"]);
        d.goal_rewards = vec![1.0];
        assert!(d.problems().iter().any(|(_, m)| m.contains("goal '2'")));
        assert!(params(&["S.G"]).problems().is_empty());
    }
}
