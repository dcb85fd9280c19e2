//! The Stochastic Windy Gridworld of the course (its parameters in `rlsuite list`; the wind made stochastic) and Sutton & Barto's
//! variants (Example 6.5, Exercises 6.9 and 6.10).
//!
//! State `s = x * height + y` (column-major, `x` from the left, `y` from the bottom).
//! Actions `0` up, `1` right, `2` down, `3` left; with king's moves `4` up-right,
//! `5` down-right, `6` down-left, `7` up-left, and `8` stay.
//!
//! One step from `(x, y)` with action `a`:
//! 1. move by the action and clip to the grid;
//! 2. with probability `wind_probability` the wind blows: its strength is that of the
//!    arrival column (or of the departure column, `wind_column: departure`); with
//!    `stochastic_wind` and a nonzero strength `w`, the strength is `w - 1`, `w` or
//!    `w + 1` with probability 1/3 each (a column without wind stays calm); the strength
//!    is added to `y`;
//! 3. clip to the grid again.
//!
//! The reward is that of the goal entered, which ends the episode, or `step_reward`.
//!
//! Random numbers per step (fixed, so runs are reproducible): one `uniform()` for the
//! wind's Bernoulli draw, always; then, only with `stochastic_wind` when the wind blows
//! in a windy column, one `below(3)` for the variation (`0` -> -1, `1` -> 0, `2` -> +1).
//!
//! The environment built and its steps and model are here; its parameters and action sets
//! in `params.rs`, their check in `problems.rs`.

mod params;
mod problems;

pub use params::{DELTAS, Goal, Moves, WindColumn, WindyParams};

use crate::run::env::{Environment, Layout, Model, Step, Transition};
use crate::run::rng::RunRng;

/// The built environment.
#[derive(Clone, Debug)]
pub struct WindyGridworld {
    width: usize,
    height: usize,
    n_actions: usize,
    start: usize,
    wind: Vec<i32>,
    wind_probability: f64,
    departure: bool,
    stochastic: bool,
    step_reward: f64,
    /// Per state: the goal's reward, or NaN when the state is not a goal.
    goal_reward: Vec<f64>,
    terminal: Vec<bool>,
    /// Per `(s, a)`, precomputed from [`Self::moved`] and [`Self::land`] (so the step loop
    /// does no division): the next state without wind, with the wind's strength `w`, with
    /// `w - 1` and with `w + 1`, and whether the strength varies (stochastic, `w != 0`).
    table: Vec<Moved>,
    /// Per state: the reward of entering it.
    entry_reward: Vec<f64>,
    params: WindyParams,
}

#[derive(Clone, Copy, Debug)]
struct Moved {
    next: [u32; 4],
    varies: bool,
}

impl WindyGridworld {
    /// Build from parameters free of problems.
    pub fn new(p: &WindyParams) -> Self {
        let n = p.width * p.height;
        let mut goal_reward = vec![f64::NAN; n];
        let mut terminal = vec![false; n];
        for g in &p.goals {
            let s = g.at[0] * p.height + g.at[1];
            goal_reward[s] = g.reward;
            terminal[s] = true;
        }
        let mut env = WindyGridworld {
            width: p.width,
            height: p.height,
            n_actions: p.moves.n_actions(),
            start: p.start[0] * p.height + p.start[1],
            wind: p.wind.clone(),
            wind_probability: p.wind_probability,
            departure: p.wind_column == WindColumn::Departure,
            stochastic: p.stochastic_wind,
            step_reward: p.step_reward,
            goal_reward,
            terminal,
            table: Vec::new(),
            entry_reward: Vec::new(),
            params: p.clone(),
        };
        env.entry_reward = (0..n)
            .map(|s| {
                if env.terminal[s] {
                    env.goal_reward[s]
                } else {
                    env.step_reward
                }
            })
            .collect();
        env.table = (0..n * env.n_actions)
            .map(|i| {
                let (nx, ny, w) = env.moved(i / env.n_actions, i % env.n_actions);
                let to = |strength: i32| env.land(nx, ny, strength).next as u32;
                Moved {
                    next: [
                        to(0),
                        to(w),
                        to(w.saturating_sub(1)),
                        to(w.saturating_add(1)),
                    ],
                    varies: env.stochastic && w != 0,
                }
            })
            .collect();
        env
    }

    /// The parameters this environment was built from.
    pub fn params(&self) -> &WindyParams {
        &self.params
    }

    /// The move before the wind: `(x, y)` after clipping, and the wind's strength
    /// (of the arrival or departure column).
    #[inline(always)]
    fn moved(&self, s: usize, a: usize) -> (usize, i32, i32) {
        let (x, y) = ((s / self.height) as i32, (s % self.height) as i32);
        let (dx, dy) = DELTAS[a];
        let nx = (x + dx).clamp(0, self.width as i32 - 1);
        let ny = (y + dy).clamp(0, self.height as i32 - 1);
        let col = if self.departure { x } else { nx };
        (nx as usize, ny, self.wind[col as usize])
    }

    /// The state reached from column `nx`, row `ny` pushed up by `w` (clipped), and its
    /// step outcome.
    #[inline(always)]
    fn land(&self, nx: usize, ny: i32, w: i32) -> Step {
        // Saturating: a wind of any strength is clipped at the grid's edge (`i32::MAX`
        // included), never an overflow.
        let y = ny.saturating_add(w).clamp(0, self.height as i32 - 1) as usize;
        let next = nx * self.height + y;
        let terminal = self.terminal[next];
        let reward = if terminal {
            self.goal_reward[next]
        } else {
            self.step_reward
        };
        Step {
            next,
            reward,
            terminal,
        }
    }
}

