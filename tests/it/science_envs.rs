//! Environments beyond grids: declared tabular MDPs, random (Garnet) MDPs and bandits.
//!
//! * hand-solved MDPs with states of different action counts (closed-form values), by
//!   Q-value iteration and by the learners (constant, sample-average and decaying steps);
//! * the exact model against sampled `step()` outcomes, for every kind;
//! * generated MDPs are fixed by their seed (a snapshot of the transition table) and a
//!   problem family gives each repetition its own problem.

use rlsuite::run::algo::step_size::{LearningRate, RateRule, RateSchedule};
use rlsuite::run::algo::value_iteration::{self, ValueIterationParams};
use rlsuite::run::algo::{AlgorithmSpec, Budget, double_q, q_learning};
use rlsuite::run::env::bandit::{Bandit, BanditParams, BanditRewards};
use rlsuite::run::env::random_mdp::{RandomMdp, RandomMdpParams};
use rlsuite::run::env::tabular_mdp::{TabularMdp, TabularMdpParams};
use rlsuite::run::env::{EnvSpec, Environment};
use rlsuite::run::policy::epsilon_greedy::EpsilonGreedy;
use rlsuite::run::rng::RunRng;
use std::collections::BTreeMap;

/// A has two actions: `go` -> B (reward 0), `quit` -> end (reward 1). B has three:
/// `finish` -> end with reward 10 or 0 (probability 1/2 each, mean 5); `risky` -> end
/// w.p. 1/4 with reward 20, else back to A with 0; `loop` -> A with reward -1.
/// With gamma = 0.9, by hand (V(end) = 0):
///   Q(B, finish) = 5,  Q(A, quit) = 1,  Q(A, go) = 0.9 V(B),
///   Q(B, risky) = 0.25 * 20 + 0.75 * 0.9 V(A) = 5 + 0.675 V(A),
///   Q(B, loop) = -1 + 0.9 V(A).
/// Suppose V(B) = Q(B, risky) and V(A) = Q(A, go): V(A) = 0.9 (5 + 0.675 V(A)), so
/// V(A) = 4.5 / (1 - 0.6075) = 11.464968..., V(B) = 5 + 0.675 V(A) = 12.738853...;
/// consistent (risky 12.74 > loop 9.32 > finish 5; go 11.46 > quit 1), and the
/// optimality equation has one solution for gamma < 1.
const HAND: &str = "
states:
  - name: A
    actions:
      - { name: go, outcomes: [{ next: B }] }
      - { name: quit, outcomes: [{ next: end, reward: 1 }] }
  - name: B
    actions:
      - name: finish
        outcomes: [{ next: end, reward: { discrete: [{ value: 10, probability: 0.5 }, { value: 0, probability: 0.5 }] } }]
      - name: risky
        outcomes: [{ next: end, probability: 0.25, reward: 20 }, { next: A, probability: 0.75 }]
      - { name: loop, outcomes: [{ next: A, reward: -1 }] }
  - { name: end, terminal: true }
start: A
";

fn hand() -> TabularMdp {
    let p: TabularMdpParams = serde_yaml::from_str(HAND).unwrap();
    assert!(p.problems().is_empty(), "{:?}", p.problems());
    TabularMdp::new(&p)
}

fn hand_q() -> [f64; 5] {
    let va = 4.5 / (1.0 - 0.6075);
    let vb = 5.0 + 0.675 * va;
    // (A, go), (A, quit), (B, finish), (B, risky), (B, loop)
    [0.9 * vb, 1.0, 5.0, vb, -1.0 + 0.9 * va]
}

/// The table entries of the hand MDP's real actions (the dense table has 3 columns).
fn real(q: &[f64]) -> [f64; 5] {
    [q[0], q[1], q[3], q[4], q[5]]
}

