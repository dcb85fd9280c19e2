//! Prediction: estimating the state values `v_pi` of a fixed policy (Sutton & Barto
//! 2018, §6.1, ch. 7 and 12), and scoring the estimates against the true values.
//!
//! The true values solve the Bellman equation of the policy, a linear system over the
//! non-terminal states (§4.1, eq. 4.4): `(I - gamma P_pi) v = r_pi`, with
//! `P_pi[s][s'] = sum_a pi(a|s) p(s'|s,a)` and `r_pi[s] = sum_a pi(a|s) sum_s' p(s'|s,a)
//! r(s,a,s')`; terminal states have value 0. It is solved exactly by Gaussian elimination
//! with partial pivoting (environments of at most [`MAX_PREDICTION_STATES`] non-terminal
//! states); a singular system (with `gamma = 1`, a policy that does not reach a terminal
//! state from some state) has no values and is refused before anything runs.
//!
//! The score after every episode is the **RMS error** over the non-terminal states,
//! unweighted, as in the book's random-walk figures:
//! `sqrt( (1/m) sum_{s non-terminal} (V(s) - v_pi(s))^2 )`.
//!
//! Every prediction learner collects an episode with the fixed policy and then applies
//! its updates in time order. The policy ignores the values, so the episode is the same
//! as if the updates had been made online, step by step, and each update reads the
//! values the online algorithm would read: the results are those of the online
//! algorithms. Terminal states keep the value 0, so a target `r + gamma V(s')` needs no
//! special case at the end of an episode; after a truncation `s'` is not terminal and the
//! target bootstraps.

use crate::run::algo::{Budget, Episode};
use crate::run::env::{EnvSpec, EnvVisitor, Environment};
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::{Policy, PolicySpec, PolicyVisitor};
use crate::run::rng::RunRng;

/// The most non-terminal states a prediction experiment's environment may have (the
/// true values are a dense linear solve, per repetition).
pub const MAX_PREDICTION_STATES: usize = 500;

/// The true values of a fixed policy and the states the RMS error is taken over.
#[derive(Clone, Debug)]
pub struct Truth {
    /// `v_pi(s)` for every state (0 for terminal states).
    pub values: Vec<f64>,
    /// The non-terminal states, in index order.
    pub states: Vec<usize>,
}

impl Truth {
    /// The RMS error of `v` over the non-terminal states, unweighted.
    #[inline]
    pub fn rms(&self, v: &[f64]) -> f64 {
        if self.states.is_empty() {
            return 0.0;
        }
        let mut sum = 0.0;
        for &s in &self.states {
            let d = v[s] - self.values[s];
            sum += d * d;
        }
        (sum / self.states.len() as f64).sqrt()
    }
}

/// The true values of `policy` on `env` with discount `gamma`, or why there are none.
pub fn true_values<E: Environment, P: Policy>(
    env: &E,
    policy: &P,
    gamma: f64,
) -> Result<Truth, String> {
    let n = env.n_states();
    let states: Vec<usize> = (0..n).filter(|&s| !env.is_terminal(s)).collect();
    let m = states.len();
    if m > MAX_PREDICTION_STATES {
        return Err(format!(
            "the true values are solved exactly for at most {MAX_PREDICTION_STATES} non-terminal states; this environment has {m}"
        ));
    }
    let model = env.model();
    let mut index = vec![usize::MAX; n];
    for (i, &s) in states.iter().enumerate() {
        index[s] = i;
    }
    // Row i: (I - gamma P_pi) and r_pi in the last column.
    let w = m + 1;
    let mut a = vec![0.0; m * w];
    let zeros = vec![0.0; env.n_actions()];
    let mut pi = vec![0.0; env.n_actions()];
    for (i, &s) in states.iter().enumerate() {
        let k = env.actions(s);
        policy.probabilities(s, &zeros[..k], &mut pi[..k]);
        a[i * w + i] += 1.0;
        for (act, &p) in pi[..k].iter().enumerate() {
            if p == 0.0 {
                continue;
            }
            for t in model.outcomes(s, act) {
                a[i * w + m] += p * t.prob * t.reward;
                if let Some(&j) = index.get(t.next).filter(|&&j| j != usize::MAX) {
                    a[i * w + j] -= gamma * p * t.prob;
                }
            }
        }
    }
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&x, &y| a[x * w + col].abs().total_cmp(&a[y * w + col].abs()))
            .unwrap_or(col);
        if a[piv * w + col].abs() < 1e-12 {
            return Err(format!(
                "the policy's values are undefined with gamma = {gamma}: from some state (near state {}) it never reaches a terminal state",
                states[col]
            ));
        }
        if piv != col {
            for c in 0..w {
                a.swap(piv * w + c, col * w + c);
            }
        }
        let d = a[col * w + col];
        for r in 0..m {
            if r == col {
                continue;
            }
            let f = a[r * w + col] / d;
            if f != 0.0 {
                for c in col..w {
                    a[r * w + c] -= f * a[col * w + c];
                }
            }
        }
    }
    let mut values = vec![0.0; n];
    for (i, &s) in states.iter().enumerate() {
        values[s] = a[i * w + m] / a[i * w + i];
        if !values[s].is_finite() {
            return Err(format!("the true value of state {s} is not finite"));
        }
    }
    Ok(Truth { values, states })
}