impl Environment for WindyGridworld {
    fn n_states(&self) -> usize {
        self.width * self.height
    }
    fn n_actions(&self) -> usize {
        self.n_actions
    }
    fn reset(&self, _rng: &mut RunRng) -> usize {
        self.start
    }
    #[inline(always)]
    fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step {
        // the table holds exactly `land(moved(s, a), strength)` for each strength
        let m = &self.table[s * self.n_actions + a];
        let next = if rng.bernoulli(self.wind_probability) {
            if m.varies {
                // below(3): 0 -> w - 1, 1 -> w, 2 -> w + 1
                m.next[[2, 1, 3][rng.below(3)]]
            } else {
                m.next[1]
            }
        } else {
            m.next[0]
        } as usize;
        Step {
            next,
            reward: self.entry_reward[next],
            terminal: self.terminal[next],
        }
    }
    fn is_terminal(&self, s: usize) -> bool {
        self.terminal[s]
    }
    fn model(&self) -> Model {
        let p = self.wind_probability;
        Model::from_fn(
            self.n_states(),
            self.n_actions,
            self.terminal.clone(),
            |s, a, out| {
                let (nx, ny, w) = self.moved(s, a);
                let mut push = |prob: f64, strength: i32| {
                    let st = self.land(nx, ny, strength);
                    out.push(Transition {
                        next: st.next,
                        prob,
                        reward: st.reward,
                    });
                };
                push(1.0 - p, 0);
                if self.stochastic && w != 0 {
                    for d in -1..=1 {
                        push(p / 3.0, w.saturating_add(d));
                    }
                } else {
                    push(p, w);
                }
            },
        )
    }
    fn layout(&self) -> Option<Layout> {
        let h = self.height;
        Some(Layout {
            width: self.width,
            height: h,
            cells: (0..self.n_states()).map(|s| (s / h, s % h)).collect(),
            start: (self.start / h, self.start % h),
            goals: self
                .params
                .goals
                .iter()
                .map(|g| ((g.at[0], g.at[1]), g.reward))
                .collect(),
            walls: Vec::new(),
            cliffs: Vec::new(),
            holes: false,
            wind: self.wind.clone(),
            actions: DELTAS[..self.n_actions].to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn course_defaults_numbering_and_dynamics() {
        let env = WindyGridworld::new(&WindyParams::default());
        let mut rng = RunRng::seed_from_u64(1);
        assert_eq!(env.n_states(), 70);
        assert_eq!(env.n_actions(), 4);
        assert_eq!(env.reset(&mut rng), 3);
        assert!(env.is_terminal(52));
        // from (6, 3) moving right lands in column 7 (wind 2): no wind -> goal (7,3) = 52
        let m = env.model();
        let o = m.outcomes(6 * 7 + 3, 1);
        assert_eq!(o.len(), 2);
        let calm = o.iter().find(|t| t.next == 52).unwrap();
        assert!((calm.prob - 0.2).abs() < 1e-12);
        assert_eq!(calm.reward, 35.0); // the course's bug gave -1 here
        let windy = o.iter().find(|t| t.next == 7 * 7 + 5).unwrap();
        assert!((windy.prob - 0.8).abs() < 1e-12);
        assert_eq!(windy.reward, -1.0);
        // the goal is absorbing in the model
        assert_eq!(
            m.outcomes(52, 0),
            &[Transition {
                next: 52,
                prob: 1.0,
                reward: 0.0
            }]
        );
    }

    #[test]
    fn winds_of_any_strength_are_clipped_at_the_edge() {
        // The extremes of the type, both signs, steady and stochastic: the model and the
        // sampler agree, every wind at least the grid's height lands on its edge row.
        for (wind, stochastic) in [
            (i32::MAX, false),
            (i32::MAX, true),
            (i32::MAX - 1, true),
            (i32::MIN, false),
            (i32::MIN, true),
            (i32::MIN + 1, true),
            (1_000_000, true),
        ] {
            let p = WindyParams {
                width: 3,
                height: 4,
                start: [0, 0],
                goals: vec![Goal {
                    at: [2, 3],
                    reward: 1.0,
                }],
                wind: vec![0, wind, 0],
                stochastic_wind: stochastic,
                ..WindyParams::default()
            };
            assert!(p.problems().is_empty(), "{:?}", p.problems());
            let env = WindyGridworld::new(&p);
            let edge = if wind > 0 { 3 } else { 0 };
            let m = env.model();
            let mut rng = RunRng::seed_from_u64(3);
            for s in [0, 1, 2] {
                // RIGHT from column 0 into the windy column 1.
                let outs = m.outcomes(s, 1);
                let total: f64 = outs.iter().map(|t| t.prob).sum();
                assert!((total - 1.0).abs() < 1e-12, "{wind}: {outs:?}");
                assert!(outs.iter().any(|t| t.next == 4 + edge), "{wind}: {outs:?}");
                for t in outs.iter().filter(|t| t.next != 4 + s) {
                    assert_eq!(t.next, 4 + edge, "{wind} {stochastic}: {outs:?}");
                }
                for _ in 0..50 {
                    let n = env.step(s, 1, &mut rng).next;
                    assert!(n == 4 + s || n == 4 + edge, "{wind}: {n}");
                }
            }
        }
    }
}
