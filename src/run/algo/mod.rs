//! The algorithms and their registry.
//!
//! Each algorithm lives in one file, readable on one screen, with its parameter struct
//! and a function whose update rule matches its equation (cited in each file: Sutton & Barto, 2018). Learners
//! are generic over the environment and the policy, so the step loop is monomorphised.
//!
//! Adding an algorithm: one file, and one variant in [`AlgorithmSpec`] (plus its arm in
//! [`AlgorithmSpec::run`] and [`AlgorithmSpec::problems`]).
//!
//! Conventions shared by every learner: all tables start at 0; the environment is reset to
//! the start on termination and learning continues until the [`Budget`] is spent; an
//! episode reaching `max_episode_length` steps is truncated (reset, no terminal
//! treatment: the last update still bootstraps); every reward goes to
//! [`Recorder::step`], every episode end to [`Recorder::end_episode`].
//!
//! Beside the registry: the [`Budget`] (`budget.rs`), and what the learners share
//! (`shared.rs`: default parameter values, the problems of a step size and a discount, a
//! state's row of a Q-table).

mod budget;
mod episode;
mod repetition;
mod shared;

pub mod double_q;
pub mod dyna_q;
pub mod dyna_q_plus;
pub mod expected_sarsa;
pub mod external;
pub mod greedy_eval;
pub mod lambda_return;
pub mod mc_prediction;
pub mod monte_carlo;
pub mod n_step;
pub mod n_step_td;
pub mod planning;
pub mod prediction;
pub mod prioritized_sweeping;
pub mod q_lambda;
pub mod q_learning;
pub mod sarsa;
pub mod sarsa_lambda;
pub mod step_size;
pub mod td0;
pub mod td_lambda;
pub mod true_online_td_lambda;
pub mod value_iteration;

use crate::run::agent::AgentFailure;
use crate::run::env::{EnvSpec, EnvVisitor, Environment};
use crate::run::indicator::IndicatorSpec;
use crate::run::outcome::{LearningOutcome, Outcome, Recorder};
use crate::run::policy::{Policy, PolicySpec};
use crate::run::rng::RunRng;
pub use budget::Budget;
pub(crate) use episode::Episode;
use repetition::LearnEnv;
pub use repetition::{indicator_problems, run_agent};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
pub use shared::defaults;
pub(crate) use shared::row_of;
use shared::{discount, rate_and_discount};

/// The registry of algorithms: `kind` selects one, the rest are its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AlgorithmSpec {
    /// Q-value iteration (dynamic programming on the exact model).
    QValueIteration(value_iteration::ValueIterationParams),
    /// Q-learning (off-policy TD).
    QLearning(q_learning::QLearningParams),
    /// SARSA (on-policy TD).
    Sarsa(sarsa::SarsaParams),
    /// Expected SARSA: the target averages the next Q-values under the behaviour policy.
    ExpectedSarsa(expected_sarsa::ExpectedSarsaParams),
    /// Double Q-learning: two tables, each updated towards the other's value of its argmax.
    DoubleQLearning(double_q::DoubleQLearningParams),
    /// n-step Q-learning with episode-wise updates.
    NStepQLearning(n_step::NStepParams),
    /// Monte Carlo control (n-step with the bootstrap removed).
    MonteCarlo(monte_carlo::MonteCarloParams),
    /// Sarsa(lambda): SARSA with eligibility traces (accumulating, replacing or dutch).
    SarsaLambda(sarsa_lambda::SarsaLambdaParams),
    /// Watkins's Q(lambda): Q-learning with traces cut after an exploratory action.
    QLambda(q_lambda::QLambdaParams),
    /// Dyna-Q: Q-learning plus `planning_steps` updates per step from a learned model.
    DynaQ(dyna_q::DynaQParams),
    /// Dyna-Q+: Dyna-Q with the exploration bonus `kappa * sqrt(tau)` in planning.
    DynaQPlus(dyna_q_plus::DynaQPlusParams),
    /// Prioritized sweeping: planning updates from a queue of pairs ordered by the size of
    /// their update, with predecessors.
    PrioritizedSweeping(prioritized_sweeping::PrioritizedSweepingParams),
    /// Prediction: TD(0) estimates of a fixed policy's state values (optionally batch).
    Td0(td0::Td0Params),
    /// Prediction: constant-alpha Monte Carlo, every-visit or first-visit (optionally batch).
    McPrediction(mc_prediction::McPredictionParams),
    /// Prediction: n-step TD.
    NStepTd(n_step_td::NStepTdParams),
    /// Prediction: TD(lambda) with accumulating or replacing traces.
    TdLambda(td_lambda::TdLambdaParams),
    /// Prediction: true online TD(lambda) (dutch traces).
    TrueOnlineTdLambda(true_online_td_lambda::TrueOnlineTdLambdaParams),
    /// Prediction: the offline lambda-return algorithm.
    OfflineLambdaReturn(lambda_return::LambdaReturnParams),
    /// A program of yours speaking the agent protocol (docs/src/agent-protocol.md); it chooses
    /// its own actions, so it takes no `policy`.
    External(external::ExternalParams),
}