/// The problems of evaluating `policy` (none: the uniformly random policy) on `env`:
/// `(setting, path relative to it, message)`, the setting being `policy` or `environment`.
pub fn problems(
    env: &EnvSpec,
    policy: Option<&PolicySpec>,
    gamma: f64,
) -> Vec<(String, String, String)> {
    if let Some(p) = policy
        && !p.is_fixed()
    {
        let kind = serde_json::to_value(p)
            .ok()
            .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(String::from))
            .unwrap_or_default();
        return vec![(
            "policy".into(),
            "kind".into(),
            format!(
                "a prediction learner evaluates a fixed policy: expected `random` or `fixed` (or no policy: uniformly random), found `{kind}`"
            ),
        )];
    }
    struct Check<'a>(Option<&'a PolicySpec>, f64);
    impl EnvVisitor for Check<'_> {
        type Output = Vec<(String, String, String)>;
        fn visit<E: Environment>(self, env: &E) -> Self::Output {
            if let Some(PolicySpec::Fixed(f)) = self.0 {
                let fit = f.fit_problems(env.n_states(), |s| env.actions(s));
                if !fit.is_empty() {
                    return fit
                        .into_iter()
                        .map(|(p, m)| ("policy".into(), p, m))
                        .collect();
                }
            }
            struct Solve<'a, E>(&'a E, f64);
            impl<E: Environment> PolicyVisitor for Solve<'_, E> {
                type Output = Option<String>;
                fn visit<P: Policy>(self, policy: P) -> Option<String> {
                    true_values(self.0, &policy, self.1).err()
                }
            }
            let random = PolicySpec::Random(crate::run::policy::random::RandomParams {});
            let spec = self.0.unwrap_or(&random);
            match spec.visit(env.n_states(), env.n_actions(), Solve(env, self.1)) {
                Some(m) => vec![("environment".into(), String::new(), m)],
                None => Vec::new(),
            }
        }
    }
    env.visit(Check(policy, gamma))
}

/// Problems of a prediction learner's common parameters.
pub(crate) fn common_problems(
    alpha: f64,
    gamma: f64,
    initial: f64,
    out: &mut Vec<(String, String)>,
) {
    if !(alpha > 0.0 && alpha <= 1.0) {
        out.push(("alpha".into(), format!("must be in (0, 1], found {alpha}")));
    }
    super::discount(gamma, out);
    if !initial.is_finite() {
        out.push((
            "initial_value".into(),
            format!("must be finite, found {initial}"),
        ));
    }
}

/// Problems of a trace-decay parameter lambda.
pub(crate) fn lambda_problems(lambda: f64, out: &mut Vec<(String, String)>) {
    if !(0.0..=1.0).contains(&lambda) {
        out.push((
            "lambda".into(),
            format!("must be in [0, 1], found {lambda}"),
        ));
    }
}

/// The episode loop every prediction learner shares: `V` starts at `initial` in every
/// non-terminal state (0 in terminal ones); each episode is collected with the fixed
/// `policy`, handed to `learn` with `V`, and the RMS error after it recorded.
/// `learn` allocates nothing (its buffers are its own, made once per repetition).
#[allow(clippy::too_many_arguments)]
pub(crate) fn run<E: Environment, P: Policy>(
    env: &E,
    mut policy: P,
    budget: &Budget,
    mut rec: Recorder,
    rng: &mut RunRng,
    gamma: f64,
    initial: f64,
    mut learn: impl FnMut(&Episode, &mut [f64]),
) -> LearningOutcome {
    // Checked before anything runs (`problems`); a failure here scores against zeros.
    let truth = true_values(env, &policy, gamma).unwrap_or_else(|_| Truth {
        values: vec![0.0; env.n_states()],
        states: Vec::new(),
    });
    let mut v: Vec<f64> = (0..env.n_states())
        .map(|s| if env.is_terminal(s) { 0.0 } else { initial })
        .collect();
    let zeros = vec![0.0; env.n_states() * env.n_actions()];
    let mut ep = Episode::default();
    let mut episodes = 0u64;
    while !budget.spent(rec.timesteps(), episodes) {
        ep.collect(env, &mut policy, &zeros, budget, episodes, &mut rec, rng);
        episodes += 1;
        if ep.rewards.is_empty() {
            break; // a zero-length cap: nothing can ever be collected
        }
        learn(&ep, &mut v);
        // `collect` closed the episode; its error is recorded now the values are updated.
        rec.push_rms(truth.rms(&v));
    }
    let now = truth.rms(&v);
    rec.finish_prediction(v, now)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::random_walk::{RandomWalk, RandomWalkParams};
    use crate::run::policy::random::Random;

    #[test]
    fn the_walks_true_values_are_the_gamblers_ruin() {
        let w = RandomWalk::new(&RandomWalkParams::default());
        let t = true_values(&w, &Random, 1.0).unwrap();
        assert_eq!(t.states, vec![1, 2, 3, 4, 5]);
        for i in 1..=5 {
            assert!(
                (t.values[i] - i as f64 / 6.0).abs() < 1e-12,
                "{:?}",
                t.values
            );
        }
        let w = RandomWalk::new(&RandomWalkParams {
            states: 19,
            left_reward: -1.0,
            ..Default::default()
        });
        let t = true_values(&w, &Random, 1.0).unwrap();
        for i in 1..=19 {
            assert!((t.values[i] - (i as f64 - 10.0) / 10.0).abs() < 1e-12);
        }
        assert!(
            (t.rms(&[0.0; 21]) - (t.values.iter().map(|v| v * v).sum::<f64>() / 19.0).sqrt()).abs()
                < 1e-15
        );
    }
}
