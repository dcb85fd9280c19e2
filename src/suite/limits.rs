//! The suite's size limits, checked before the work they limit: the file's size and the
//! magnitude of its numbers, the configurations its grids expand to (from the list
//! lengths, before anything is expanded), and the runs, repetitions, environment steps
//! and dynamic programming work (sweeps x transitions x actions) of the expanded plan
//! (`--allow-large` raises the soft limits, never the hard ones).

use crate::error::{Diagnostic, Error, Result};
use crate::run::algo::AlgorithmSpec;
use crate::run::env::EnvSpec;
use crate::suite::evaluate;
use crate::suite::path::Path;
use crate::suite::plan::{self, Plan};
use serde_json::{Map, Value};

/// Limits above which a suite needs `--allow-large` to run.
pub const MAX_RUNS: u64 = 20_000;
/// Environment steps above which a suite needs `--allow-large` to run.
pub const MAX_STEPS: u64 = 5_000_000_000;
/// Operations of Q-value iteration ([`sweep_cost`] times `max_sweeps`, over the suite)
/// above which a suite needs `--allow-large` to run: an operation costs a few times less
/// than an environment step.
pub const MAX_DP_WORK: u64 = 5_000_000_000;
/// Planning updates (a planning learner's `planning_steps` per real step, at most) above
/// which a suite needs `--allow-large` to run.
pub const MAX_PLANNING_UPDATES: u64 = 20_000_000_000;

/// The largest suite file read (bytes).
pub const MAX_FILE_BYTES: u64 = 16 << 20;
/// The most configurations a suite may expand to, even with `--allow-large` (counted
/// from the grids before anything is expanded).
pub const HARD_MAX_CONFIGS: u64 = 1_000_000;
/// The most runs, even with `--allow-large` (memory grows with them).
pub const HARD_MAX_RUNS: u64 = 10_000_000;
/// The most repetitions of one configuration, even with `--allow-large` (a
/// configuration's repetitions are aggregated together).
pub const HARD_MAX_REPETITIONS: u32 = 100_000;
/// The most bootstrap resamples of a curve's band (each costs a pass over the
/// repetitions' plotted points).
pub const MAX_BAND_RESAMPLES: u32 = 100_000;
/// The largest file of an external agent that is hashed (its program, a script among its
/// arguments, an entry of `files:`); read in a stream, never whole.
pub const MAX_AGENT_FILE_BYTES: u64 = 256 << 20;
/// The most bytes of files one external agent may have in all.
pub const MAX_AGENT_BYTES: u64 = 1 << 30;
/// The most bootstrap resamples of a summary interval, a ranking or an aggregate (each
/// costs a pass over the repetitions).
pub const MAX_RESAMPLES: u32 = 100_000;
/// The largest model file a suite may read (`tabular_mdp: { from }`), checked before reading.
pub const MAX_MODEL_FILE_BYTES: u64 = 64 << 20;
/// The longest experiment id and suite name (they name files and folders).
pub const MAX_ID_LEN: usize = 100;

/// The largest magnitude of a fractional number in a suite: beyond it sums over a budget
/// overflow or lose all precision.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Collect fractional numbers of magnitude above [`MAX_MAGNITUDE`] (integers are bounded
/// by their types and the step limits).
pub fn extreme_numbers(v: &Value, at: &Path, out: &mut Vec<(Path, String)>) {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(0.0);
            if x.abs() > MAX_MAGNITUDE {
                out.push((
                    at.clone(),
                    format!(
                        "expected a number of magnitude at most {MAX_MAGNITUDE:e}, found {x:e}"
                    ),
                ));
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                extreme_numbers(x, &at.index(i), out);
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                extreme_numbers(x, &at.key(k), out);
            }
        }
        _ => {}
    }
}

/// The number of configurations the grids of experiment `e` expand to, computed from the
/// list lengths without expanding anything (saturating).
fn grid_size(e: &Value) -> u64 {
    let product = |m: &Map<String, Value>| {
        m.values().fold(1u64, |acc, v| {
            acc.saturating_mul(v.as_array().map_or(1, |a| a.len().max(1) as u64))
        })
    };
    match e.get("grid") {
        Some(Value::Object(m)) => product(m),
        Some(Value::Array(list)) => list
            .iter()
            .filter_map(Value::as_object)
            .fold(0u64, |acc, m| acc.saturating_add(product(m))),
        _ => 1,
    }
}