impl AlgorithmSpec {
    /// Whether this algorithm learns from interaction with a behaviour policy (all but DP).
    pub fn needs_policy(&self) -> bool {
        !matches!(
            self,
            AlgorithmSpec::QValueIteration(_) | AlgorithmSpec::External(_)
        )
    }

    /// Whether this algorithm learns from interaction under a budget (all but DP).
    pub fn learns(&self) -> bool {
        !matches!(self, AlgorithmSpec::QValueIteration(_))
    }

    /// Whether this algorithm is a prediction learner: it estimates the state values of a
    /// fixed policy and is scored by its RMS error against the true values.
    pub fn predicts(&self) -> bool {
        matches!(
            self,
            AlgorithmSpec::Td0(_)
                | AlgorithmSpec::McPrediction(_)
                | AlgorithmSpec::NStepTd(_)
                | AlgorithmSpec::TdLambda(_)
                | AlgorithmSpec::TrueOnlineTdLambda(_)
                | AlgorithmSpec::OfflineLambdaReturn(_)
        )
    }

    /// The planning updates per real step of a planning learner (0 for the others).
    pub fn planning_steps(&self) -> u64 {
        match self {
            AlgorithmSpec::DynaQ(p) => p.planning_steps as u64,
            AlgorithmSpec::DynaQPlus(p) => p.planning_steps as u64,
            AlgorithmSpec::PrioritizedSweeping(p) => p.planning_steps as u64,
            _ => 0,
        }
    }

    /// The parameters of an external agent, if this is one.
    pub fn external(&self) -> Option<&external::ExternalParams> {
        match self {
            AlgorithmSpec::External(p) => Some(p),
            _ => None,
        }
    }

