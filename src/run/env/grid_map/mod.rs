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
//! A map may change during a repetition (Sutton & Barto Figures 8.4 and 8.5, the blocking
//! and shortcut mazes): each of `changes` replaces the map after `at_step` real steps of
//! the repetition (steps `at_step + 1, ...`, 1-based, are taken in it). A change may move
//! walls only: every other cell (start, goals, cliffs) stays where it is, so the start,
//! the terminal states and the numbering never change. The exact model
//! ([`Environment::model`]), and so the DP line and the evaluation of learned policies, is
//! the map in force at the end of the budget: the last change's.
//!
//! `scale: k` draws every character as a `k x k` block (the mazes of Example 8.4): walls,
//! cliffs and plain cells fill their block, a start or goal keeps the block's top-left
//! cell and leaves the rest plain.
//!
//! Random numbers per step: none when `slip_probability` is 0; otherwise one `uniform()`
//! for whether the move slips and, when it does, one `below(2)` (perpendicular mode:
//! `0` -> the action after it clockwise, `1` -> the one before) or `below(3)` (uniform
//! mode: `0` intended, `1` clockwise, `2` anticlockwise).

mod problems;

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
    /// Maps replacing `rows` during a repetition, in increasing `at_step` (walls may move;
    /// start, goals and cliffs stay).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub changes: Vec<MapChange>,
    /// Each character drawn as a `scale x scale` block (1: as written).
    #[serde(default = "default_scale", skip_serializing_if = "is_one")]
    pub scale: usize,
}

/// A map in force from a real time step of the repetition on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapChange {
    /// The real steps taken before the change (at least 1, below the timestep budget).
    pub at_step: u64,
    /// The new map, as `rows`, of the same size.
    pub rows: Vec<String>,
}

fn default_scale() -> usize {
    1
}
fn is_one(k: &usize) -> bool {
    *k == 1
}

/// The largest `scale`.
pub const MAX_SCALE: usize = 64;

