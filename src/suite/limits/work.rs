//! Upper bounds of the work of a plan and of one configuration, from their parameters
//! (nothing is built): runs and environment steps (`Plan::size`, the episode bound),
//! planning updates, and the cost of Q-value iteration's sweeps.

use crate::run::algo::AlgorithmSpec;
use crate::run::env::EnvSpec;
use crate::suite::evaluate;
use crate::suite::plan::{self, Plan};

impl Plan {
    /// Total (runs, environment steps) of the plan; a Q-value iteration counts as one run
    /// and no steps; an evaluation stage counts as its most expensive possible selection.
    pub fn size(&self) -> (u64, u64) {
        let mut runs = 0u64;
        let mut steps = 0u64;
        for e in &self.experiments {
            for c in &e.configs {
                runs = runs.saturating_add(c.repetitions as u64);
                let per = c.budget.timesteps.unwrap_or(0);
                steps = steps.saturating_add(per.saturating_mul(c.repetitions as u64));
            }
            // An evaluation stage: its most expensive possible selection.
            let (r, s, _) = evaluate::bound(e);
            runs = runs.saturating_add(r);
            steps = steps.saturating_add(s);
        }
        (runs, steps)
    }

    /// An upper bound of the environment steps of episode budgets (episodes times the
    /// maximum episode length) and of Q-value iteration's greedy rollouts
    /// (`rollout_episodes` times `rollout_max_length`), over every repetition.
    pub fn episode_step_bound(&self) -> u64 {
        self.experiments.iter().fold(0u64, |b, e| {
            e.configs
                .iter()
                .fold(b, |b, c| b.saturating_add(config_step_bound(c)))
                .saturating_add(evaluate::bound(e).2)
        })
    }
}

/// The planning updates a configuration may make over its repetitions, at most: its
/// `planning_steps` times its real steps (the timestep budget, or the episode bound).
pub fn planning_bound(c: &plan::RunConfig) -> u64 {
    let reps = c.repetitions as u64;
    let steps = c
        .budget
        .timesteps
        .unwrap_or(0)
        .saturating_mul(reps)
        .saturating_add(config_step_bound(c));
    steps.saturating_mul(c.algorithm.planning_steps())
}

impl Plan {
    /// The planning updates the plan may make, at most ([`planning_bound`]).
    pub fn planning_updates(&self) -> u64 {
        self.experiments
            .iter()
            .flat_map(|e| &e.configs)
            .fold(0u64, |w, c| w.saturating_add(planning_bound(c)))
    }

    /// The operations Q-value iteration may take over the plan, at most
    /// ([`dp_work`]; evaluation stages rerun learners only).
    pub fn dp_work(&self) -> u64 {
        self.experiments
            .iter()
            .flat_map(|e| &e.configs)
            .fold(0u64, |w, c| w.saturating_add(dp_work(c).3))
    }
}

/// The cost of one sweep of Q-value iteration on `env`, from its parameters (nothing is
/// built): (transitions `(state, action, outcome)`, operations), at most. An operation is
/// one action value of a next state read for one transition (the sweep takes the maximum
/// over the next state's actions for every outcome), so a sweep costs about
/// transitions x actions.
pub fn sweep_cost(env: &EnvSpec) -> (u64, u64) {
    let m = |a: usize, b: usize| (a as u64).saturating_mul(b as u64);
    let bound = |transitions: u64, actions: usize| {
        (
            transitions,
            transitions.saturating_mul(actions.max(1) as u64),
        )
    };
    match env {
        // Without wind, and with the wind at one or (stochastic) three strengths.
        EnvSpec::WindyGridworld(p) => {
            let na = p.moves.n_actions();
            bound(
                m(p.width.saturating_mul(p.height), na).saturating_mul(4),
                na,
            )
        }
        // The intended move and the two perpendicular ones.
        EnvSpec::GridMap(p) => {
            let width = p.rows.iter().map(|r| r.chars().count()).max().unwrap_or(0);
            bound(
                m(p.rows.len().saturating_mul(width), 4).saturating_mul(3),
                4,
            )
        }
        // Exact, counted when the file was read.
        EnvSpec::TabularMdp(p) if p.file.is_some() => {
            p.file.as_ref().map_or((0, 0), |f| f.sweep_cost)
        }
        // Exact: each outcome reads its next state's actions.
        EnvSpec::TabularMdp(p) => {
            let actions: std::collections::BTreeMap<&str, u64> = p
                .states
                .iter()
                .map(|s| {
                    let n = s
                        .actions
                        .iter()
                        .fold(0u64, |n, a| n.saturating_add(a.copies as u64));
                    (s.name.as_str(), n)
                })
                .collect();
            p.states
                .iter()
                .flat_map(|s| &s.actions)
                .fold((0u64, 0u64), |(t, r), a| {
                    let reads = a.outcomes.iter().fold(0u64, |r, o| {
                        r.saturating_add(actions.get(o.next.as_str()).copied().unwrap_or(0).max(1))
                    });
                    (
                        t.saturating_add(m(a.copies, a.outcomes.len())),
                        r.saturating_add(reads.saturating_mul(a.copies as u64)),
                    )
                })
        }
        EnvSpec::RandomMdp(p) => bound(
            m(p.n_states, p.n_actions).saturating_mul(p.branching as u64),
            p.n_actions,
        ),
        EnvSpec::Bandit(p) => bound(p.arms as u64, p.arms),
        // The intended move and the two to its sides.
        EnvSpec::FrozenLake(p) => {
            let rows = p.rows();
            let width = rows.iter().map(|r| r.chars().count()).max().unwrap_or(0);
            bound(m(rows.len().saturating_mul(width), 4).saturating_mul(3), 4)
        }
        EnvSpec::CliffWalking(_) => bound(48 * 4 * 3, 4),
        EnvSpec::Taxi(_) => bound(500 * 6 * 3, 6),
        EnvSpec::Blackjack(_) => bound(715 * 2 * 10, 2),
        EnvSpec::RandomWalk(p) => bound(m(p.states, 2), 1),
    }
}

/// The dynamic programming work of configuration `c`: (transitions, operations of a
/// sweep, sweeps, operations in all), at most ([`sweep_cost`]); zero for a learner.
pub fn dp_work(c: &plan::RunConfig) -> (u64, u64, u64, u64) {
    match &c.algorithm {
        AlgorithmSpec::QValueIteration(p) => {
            let (t, per_sweep) = sweep_cost(&c.environment);
            let sweeps = p.max_sweeps as u64;
            (t, per_sweep, sweeps, per_sweep.saturating_mul(sweeps))
        }
        _ => (0, 0, 0, 0),
    }
}

/// The bound [`Plan::episode_step_bound`] counts for one configuration (all repetitions).
pub fn config_step_bound(c: &plan::RunConfig) -> u64 {
    let reps = c.repetitions as u64;
    let per = match (
        c.budget.timesteps,
        c.budget.episodes,
        c.budget.max_episode_length,
        &c.algorithm,
    ) {
        (_, _, _, AlgorithmSpec::QValueIteration(p)) => {
            p.rollout_episodes.saturating_mul(p.rollout_max_length)
        }
        (None, Some(n), Some(t), _) => n.saturating_mul(t),
        _ => 0,
    };
    per.saturating_mul(reps)
}