    /// Semantic problems of the parameters: `(path relative to the spec, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        match self {
            AlgorithmSpec::QValueIteration(p) => p.problems(&mut out),
            AlgorithmSpec::QLearning(p) => rate_and_discount(&p.learning_rate, p.gamma, &mut out),
            AlgorithmSpec::Sarsa(p) => rate_and_discount(&p.learning_rate, p.gamma, &mut out),
            AlgorithmSpec::ExpectedSarsa(p) => {
                rate_and_discount(&p.learning_rate, p.gamma, &mut out)
            }
            AlgorithmSpec::DoubleQLearning(p) => {
                rate_and_discount(&p.learning_rate, p.gamma, &mut out)
            }
            AlgorithmSpec::NStepQLearning(p) => {
                rate_and_discount(&p.learning_rate, p.gamma, &mut out);
                if p.n == 0 {
                    out.push(("n".into(), "must be at least 1, found 0".into()));
                }
            }
            AlgorithmSpec::MonteCarlo(p) => rate_and_discount(&p.learning_rate, p.gamma, &mut out),
            AlgorithmSpec::External(p) => p.problems(&mut out),
            AlgorithmSpec::SarsaLambda(p) => p.problems(&mut out),
            AlgorithmSpec::QLambda(p) => p.problems(&mut out),
            AlgorithmSpec::DynaQ(p) => p.problems(&mut out),
            AlgorithmSpec::DynaQPlus(p) => p.problems(&mut out),
            AlgorithmSpec::PrioritizedSweeping(p) => p.problems(&mut out),
            AlgorithmSpec::Td0(p) => p.problems(&mut out),
            AlgorithmSpec::McPrediction(p) => p.problems(&mut out),
            AlgorithmSpec::NStepTd(p) => p.problems(&mut out),
            AlgorithmSpec::TdLambda(p) => p.problems(&mut out),
            AlgorithmSpec::TrueOnlineTdLambda(p) => p.problems(&mut out),
            AlgorithmSpec::OfflineLambdaReturn(p) => p.problems(&mut out),
        }
        out
    }

    /// The discount gamma (an external agent's, or 1 when the suite gives it none).
    pub fn gamma(&self) -> f64 {
        match self {
            AlgorithmSpec::QValueIteration(p) => p.gamma,
            AlgorithmSpec::QLearning(p) => p.gamma,
            AlgorithmSpec::Sarsa(p) => p.gamma,
            AlgorithmSpec::ExpectedSarsa(p) => p.gamma,
            AlgorithmSpec::DoubleQLearning(p) => p.gamma,
            AlgorithmSpec::NStepQLearning(p) => p.gamma,
            AlgorithmSpec::MonteCarlo(p) => p.gamma,
            AlgorithmSpec::External(p) => p.gamma.unwrap_or(1.0),
            AlgorithmSpec::SarsaLambda(p) => p.gamma,
            AlgorithmSpec::QLambda(p) => p.gamma,
            AlgorithmSpec::DynaQ(p) => p.gamma,
            AlgorithmSpec::DynaQPlus(p) => p.gamma,
            AlgorithmSpec::PrioritizedSweeping(p) => p.gamma,
            AlgorithmSpec::Td0(p) => p.gamma,
            AlgorithmSpec::McPrediction(p) => p.gamma,
            AlgorithmSpec::NStepTd(p) => p.gamma,
            AlgorithmSpec::TdLambda(p) => p.gamma,
            AlgorithmSpec::TrueOnlineTdLambda(p) => p.gamma,
            AlgorithmSpec::OfflineLambdaReturn(p) => p.gamma,
        }
    }

    /// Run one repetition. `policy` is `Some` when [`Self::needs_policy`] (a prediction
    /// learner without one evaluates the uniformly random policy).
    /// All specs must be free of problems. An external agent runs through
    /// [`crate::run::agent::run`] instead (its process lives in `exec::agent`); here it
    /// yields a failed outcome saying so.
    pub fn run(
        &self,
        env: &EnvSpec,
        policy: Option<&PolicySpec>,
        budget: &Budget,
        rng: &mut RunRng,
    ) -> Outcome {
        self.run_with_indicators(env, policy, budget, &[], rng)
    }

    /// As [`Self::run`], recording `indicators` (checked by [`indicator_problems`]) in a
    /// learning repetition.
    pub fn run_with_indicators(
        &self,
        env: &EnvSpec,
        policy: Option<&PolicySpec>,
        budget: &Budget,
        indicators: &[IndicatorSpec],
        rng: &mut RunRng,
    ) -> Outcome {
        match self {
            AlgorithmSpec::QValueIteration(p) => {
                struct Dp<'a>(&'a value_iteration::ValueIterationParams, &'a mut RunRng);
                impl EnvVisitor for Dp<'_> {
                    type Output = Outcome;
                    fn visit<E: Environment>(self, env: &E) -> Outcome {
                        Outcome::Dp(value_iteration::run(self.0, env, self.1))
                    }
                }
                env.visit(Dp(p, rng))
            }
            AlgorithmSpec::External(_) => Outcome::Failed(AgentFailure {
                repetition: 0,
                step: 0,
                phase: "init".into(),
                message: "an external agent needs an agent process (internal error)".into(),
                line: None,
                stderr: String::new(),
            }),
            _ => {
                // A prediction learner without a policy evaluates the uniformly random one.
                let random = PolicySpec::Random(crate::run::policy::random::RandomParams {});
                let policy = match policy {
                    None if self.predicts() => &random,
                    p => p.expect("a learning algorithm needs a behaviour policy"),
                };
                env.visit(LearnEnv {
                    algo: self,
                    policy,
                    budget,
                    indicators,
                    rng,
                })
            }
        }
    }

    /// Run one learning repetition on a concrete environment and policy (monomorphised).
    /// Panics for Q-value iteration (use [`value_iteration::run`]) and for a budget with
    /// neither timesteps nor episodes (it would never end).
    pub fn learn<E: Environment, P: Policy>(
        &self,
        env: &E,
        policy: P,
        budget: &Budget,
        rng: &mut RunRng,
    ) -> LearningOutcome {
        let rec = Recorder::new().sized_for(budget);
        self.learn_recorded(env, policy, budget, rec, rng)
    }

    /// As [`Self::learn`], reporting to `rec` (which may record indicators).
    pub fn learn_recorded<E: Environment, P: Policy>(
        &self,
        env: &E,
        policy: P,
        budget: &Budget,
        rec: Recorder,
        rng: &mut RunRng,
    ) -> LearningOutcome {
        assert!(
            budget.timesteps.is_some() || budget.episodes.is_some(),
            "a learning budget needs timesteps or episodes"
        );
        match self {
            AlgorithmSpec::QValueIteration(_) => {
                panic!("Q-value iteration does not learn from a policy")
            }
            AlgorithmSpec::External(_) => panic!("an external agent has its own policy"),
            AlgorithmSpec::QLearning(p) => q_learning::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::Sarsa(p) => sarsa::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::ExpectedSarsa(p) => {
                expected_sarsa::run(p, env, policy, budget, rec, rng)
            }
            AlgorithmSpec::DoubleQLearning(p) => double_q::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::NStepQLearning(p) => n_step::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::MonteCarlo(p) => monte_carlo::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::SarsaLambda(p) => sarsa_lambda::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::QLambda(p) => q_lambda::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::DynaQ(p) => dyna_q::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::DynaQPlus(p) => dyna_q_plus::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::PrioritizedSweeping(p) => {
                prioritized_sweeping::run(p, env, policy, budget, rec, rng)
            }
            AlgorithmSpec::Td0(p) => td0::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::McPrediction(p) => mc_prediction::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::NStepTd(p) => n_step_td::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::TdLambda(p) => td_lambda::run(p, env, policy, budget, rec, rng),
            AlgorithmSpec::TrueOnlineTdLambda(p) => {
                true_online_td_lambda::run(p, env, policy, budget, rec, rng)
            }
            AlgorithmSpec::OfflineLambdaReturn(p) => {
                lambda_return::run(p, env, policy, budget, rec, rng)
            }
        }
    }
}
