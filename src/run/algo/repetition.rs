//! One repetition from the specs: the dispatch of a built-in learner to the concrete
//! environment and policy types (monomorphised, so the step loop is), the same for an
//! agent that chooses its own actions, and the check of a configuration's indicators on
//! its environment.

use crate::run::agent::{self, Agent};
use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::{EnvSpec, EnvVisitor, Environment};
use crate::run::indicator::{self, IndicatorSpec};
use crate::run::outcome::{LearningOutcome, Outcome, Recorder};
use crate::run::policy::{Policy, PolicySpec, PolicyVisitor};
use crate::run::rng::RunRng;

/// Run one repetition of an agent that chooses its own actions on `env` (dispatching
/// to the concrete environment type), recording `indicators` (checked by
/// [`indicator_problems`]; the discount of an optimal-action mask is `gamma`, else 1).
pub fn run_agent<A: Agent>(
    env: &EnvSpec,
    agent: &mut A,
    budget: &Budget,
    gamma: Option<f64>,
    indicators: &[IndicatorSpec],
    repetition: u32,
    rng: &mut RunRng,
) -> Outcome {
    struct V<'a, A> {
        agent: &'a mut A,
        budget: &'a Budget,
        gamma: Option<f64>,
        indicators: &'a [IndicatorSpec],
        repetition: u32,
        rng: &'a mut RunRng,
    }
    impl<A: Agent> EnvVisitor for V<'_, A> {
        type Output = Outcome;
        fn visit<E: Environment>(self, env: &E) -> Outcome {
            let rec = if self.indicators.is_empty() {
                Recorder::new()
            } else {
                // checked beforehand by `indicator_problems`; a failure here records none
                let compiled = indicator::compile(self.indicators, env, self.gamma.unwrap_or(1.0))
                    .unwrap_or_default();
                Recorder::with_indicators(compiled, env.n_actions())
            }
            .sized_for(self.budget);
            match agent::run(
                env,
                self.agent,
                self.budget,
                self.gamma,
                self.repetition,
                rec,
                self.rng,
            ) {
                Ok(l) => Outcome::Learning(l),
                Err(f) => Outcome::Failed(f),
            }
        }
    }
    env.visit(V {
        agent,
        budget,
        gamma,
        indicators,
        repetition,
        rng,
    })
}

/// A learning repetition of `algo` with `policy`, dispatched to the concrete environment
/// type (then to the concrete policy type by [`LearnPolicy`]).
pub(super) struct LearnEnv<'a> {
    pub algo: &'a AlgorithmSpec,
    pub policy: &'a PolicySpec,
    pub budget: &'a Budget,
    pub indicators: &'a [IndicatorSpec],
    pub rng: &'a mut RunRng,
}

impl EnvVisitor for LearnEnv<'_> {
    type Output = Outcome;
    fn visit<E: Environment>(self, env: &E) -> Outcome {
        // checked beforehand by `indicator_problems`; a failure here records none
        let compiled =
            indicator::compile(self.indicators, env, self.algo.gamma()).unwrap_or_default();
        let v = LearnPolicy {
            algo: self.algo,
            env,
            budget: self.budget,
            rec: Recorder::with_indicators(compiled, env.n_actions()).sized_for(self.budget),
            rng: self.rng,
        };
        Outcome::Learning(self.policy.visit(env.n_states(), env.n_actions(), v))
    }
}

struct LearnPolicy<'a, E> {
    algo: &'a AlgorithmSpec,
    env: &'a E,
    budget: &'a Budget,
    rec: Recorder,
    rng: &'a mut RunRng,
}

impl<E: Environment> PolicyVisitor for LearnPolicy<'_, E> {
    type Output = LearningOutcome;
    fn visit<P: Policy>(self, policy: P) -> LearningOutcome {
        self.algo
            .learn_recorded(self.env, policy, self.budget, self.rec, self.rng)
    }
}

/// The first problem of a configuration's indicators on its environment, if any:
/// `(index of the indicator, its field, message)`.
pub fn indicator_problems(
    env: &EnvSpec,
    algo: &AlgorithmSpec,
    indicators: &[IndicatorSpec],
) -> Vec<(usize, String, String)> {
    struct Check<'a>(&'a [IndicatorSpec], f64);
    impl EnvVisitor for Check<'_> {
        type Output = Vec<(usize, String, String)>;
        fn visit<E: Environment>(self, env: &E) -> Self::Output {
            match indicator::compile(self.0, env, self.1) {
                Ok(_) => Vec::new(),
                Err(e) => vec![e],
            }
        }
    }
    if indicators.is_empty() {
        return Vec::new();
    }
    env.visit(Check(indicators, algo.gamma()))
}