/// `rows` with every character as a `k x k` block (start and goals at the block's
/// top-left cell).
fn scaled(rows: &[String], k: usize) -> Vec<String> {
    let mut out = Vec::with_capacity(rows.len() * k);
    for row in rows {
        for i in 0..k {
            let mut line = String::with_capacity(row.len() * k);
            for ch in row.chars() {
                for j in 0..k {
                    let keep = matches!(ch, '#' | 'C' | '.') || (i == 0 && j == 0);
                    line.push(if keep { ch } else { '.' });
                }
            }
            out.push(line);
        }
    }
    out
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
    /// The real steps at which the map changes.
    pub fn change_steps(&self) -> Vec<u64> {
        self.changes.iter().map(|c| c.at_step).collect()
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
    /// `go(s, d)` for every state and direction, precomputed (no division in the loop),
    /// per map in force: `table[(phase * n_states + s) * 4 + d]`, the last phase being the
    /// final map.
    table: Vec<Step>,
    /// The real steps after which phase `1, 2, ...` begins.
    change_at: Vec<u64>,
}

/// The cells of a map (already scaled) and its start.
fn parse(rows: &[String], p: &GridMapParams) -> (Vec<Cell>, usize) {
    let height = rows.len();
    let width = rows[0].chars().count();
    let mut cells = vec![Cell::Plain; width * height];
    let mut start = 0;
    for (r, row) in rows.iter().enumerate() {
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
    (cells, start)
}

impl GridMap {
    /// Build from parameters free of problems.
    pub fn new(p: &GridMapParams) -> Self {
        let k = p.scale.max(1);
        let rows = scaled(&p.rows, k);
        let height = rows.len();
        let width = rows[0].chars().count();
        let (cells, start) = parse(&rows, p);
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
            change_at: p.change_steps(),
        };
        let n = width * height * 4;
        let mut table = Vec::with_capacity(n * (1 + p.changes.len()));
        table.extend((0..n).map(|i| env.go(i / 4, i % 4)));
        for ch in &p.changes {
            env.cells = parse(&scaled(&ch.rows, k), p).0;
            table.extend((0..n).map(|i| env.go(i / 4, i % 4)));
        }
        env.table = table;
        env
    }

    /// The direction actually moved for action `a` (the slip's draws).
    #[inline(always)]
    fn direction(&self, a: usize, rng: &mut RunRng) -> usize {
        if self.slip > 0.0 && rng.bernoulli(self.slip) {
            match self.mode {
                SlipMode::Perpendicular => [(a + 1) % 4, (a + 3) % 4][rng.below(2)],
                SlipMode::UniformOfThree => [a, (a + 1) % 4, (a + 3) % 4][rng.below(3)],
            }
        } else {
            a
        }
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
        let d = self.direction(a, rng);
        let last = self.change_at.len() * self.n_states() * 4;
        self.table[last + s * 4 + d]
    }
    #[inline(always)]
    fn step_at(&self, s: usize, a: usize, t: u64, rng: &mut RunRng) -> Step {
        let d = self.direction(a, rng);
        let mut phase = 0;
        while phase < self.change_at.len() && self.change_at[phase] <= t {
            phase += 1;
        }
        self.table[(phase * self.n_states() + s) * 4 + d]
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
            changes: Vec::new(),
            scale: 1,
        }
    }

    #[test]
    fn a_change_moves_walls_at_its_step_and_the_model_is_the_last_map() {
        // S # G  ->  S . G after 2 steps
        let mut p = params(&["S#G"]);
        p.changes = vec![MapChange {
            at_step: 2,
            rows: vec!["S.G".into()],
        }];
        assert!(p.problems().is_empty(), "{:?}", p.problems());
        let env = GridMap::new(&p);
        let mut rng = RunRng::seed_from_u64(0);
        // height 1: state = x; right from 0
        assert_eq!(env.step_at(0, 1, 0, &mut rng).next, 0);
        assert_eq!(env.step_at(0, 1, 1, &mut rng).next, 0);
        assert_eq!(env.step_at(0, 1, 2, &mut rng).next, 1);
        assert_eq!(env.step(0, 1, &mut rng).next, 1);
        assert_eq!(env.model().outcomes(0, 1)[0].next, 1);
        assert!(env.layout().unwrap().walls.is_empty());
    }

    #[test]
    fn changes_are_located_when_wrong() {
        let mut p = params(&["S#G", "..."]);
        p.changes = vec![
            MapChange {
                at_step: 5,
                rows: vec!["S.G".into()],
            },
            MapChange {
                at_step: 5,
                rows: vec!["S.G".into(), ".G".into()],
            },
            MapChange {
                at_step: 9,
                rows: vec!["..G".into(), "..S".into()],
            },
        ];
        let probs = p.problems();
        let has = |path: &str, text: &str| probs.iter().any(|(p, m)| p == path && m.contains(text));
        assert!(
            has("changes[0].rows", "found 1 rows, expected 2"),
            "{probs:?}"
        );
        assert!(has(
            "changes[1].at_step",
            "increasing at_step: found 5 after 5"
        ));
        assert!(has(
            "changes[1].rows[1]",
            "row 1 has 2 characters, expected 3"
        ));
        assert!(has(
            "changes[2].rows[0]",
            "'.' at row 0, column 0 where `rows` has 'S'"
        ));
        assert!(has("changes[2].rows[1]", "'S' at row 1, column 2"));
    }

    #[test]
    fn a_scaled_map_keeps_one_start_and_one_goal_per_block() {
        let mut p = params(&["S#G"]);
        p.scale = 2;
        assert!(p.problems().is_empty());
        let env = GridMap::new(&p);
        let l = env.layout().unwrap();
        assert_eq!((l.width, l.height), (6, 2));
        assert_eq!(l.walls, vec![(2, 0), (2, 1), (3, 0), (3, 1)]);
        assert_eq!(l.goals, vec![((4, 1), 0.0)]);
        assert_eq!(l.start, (0, 1));
        p.scale = 0;
        assert!(p.problems().iter().any(|(p, _)| p == "scale"));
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