#[test]
fn declared_mdp_values_by_hand() {
    let env = hand();
    assert_eq!((env.n_states(), env.n_actions()), (3, 3));
    assert_eq!((env.actions(0), env.actions(1), env.actions(2)), (2, 3, 1));
    let p = ValueIterationParams {
        gamma: 0.9,
        threshold: 1e-13,
        ..ValueIterationParams::default()
    };
    let out = value_iteration::run(&p, &env, &mut RunRng::seed_from_u64(1));
    assert!(out.converged);
    let want = hand_q();
    for (got, want) in real(&out.q).iter().zip(want) {
        assert!((got - want).abs() < 1e-10, "{got} vs {want}");
    }
    // the missing action of A stays untouched and is never greedy
    assert_eq!(out.q[2], 0.0);
    assert_eq!(out.q_start.len(), 2);
    assert_eq!(out.greedy[0], vec![0]);
    assert_eq!(out.greedy[1], vec![1]);
    assert!((out.v_start - want[0]).abs() < 1e-10);
    // The greedy policy's undiscounted return from A: each round A -> B -> (end w.p.
    // 1/4 with 20, else A), so the return is 20 and the length 2 / 0.25 = 8 steps.
    assert!((out.expected_return.unwrap() - 20.0).abs() < 1e-9);
    assert!((out.expected_length.unwrap() - 8.0).abs() < 1e-9);
}

fn learn_hand(algo: &AlgorithmSpec, steps: u64, seed: u64) -> Vec<f64> {
    let env = hand();
    // epsilon = 1: every action of every state keeps being tried (off-policy learners)
    let policy = EpsilonGreedy::new(1.0, env.n_actions());
    algo.learn(
        &env,
        policy,
        &Budget::timesteps(steps),
        &mut RunRng::seed_from_u64(seed),
    )
    .q
}

/// Decaying step sizes `N^-0.7` (polynomial rates in Even-Dar & Mansour's sense). The
/// sample average `1 / N` is not used here: with bootstrapping and gamma = 0.9 it is
/// known to converge very slowly (after 400 000 steps Q(A, go) is still about 10.8
/// against 11.46); it is tested on a bandit, where it is exactly the running mean.
#[test]
fn off_policy_learners_find_the_hand_values_with_decaying_step_sizes() {
    let schedule = LearningRate::Schedule(RateSchedule {
        initial: 1.0,
        power: 0.7,
    });
    let cases: Vec<(&str, AlgorithmSpec)> = vec![
        (
            "q_learning, 1 / N^0.7",
            AlgorithmSpec::QLearning(q_learning::QLearningParams {
                learning_rate: schedule.clone(),
                gamma: 0.9,
            }),
        ),
        (
            "double_q_learning, 1 / N^0.7",
            AlgorithmSpec::DoubleQLearning(double_q::DoubleQLearningParams {
                learning_rate: schedule,
                gamma: 0.9,
            }),
        ),
    ];
    let want = hand_q();
    for (name, algo) in cases {
        let q = learn_hand(&algo, 400_000, 3);
        assert_eq!(q[2], 0.0, "{name}: A has no third action");
        for (k, (got, want)) in real(&q).iter().zip(want).enumerate() {
            // rewards of sd up to 10 and bootstrapping: 3% of the largest value
            assert!(
                (got - want).abs() < 0.4,
                "{name}: entry {k}: {got} vs {want} (all {q:?})"
            );
        }
    }
}

#[test]
fn sample_averages_are_the_bandit_means() {
    // Sample averages on a bandit with every arm pulled equally often (epsilon 1):
    // each estimate is the mean of its arm's rewards, within 5 standard errors.
    let p = BanditParams {
        means: Some(vec![0.5, -1.0, 2.0]),
        reward_sd: 1.0,
        ..BanditParams::default()
    };
    let env = Bandit::new(&p);
    let algo = AlgorithmSpec::QLearning(q_learning::QLearningParams {
        learning_rate: LearningRate::Rule(RateRule::SampleAverage),
        gamma: 1.0,
    });
    let n = 30_000;
    let out = algo.learn(
        &env,
        EpsilonGreedy::new(1.0, 3),
        &Budget::timesteps(n),
        &mut RunRng::seed_from_u64(4),
    );
    assert_eq!(out.episodes.len() as u64, n, "one step per episode");
    let se = (1.0 / (n as f64 / 3.0)).sqrt();
    for (a, m) in [0.5, -1.0, 2.0].iter().enumerate() {
        assert!((out.q[a] - m).abs() < 5.0 * se, "arm {a}: {}", out.q[a]);
    }
}

