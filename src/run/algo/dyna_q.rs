//! Tabular Dyna-Q, Sutton & Barto (2018) §8.2 (the box "Tabular Dyna-Q"): after every
//! real step, the Q-learning update (§6.5)
//!
//! `Q(S,A) <- Q(S,A) + alpha * ( R + gamma * max_a Q(S',a) - Q(S,A) )` (target `R` at a
//! terminal `S'`),
//!
//! then `Model(S,A) <- R, S'` (the last outcome observed: in a stochastic environment the
//! model keeps the latest sample, as the book's tabular model does), then `planning_steps`
//! (the book's `n`) simulated updates, each of a previously observed pair drawn uniformly,
//! `S, A <- observed[below(len)]`, updated by the same rule on `R, S' <- Model(S,A)`.
//!
//! Random numbers per real step, in order: the policy's, the environment's, then one
//! `below(pairs observed)` per planning update. With `planning_steps: 0` the stream and
//! every update are Q-learning's. Planning updates are not environment steps: the budget
//! counts real steps, and the outcome carries the planning count
//! ([`crate::run::outcome::PlanningRecord`]). A `sample_average` step size counts
//! planning updates as visits. The same loop with the exploration bonus is
//! [`super::dyna_q_plus`].

use crate::run::algo::planning::{LearnedModel, OptimalTracker, max_q};
use crate::run::algo::step_size::{LearningRate, StepSize};
use crate::run::algo::{Budget, row_of};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, PlanningRecord, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of dyna_q.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DynaQParams {
    /// Step size alpha: a number in (0, 1], `sample_average` (1 / N(s, a), planning
    /// updates counted), or a schedule `{ initial, power }`.
    #[serde(default)]
    pub learning_rate: LearningRate,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// Planning updates from the learned model after every real step (the book's `n`).
    #[serde(default)]
    pub planning_steps: u32,
    /// The greedy path from the start counts as optimal (for the updates-until-optimal
    /// metric) when at most this factor times the shortest path's length (at least 1).
    #[serde(default = "default_tolerance")]
    pub optimal_tolerance: f64,
}

pub(crate) fn default_tolerance() -> f64 {
    1.0
}

impl DynaQParams {
    /// Semantic problems: `(path relative to the spec, message)`.
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        self.learning_rate.problems(out);
        if !(0.0..=1.0).contains(&self.gamma) {
            out.push((
                "gamma".into(),
                format!("must be in [0, 1], found {}", self.gamma),
            ));
        }
        super::planning::tolerance_problems(self.optimal_tolerance, out);
    }
}

/// One repetition of Dyna-Q.
pub fn run<E: Environment, P: Policy>(
    p: &DynaQParams,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    run_dyna(p, None, env, policy, budget, rec, rng)
}

/// The Dyna loop; `kappa` is Dyna-Q+'s bonus weight (untried actions modelled too).
pub(crate) fn run_dyna<E: Environment, P: Policy>(
    p: &DynaQParams,
    kappa: Option<f64>,
    env: &E,
    mut policy: P,
    budget: &Budget,
    mut rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (gamma, na, n) = (p.gamma, env.n_actions(), p.planning_steps);
    let mut q = vec![0.0; env.n_states() * na];
    let mut step = StepSize::new(&p.learning_rate, q.len());
    let mut model = LearnedModel::new(env.n_states(), na);
    let mut tracker = OptimalTracker::new(env, p.optimal_tolerance);
    let mut planned = 0u64;
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    while !budget.spent(rec.timesteps(), episodes) {
        let t = rec.timesteps();
        let a = policy.select(s, row_of(&q, env, s, na), rng);
        let st = env.step_at(s, a, t, rng);
        rec.step(s, a, st.reward);
        let target = if st.terminal {
            st.reward
        } else {
            st.reward + gamma * max_q(&q, env, st.next, na)
        };
        let i = s * na + a;
        q[i] += step.next(i) * (target - q[i]);
        tracker.touched(s);
        let now = t + 1;
        if kappa.is_some() {
            model.visit_state(s, env.actions(s), na);
        }
        model.record(i, st.next, st.reward, st.terminal, now);
        for _ in 0..n {
            let j = model.observed[rng.below(model.observed.len())] as usize;
            let target = model.target(j, &q, env, gamma, kappa, now);
            q[j] += step.next(j) * (target - q[j]);
            tracker.touched(j / na);
        }
        planned += n as u64;
        if tracker.pending() {
            tracker.check(&q, now + planned);
        }
        len += 1;
        if st.terminal || len >= max_len {
            rec.end_episode(st.terminal);
            (episodes, len) = (episodes + 1, 0);
            s = env.reset(rng);
        } else {
            s = st.next;
        }
    }
    rec.set_planning(PlanningRecord {
        updates: planned,
        updates_to_optimal: tracker.reached,
    });
    rec.finish(q)
}