/// The grids' sizes against the limits, from the document `doc` (not yet expanded).
pub fn check_grid_sizes(
    doc: &Value,
    allow_large: bool,
    diag: &dyn Fn(&Path, String) -> Diagnostic,
) -> Result<()> {
    let at = |s: &str| Path::root().key(s);
    let mut total_configs = 0u64;
    for (i, e) in doc
        .get("experiments")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .enumerate()
    {
        let n = grid_size(e);
        total_configs = total_configs.saturating_add(n);
        let limit = if allow_large {
            HARD_MAX_CONFIGS
        } else {
            MAX_RUNS
        };
        if n > limit {
            return Err(Error::Invalid(vec![diag(
                &at("experiments").index(i).key("grid"),
                format!(
                    "the grid expands to {n} configurations, more than {limit}{}",
                    if allow_large {
                        " (the limit even with --allow-large)"
                    } else {
                        "; pass --allow-large to confirm a large suite"
                    }
                ),
            )]));
        }
    }
    if total_configs > HARD_MAX_CONFIGS {
        return Err(Error::Invalid(vec![diag(
            &at("experiments"),
            format!(
                "the grids expand to {total_configs} configurations in all, more than {HARD_MAX_CONFIGS} (the limit even with --allow-large)"
            ),
        )]));
    }
    Ok(())
}

/// The expanded plan's runs, repetitions and steps against the limits.
pub fn check_plan_size(
    plan: &Plan,
    file: &str,
    allow_large: bool,
    diag: &dyn Fn(&Path, String) -> Diagnostic,
) -> Result<()> {
    let at = |s: &str| Path::root().key(s);
    let (runs, steps) = plan.size();
    let steps = steps.saturating_add(plan.episode_step_bound());
    for (i, e) in plan.experiments.iter().enumerate() {
        if let Some(c) = e
            .configs
            .iter()
            .find(|c| c.repetitions > HARD_MAX_REPETITIONS)
        {
            return Err(Error::Invalid(vec![diag(
                &at("experiments").index(i),
                format!(
                    "`{}` has {} repetitions, more than {HARD_MAX_REPETITIONS} (the limit even with --allow-large)",
                    c.label, c.repetitions
                ),
            )]));
        }
    }
    let dp = plan.dp_work();
    if !allow_large && dp > MAX_DP_WORK {
        // Located at the configuration with the most work.
        let (i, c, (t, per_sweep, sweeps, w)) = plan
            .experiments
            .iter()
            .enumerate()
            .flat_map(|(i, e)| e.configs.iter().map(move |c| (i, c, dp_work(c))))
            .max_by_key(|x| x.2.3)
            .expect("work above the limit has a configuration");
        return Err(Error::Invalid(vec![diag(
            &at("experiments")
                .index(i)
                .key("algorithm")
                .key("max_sweeps"),
            format!(
                "Q-value iteration of `{}` may take {w} operations (max_sweeps {sweeps} x {per_sweep} per sweep: {t} transitions of environment `{}`, each reading its next state's actions), {dp} in all the suite's; the limit on dynamic programming work is {MAX_DP_WORK} operations: lower `max_sweeps`, or pass --allow-large to confirm",
                c.label, c.environment_name
            ),
        )]));
    }
    let planning = plan.planning_updates();
    if !allow_large && planning > MAX_PLANNING_UPDATES {
        let (i, c, w) = plan
            .experiments
            .iter()
            .enumerate()
            .flat_map(|(i, e)| e.configs.iter().map(move |c| (i, c, planning_bound(c))))
            .max_by_key(|x| x.2)
            .expect("planning above the limit has a configuration");
        return Err(Error::Invalid(vec![diag(
            &at("experiments")
                .index(i)
                .key("algorithm")
                .key("planning_steps"),
            format!(
                "`{}` may make {w} planning updates ({} per real step), {planning} in all the suite's; the limit is {MAX_PLANNING_UPDATES}: lower `planning_steps` or the budget, or pass --allow-large to confirm",
                c.label,
                c.algorithm.planning_steps()
            ),
        )]));
    }
    if runs > HARD_MAX_RUNS {
        return Err(Error::Invalid(vec![Diagnostic {
            file: file.into(),
            line: None,
            path: "experiments".into(),
            message: format!(
                "the suite expands to {runs} runs, more than {HARD_MAX_RUNS} (the limit even with --allow-large)"
            ),
        }]));
    }
    if !allow_large && (runs > MAX_RUNS || steps > MAX_STEPS) {
        return Err(Error::Invalid(vec![Diagnostic {
            file: file.into(),
            line: None,
            path: "experiments".into(),
            message: format!(
                "the suite expands to {runs} runs and {steps} environment steps (limits: {MAX_RUNS} runs, {MAX_STEPS} steps); pass --allow-large to confirm"
            ),
        }]));
    }
    Ok(())
}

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