/// For every `(s, a)` a state has: sample `n` steps and compare, per next state, the
/// frequency with `p(next | s, a)` (5 binomial sd + 1) and the mean reward with the
/// model's expected reward (5 standard errors of the sampled rewards, plus 1e-9).
/// Returns the number of comparisons.
fn check_model_against_samples<E: Environment>(env: &E, n: u64, seed: u64) -> usize {
    let model = env.model();
    assert_eq!(model.n_states(), env.n_states());
    assert_eq!(model.n_actions(), env.n_actions());
    let mut rng = RunRng::seed_from_u64(seed);
    let mut compared = 0;
    for s in 0..env.n_states() {
        assert_eq!(model.actions(s), env.actions(s));
        assert_eq!(model.is_terminal(s), env.is_terminal(s));
        for a in env.actions(s)..env.n_actions() {
            assert!(model.outcomes(s, a).is_empty(), "({s},{a}) is padding");
        }
        if env.is_terminal(s) {
            continue;
        }
        for a in 0..env.actions(s) {
            let outcomes = model.outcomes(s, a);
            let total: f64 = outcomes.iter().map(|t| t.prob).sum();
            assert!((total - 1.0).abs() < 1e-9, "({s},{a}) sums to {total}");
            let mut want: BTreeMap<usize, f64> = BTreeMap::new();
            for t in outcomes {
                *want.entry(t.next).or_default() += t.prob;
            }
            let expected_reward: f64 = outcomes.iter().map(|t| t.prob * t.reward).sum();
            let mut counts: BTreeMap<usize, u64> = BTreeMap::new();
            let (mut sum, mut sum2) = (0.0, 0.0);
            for _ in 0..n {
                let st = env.step(s, a, &mut rng);
                assert_eq!(st.terminal, env.is_terminal(st.next));
                *counts.entry(st.next).or_default() += 1;
                sum += st.reward;
                sum2 += st.reward * st.reward;
            }
            for next in counts.keys() {
                assert!(
                    want.contains_key(next),
                    "({s},{a}) -> {next} not in the model"
                );
            }
            for (next, p) in &want {
                let c = counts.get(next).copied().unwrap_or(0) as f64;
                let sd = (n as f64 * p * (1.0 - p)).sqrt();
                assert!(
                    (c - n as f64 * p).abs() <= 5.0 * sd + 1.0,
                    "({s},{a}) -> {next}: {c} of {n}, p = {p}"
                );
                compared += 1;
            }
            let mean = sum / n as f64;
            let var = (sum2 / n as f64 - mean * mean).max(0.0);
            let se = (var / n as f64).sqrt();
            assert!(
                (mean - expected_reward).abs() <= 5.0 * se + 1e-9,
                "({s},{a}): mean reward {mean}, model {expected_reward} (se {se})"
            );
            compared += 1;
        }
    }
    compared
}

#[test]
fn declared_mdp_model_matches_samples() {
    assert_eq!(check_model_against_samples(&hand(), 20_000, 5), 5 + 6);
    let bias: EnvSpec = serde_yaml::from_str(
        &std::fs::read_to_string("suites/sutton_barto_ch6.yaml")
            .map(|t| {
                let doc: serde_yaml::Value = serde_yaml::from_str(&t).unwrap();
                serde_yaml::to_string(&doc["environments"]["maximization_bias"]).unwrap()
            })
            .unwrap(),
    )
    .unwrap();
    let EnvSpec::TabularMdp(p) = bias else {
        panic!("the maximization-bias environment is a tabular_mdp")
    };
    let env = TabularMdp::new(&p);
    assert_eq!((env.actions(0), env.actions(1)), (2, 10));
    assert_eq!(check_model_against_samples(&env, 20_000, 6), 2 * 2 + 10 * 2);
}

fn garnet(seed: u64) -> RandomMdpParams {
    RandomMdpParams {
        n_states: 6,
        n_actions: 3,
        branching: 3,
        reward_sd: 0.5,
        terminal_states: 1,
        seed,
        per_repetition: false,
    }
}

#[test]
fn random_mdp_model_matches_samples() {
    let p = garnet(11);
    assert!(p.problems().is_empty());
    let env = RandomMdp::new(&p);
    // 5 non-terminal states x 3 actions, each with 3 next states and a mean reward
    assert_eq!(check_model_against_samples(&env, 20_000, 7), 5 * 3 * 4);
}

#[test]
fn bandit_models_match_samples() {
    let normal = Bandit::new(&BanditParams::default());
    assert_eq!(check_model_against_samples(&normal, 20_000, 8), 10 * 2);
    let bern = Bandit::new(&BanditParams {
        arms: 4,
        rewards: BanditRewards::Bernoulli,
        seed: 3,
        ..BanditParams::default()
    });
    assert_eq!(check_model_against_samples(&bern, 20_000, 9), 4 * 2);
}

/// The transition table of a generated MDP, one line per outcome.
fn table<E: Environment>(env: &E) -> String {
    let m = env.model();
    let mut out = String::new();
    for s in 0..m.n_states() {
        for a in 0..m.actions(s) {
            for t in m.outcomes(s, a) {
                out.push_str(&format!(
                    "s{s} a{a} -> s{} p={:.12} r={:.12}\n",
                    t.next, t.prob, t.reward
                ));
            }
        }
    }
    out
}

#[test]
fn generated_mdps_are_fixed_by_their_seed() {
    let a = table(&RandomMdp::new(&garnet(11)));
    assert_eq!(a, table(&RandomMdp::new(&garnet(11))));
    assert_ne!(a, table(&RandomMdp::new(&garnet(12))));
    insta::assert_snapshot!("random_mdp_seed_11", a);
    let b = Bandit::new(&BanditParams {
        arms: 5,
        seed: 2022,
        ..BanditParams::default()
    });
    let means: Vec<String> = b.means().iter().map(|m| format!("{m:.12}")).collect();
    insta::assert_snapshot!("bandit_seed_2022_means", means.join("\n"));
}

#[test]
fn a_problem_family_gives_each_repetition_its_own_problem() {
    let spec = EnvSpec::Bandit(BanditParams {
        per_repetition: true,
        seed: 2022,
        ..BanditParams::default()
    });
    let means = |rep: u32| match spec.for_repetition(rep).as_ref() {
        EnvSpec::Bandit(p) => p.arm_means(),
        _ => unreachable!(),
    };
    assert_eq!(means(0), means(0));
    assert_ne!(means(0), means(1));
    // without `per_repetition` every repetition has the same problem
    let fixed = EnvSpec::Bandit(BanditParams::default());
    assert_eq!(fixed.for_repetition(7).as_ref(), &fixed);
    // 2000 problems: the arms' means are N(0, 1) overall (mean within 5 se)
    let all: Vec<f64> = (0..2000).flat_map(means).collect();
    let m = all.iter().sum::<f64>() / all.len() as f64;
    assert!(m.abs() < 5.0 / (all.len() as f64).sqrt(), "{m}");
    let spec = EnvSpec::RandomMdp(RandomMdpParams {
        per_repetition: true,
        ..garnet(11)
    });
    let t = |rep: u32| match spec.for_repetition(rep).as_ref() {
        EnvSpec::RandomMdp(p) => table(&RandomMdp::new(p)),
        _ => unreachable!(),
    };
    assert_ne!(t(0), t(1));
}

#[test]
fn malformed_random_mdps_and_bandits_are_located() {
    let p = RandomMdpParams {
        n_states: 3,
        n_actions: 0,
        branching: 4,
        reward_sd: -1.0,
        terminal_states: 3,
        seed: 0,
        per_repetition: false,
    };
    let paths: Vec<String> = p.problems().into_iter().map(|(p, _)| p).collect();
    assert_eq!(
        paths,
        ["n_actions", "branching", "reward_sd", "terminal_states"]
    );
    let b = BanditParams {
        arms: 0,
        reward_sd: f64::NAN,
        ..BanditParams::default()
    };
    let paths: Vec<String> = b.problems().into_iter().map(|(p, _)| p).collect();
    assert_eq!(paths, ["arms", "reward_sd"]);
}
