//! The learners: convergence to known Q-values, Cliff Walking's on- vs off-policy paths,
//! numerically stable softmax, budget accounting, and bit-for-bit reproducibility.

use rlsuite::run::algo::double_q::DoubleQLearningParams;
use rlsuite::run::algo::expected_sarsa::ExpectedSarsaParams;
use rlsuite::run::algo::monte_carlo::MonteCarloParams;
use rlsuite::run::algo::n_step::NStepParams;
use rlsuite::run::algo::q_learning::QLearningParams;
use rlsuite::run::algo::sarsa::SarsaParams;
use rlsuite::run::algo::value_iteration::{self, ValueIterationParams};
use rlsuite::run::algo::{AlgorithmSpec, Budget};
use rlsuite::run::env::grid_map::{GridMap, GridMapParams, SlipMode};
use rlsuite::run::env::windy::WindyParams;
use rlsuite::run::env::{EnvSpec, Environment, Model};
use rlsuite::run::outcome::{LearningOutcome, Outcome};
use rlsuite::run::policy::epsilon_greedy::{EpsilonGreedy, EpsilonGreedyParams};
use rlsuite::run::policy::softmax::{Softmax, SoftmaxParams};
use rlsuite::run::policy::ucb::UcbParams;
use rlsuite::run::policy::{Policy, PolicySpec};
use rlsuite::run::rng::RunRng;

fn map(rows: &[&str], goal_reward: f64, cliff_reward: f64) -> GridMapParams {
    GridMapParams {
        rows: rows.iter().map(|r| r.to_string()).collect(),
        goal_reward,
        goal_rewards: vec![],
        step_reward: -1.0,
        cliff_reward,
        slip_probability: 0.0,
        slip_mode: SlipMode::Perpendicular,
        changes: Vec::new(),
        scale: 1,
    }
}

/// The chain `S...G`: 5 states in a row, -1 per step, +10 for the goal; up and down stay.
fn chain() -> GridMap {
    GridMap::new(&map(&["S...G"], 10.0, -100.0))
}

const GAMMA: f64 = 0.9;

/// `Q*` by value iteration to 1e-13.
fn q_star(env: &GridMap) -> Vec<f64> {
    let p = ValueIterationParams {
        gamma: GAMMA,
        threshold: 1e-13,
        ..ValueIterationParams::default()
    };
    value_iteration::solve(&env.model(), &p, u32::MAX, |_, _| {}).q
}

/// The fixed point of the n-step target under the uniform behaviour policy:
/// `G_1(s,a) = E[r + gamma max_a' Q(s',a')]`,
/// `G_k(s,a) = E[r + gamma mean_a' G_{k-1}(s',a')]`, `Q = G_n(Q)`. With `bootstrap: false`
/// (or n large) this is `Q^uniform`, the target of SARSA, Expected SARSA and Monte Carlo
/// under the uniform policy. Terminal states are absorbing with value 0 in the model.
fn uniform_fixed_point(model: &Model, n: usize, bootstrap: bool) -> Vec<f64> {
    let (ns, na) = (model.n_states(), model.n_actions());
    let backup = |v: &dyn Fn(usize) -> f64| -> Vec<f64> {
        let mut out = vec![0.0; ns * na];
        for s in 0..ns {
            for a in 0..na {
                out[s * na + a] = model
                    .outcomes(s, a)
                    .iter()
                    .map(|t| t.prob * (t.reward + GAMMA * v(t.next)))
                    .sum();
            }
        }
        out
    };
    let mut q = vec![0.0; ns * na];
    for _ in 0..2000 {
        let qq = q.clone();
        let mut g = backup(&|s| {
            let r = &qq[s * na..(s + 1) * na];
            if bootstrap {
                r.iter().cloned().fold(f64::MIN, f64::max)
            } else {
                r.iter().sum::<f64>() / na as f64
            }
        });
        for _ in 1..n {
            let gg = g.clone();
            g = backup(&|s| gg[s * na..(s + 1) * na].iter().sum::<f64>() / na as f64);
        }
        q = g;
    }
    q
}

fn learn(
    algo: &AlgorithmSpec,
    env: &GridMap,
    epsilon: f64,
    budget: Budget,
    seed: u64,
) -> LearningOutcome {
    let policy = EpsilonGreedy::new(epsilon, env.n_actions());
    algo.learn(env, policy, &budget, &mut RunRng::seed_from_u64(seed))
}

fn max_error(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn chain_values_by_hand() {
    // V*(x) = -1 + 0.9 V*(x+1) with V*(4) = 0 and the step into the goal worth 10:
    // Q*(3, right) = 10, Q*(2, right) = 8, Q*(1, right) = 6.2, Q*(0, right) = 4.58
    let q = q_star(&chain());
    for (x, v) in [(3, 10.0), (2, 8.0), (1, 6.2), (0, 4.58)] {
        assert!(
            (q[x * 4 + 1] - v).abs() < 1e-9,
            "Q*({x}, right) = {}",
            q[x * 4 + 1]
        );
    }
    // Q*(0, left) = -1 + 0.9 * 4.58 (bumps into the edge and stays)
    assert!((q[3] - (-1.0 + 0.9 * 4.58)).abs() < 1e-9);
}

#[test]
fn off_policy_learners_converge_to_q_star() {
    // A uniformly random behaviour (epsilon = 1) visits every pair forever; in this
    // deterministic chain the one-step targets are deterministic given the table, so
    // Q-learning, Double Q and 1-step n-step Q converge to Q* itself (not just near it).
    let env = chain();
    let qs = q_star(&env);
    let algos = [
        AlgorithmSpec::QLearning(QLearningParams {
            learning_rate: (0.5).into(),
            gamma: GAMMA,
        }),
        AlgorithmSpec::DoubleQLearning(DoubleQLearningParams {
            learning_rate: (0.5).into(),
            gamma: GAMMA,
        }),
        AlgorithmSpec::NStepQLearning(NStepParams {
            learning_rate: (0.5).into(),
            gamma: GAMMA,
            n: 1,
        }),
    ];
    for algo in &algos {
        let out = learn(algo, &env, 1.0, Budget::timesteps(100_000), 11);
        let err = max_error(&out.q, &qs);
        assert!(err < 1e-6, "{algo:?}: max |Q - Q*| = {err}");
    }
}

#[test]
fn on_policy_and_multi_step_learners_converge_to_their_fixed_points() {
    // Under the uniform behaviour the targets of SARSA, Expected SARSA and Monte Carlo all
    // have Q^uniform as fixed point, and n-step Q-learning (n = 3) the n-step fixed point.
    // Constant step sizes leave noise: the stationary standard deviation of an estimate is
    // about sqrt(alpha / 2) * sd(target), ~ 0.05 sd(target) for alpha = 0.005 and ~ 0.02
    // sd(target) for alpha = 0.001 (sd of a Monte Carlo return here is a few units), so a
    // tolerance of 0.5 on the largest error over the 20 pairs is several sd.
    // The fixed points differ from each other and from Q* by far more than that (checked).
    let env = chain();
    let model = env.model();
    let q_unif = uniform_fixed_point(&model, 1, false);
    let q_n3 = uniform_fixed_point(&model, 3, true);
    let qs = q_star(&env);
    assert!(max_error(&q_unif, &qs) > 3.0);
    assert!(max_error(&q_n3, &qs) > 1.0 && max_error(&q_n3, &q_unif) > 1.0);
    let (a, b) = (0.005, 0.001);
    // (algorithm, fixed point, tolerance): Expected SARSA's target under the uniform
    // policy is deterministic given the table here, so it converges exactly; Monte Carlo
    // has the noisiest target and gets the smallest step size
    let cases = [
        (
            AlgorithmSpec::Sarsa(SarsaParams {
                learning_rate: (a).into(),
                gamma: GAMMA,
            }),
            &q_unif,
            0.5,
        ),
        (
            AlgorithmSpec::ExpectedSarsa(ExpectedSarsaParams {
                learning_rate: (a).into(),
                gamma: GAMMA,
            }),
            &q_unif,
            1e-6,
        ),
        (
            AlgorithmSpec::MonteCarlo(MonteCarloParams {
                learning_rate: (b).into(),
                gamma: GAMMA,
            }),
            &q_unif,
            0.5,
        ),
        (
            AlgorithmSpec::NStepQLearning(NStepParams {
                learning_rate: (a).into(),
                gamma: GAMMA,
                n: 3,
            }),
            &q_n3,
            0.5,
        ),
    ];
    for (algo, target, tol) in &cases {
        let out = learn(algo, &env, 1.0, Budget::timesteps(1_000_000), 12);
        let err = max_error(&out.q, target);
        assert!(err < *tol, "{algo:?}: max error {err}");
    }
}

#[test]
fn greedy_learners_find_the_optimal_chain_policy() {
    // with epsilon-greedy 0.1 every learner's final greedy action is "right" in every state
    // (alpha 0.05: in state 0 "left" only bumps into the edge, worth 0.9 * (V(0) - V(1))
    // less than "right", a gap Monte Carlo's noisy returns blur at large step sizes)
    let env = chain();
    let algos = [
        AlgorithmSpec::QLearning(QLearningParams {
            learning_rate: (0.05).into(),
            gamma: GAMMA,
        }),
        AlgorithmSpec::Sarsa(SarsaParams {
            learning_rate: (0.05).into(),
            gamma: GAMMA,
        }),
        AlgorithmSpec::ExpectedSarsa(ExpectedSarsaParams {
            learning_rate: (0.05).into(),
            gamma: GAMMA,
        }),
        AlgorithmSpec::DoubleQLearning(DoubleQLearningParams {
            learning_rate: (0.05).into(),
            gamma: GAMMA,
        }),
        AlgorithmSpec::NStepQLearning(NStepParams {
            learning_rate: (0.05).into(),
            gamma: GAMMA,
            n: 3,
        }),
        AlgorithmSpec::MonteCarlo(MonteCarloParams {
            learning_rate: (0.05).into(),
            gamma: GAMMA,
        }),
    ];
    for algo in &algos {
        let out = learn(algo, &env, 0.1, Budget::timesteps(100_000), 13);
        for x in 0..4 {
            let r = &out.q[x * 4..x * 4 + 4];
            let best = (0..4).max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap();
            assert_eq!(best, 1, "{algo:?} state {x}: {r:?}");
        }
    }
}

/// Cliff Walking (Sutton & Barto, Example 6.6): 4 x 12, cliff -100, -1 per step.
fn cliff() -> GridMap {
    GridMap::new(&map(
        &[
            "............",
            "............",
            "............",
            "SCCCCCCCCCCG",
        ],
        -1.0,
        -100.0,
    ))
}

/// The cells `(x, y)` of the greedy path from the start (first maximal action), or `None`
/// when it revisits a cell (a loop: it never reaches the goal).
fn greedy_path(env: &GridMap, q: &[f64]) -> Option<Vec<(usize, usize)>> {
    let mut rng = RunRng::seed_from_u64(0);
    let mut s = env.reset(&mut rng);
    let mut path = vec![(s / 4, s % 4)];
    loop {
        let r = &q[s * 4..s * 4 + 4];
        let a = (0..4).rev().max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap();
        let st = env.step(s, a, &mut rng);
        s = st.next;
        if path.contains(&(s / 4, s % 4)) {
            return None;
        }
        path.push((s / 4, s % 4));
        if st.terminal {
            return Some(path);
        }
    }
}

#[test]
fn cliff_walking_sarsa_is_safe_and_q_learning_runs_along_the_edge() {
    // Sutton & Barto's setting: epsilon-greedy 0.1, alpha 0.5, 500 episodes. With this
    // constant, large step size SARSA's final table is noisy: one unlucky exploratory
    // sequence near the cliff can make a state's greedy action turn back for a while (the
    // greedy path then loops; exploration escapes it during learning). So over 20 seeds:
    // every Q-learning greedy path is the optimal edge path (10 cells on the edge);
    // every SARSA greedy path that reaches the goal is longer, touches the edge in at most
    // 3 cells (near its ends) and never in the middle columns 4..=8; at least half of them
    // reach the goal (16 of 20 with these seeds); and SARSA's online returns over the last
    // 200 episodes beat Q-learning's on average (Figure 6.4).
    let env = cliff();
    let (mut sarsa_paths, seeds) = (0, 20);
    let mut online = (0.0, 0.0);
    for seed in 0..seeds {
        let budget = Budget::episodes(500);
        let ql = learn(
            &AlgorithmSpec::QLearning(QLearningParams {
                learning_rate: (0.5).into(),
                gamma: 1.0,
            }),
            &env,
            0.1,
            budget,
            seed,
        );
        let sa = learn(
            &AlgorithmSpec::Sarsa(SarsaParams {
                learning_rate: (0.5).into(),
                gamma: 1.0,
            }),
            &env,
            0.1,
            budget,
            seed,
        );
        assert_eq!(ql.episodes.len(), 500);
        assert_eq!(sa.episodes.len(), 500);
        // Q-learning: the optimal path, up, 11 steps along the cliff's edge (y = 1), down
        let qp = greedy_path(&env, &ql.q).expect("Q-learning's greedy path loops");
        assert_eq!(qp.len(), 14, "{qp:?}");
        assert!((1..=10).all(|x| qp.contains(&(x, 1))), "{qp:?}");
        // SARSA: longer, and never next to the cliff in the middle columns
        if let Some(sp) = greedy_path(&env, &sa.q) {
            sarsa_paths += 1;
            let edge = sp
                .iter()
                .filter(|&&(x, y)| y == 1 && (1..=10).contains(&x))
                .count();
            assert!(sp.len() > 14, "{sp:?}");
            assert!(edge <= 3, "{sp:?}");
            assert!(
                !sp.iter().any(|&(x, y)| y == 1 && (4..=8).contains(&x)),
                "{sp:?}"
            );
        }
        let mean =
            |o: &LearningOutcome| o.episodes[300..].iter().map(|e| e.ret).sum::<f64>() / 200.0;
        online.0 += mean(&sa) / seeds as f64;
        online.1 += mean(&ql) / seeds as f64;
    }
    // a single run's returns swing by 100 with each fall off the cliff: compare the means
    assert!(
        online.0 > online.1 + 5.0,
        "sarsa {} q-learning {}",
        online.0,
        online.1
    );
    assert!(
        sarsa_paths >= seeds / 2,
        "only {sarsa_paths} of {seeds} SARSA greedy paths reach the goal"
    );
}

#[test]
fn softmax_is_stable_at_low_temperature_near_35() {
    assert!((35.0f64 / 0.01).exp().is_infinite()); // what a naive softmax would compute
    let mut p = Softmax::new(0.01, 4);
    let q = [35.0, 34.99, 34.5, -1.0];
    let mut probs = [0.0; 4];
    p.probabilities(0, &q, &mut probs);
    assert!(
        probs
            .iter()
            .all(|x| x.is_finite() && (0.0..=1.0).contains(x)),
        "{probs:?}"
    );
    assert!((probs.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // exp(-1) relative weight for the 0.01 gap
    let e = (-1.0f64).exp();
    assert!((probs[0] - 1.0 / (1.0 + e)).abs() < 1e-9 && (probs[1] - e / (1.0 + e)).abs() < 1e-9);
    assert_eq!(probs[3], 0.0);
    let mut rng = RunRng::seed_from_u64(8);
    for _ in 0..10_000 {
        assert!(p.select(0, &q, &mut rng) < 2);
    }
    p.probabilities(0, &[35.0, 35.0, 35.0, 35.0], &mut probs);
    assert_eq!(probs, [0.25; 4]);
    // learning with tau = 0.01 on the course environment keeps every value finite
    let spec = EnvSpec::WindyGridworld(WindyParams::default());
    let policy = PolicySpec::Softmax(SoftmaxParams { tau: 0.01 });
    let algo = AlgorithmSpec::QLearning(QLearningParams {
        learning_rate: (0.25).into(),
        gamma: 1.0,
    });
    let Outcome::Learning(out) = algo.run(
        &spec,
        Some(&policy),
        &Budget::timesteps(20_000),
        &mut RunRng::seed_from_u64(1),
    ) else {
        panic!()
    };
    assert!(out.q.iter().all(|v| v.is_finite()));
    assert!(out.episodes.iter().any(|e| e.terminated));
}

#[test]
fn epsilon_greedy_probabilities_and_frequencies() {
    let mut p = EpsilonGreedy::new(0.2, 4);
    let q = [0.0, 1.0, 0.5, 1.0];
    let mut probs = [0.0; 4];
    p.probabilities(0, &q, &mut probs);
    // two tied greedy actions share 1 - epsilon; everyone gets epsilon / 4
    assert!((probs[1] - (0.4 + 0.05)).abs() < 1e-12 && (probs[0] - 0.05).abs() < 1e-12);
    let mut rng = RunRng::seed_from_u64(5);
    let n = 100_000;
    let mut counts = [0u64; 4];
    for _ in 0..n {
        counts[p.select(0, &q, &mut rng)] += 1;
    }
    for a in 0..4 {
        let sd = (n as f64 * probs[a] * (1.0 - probs[a])).sqrt(); // 5 binomial sd
        assert!(
            (counts[a] as f64 - n as f64 * probs[a]).abs() < 5.0 * sd,
            "{counts:?}"
        );
    }
}

fn all_learners() -> Vec<AlgorithmSpec> {
    vec![
        AlgorithmSpec::QLearning(QLearningParams {
            learning_rate: (0.25).into(),
            gamma: 1.0,
        }),
        AlgorithmSpec::Sarsa(SarsaParams {
            learning_rate: (0.25).into(),
            gamma: 1.0,
        }),
        AlgorithmSpec::ExpectedSarsa(ExpectedSarsaParams {
            learning_rate: (0.25).into(),
            gamma: 1.0,
        }),
        AlgorithmSpec::DoubleQLearning(DoubleQLearningParams {
            learning_rate: (0.25).into(),
            gamma: 1.0,
        }),
        AlgorithmSpec::NStepQLearning(NStepParams {
            learning_rate: (0.25).into(),
            gamma: 1.0,
            n: 5,
        }),
        AlgorithmSpec::MonteCarlo(MonteCarloParams {
            learning_rate: (0.25).into(),
            gamma: 1.0,
        }),
    ]
}

fn policies() -> Vec<PolicySpec> {
    vec![
        PolicySpec::EpsilonGreedy(EpsilonGreedyParams { epsilon: 0.05 }),
        PolicySpec::Softmax(SoftmaxParams { tau: 0.1 }),
        PolicySpec::Ucb(UcbParams { c: 1.0 }),
    ]
}

fn run(algo: &AlgorithmSpec, policy: &PolicySpec, budget: Budget, seed: u64) -> LearningOutcome {
    let spec = EnvSpec::WindyGridworld(WindyParams::default());
    match algo.run(
        &spec,
        Some(policy),
        &budget,
        &mut RunRng::seed_from_u64(seed),
    ) {
        Outcome::Learning(o) => o,
        other => panic!("a learner returned {other:?}"),
    }
}

#[test]
fn timestep_budgets_are_exact_and_every_reward_is_recorded() {
    for algo in all_learners() {
        for policy in policies() {
            let out = run(&algo, &policy, Budget::timesteps(5_000), 1);
            assert_eq!(out.rewards.len(), 5_000, "{algo:?} {policy:?}");
            assert_eq!(out.episodes.iter().map(|e| e.length).sum::<u64>(), 5_000);
            let (last, rest) = out.episodes.split_last().unwrap();
            assert!(
                rest.iter().all(|e| e.terminated),
                "{algo:?}: only the last may be cut"
            );
            assert_eq!(last.end, 5_000);
            // a +35 reward for each terminated episode, -1 for every other step
            let goals = out.rewards.iter().filter(|&r| r == 35.0).count();
            assert!(out.rewards.iter().all(|r| r == 35.0 || r == -1.0));
            assert_eq!(goals, out.episodes.iter().filter(|e| e.terminated).count());
            let total: f64 = out.rewards.iter().sum();
            let by_episode: f64 = out.episodes.iter().map(|e| e.ret).sum();
            assert_eq!(total, by_episode);
            assert!(out.q.iter().all(|v| v.is_finite()));
            assert_eq!(out.q.len(), 70 * 4);
        }
    }
}

#[test]
fn episode_budgets_and_length_caps() {
    for algo in all_learners() {
        let out = run(&algo, &policies()[0], Budget::episodes(20), 2);
        assert_eq!(out.episodes.len(), 20, "{algo:?}");
        assert!(out.episodes.iter().all(|e| e.terminated));
        let capped = Budget {
            timesteps: Some(3_000),
            episodes: None,
            max_episode_length: Some(25),
        };
        let out = run(&algo, &policies()[0], capped, 3);
        assert_eq!(out.rewards.len(), 3_000);
        assert!(out.episodes.iter().all(|e| e.length <= 25), "{algo:?}");
        let (_, rest) = out.episodes.split_last().unwrap();
        for e in rest {
            // an episode is either cut at exactly 25 steps or ended in the goal
            assert!(e.terminated || e.length == 25, "{algo:?}: {e:?}");
            assert!(!(e.terminated && e.length > 25));
        }
        assert!(
            out.episodes.iter().any(|e| !e.terminated && e.length == 25),
            "{algo:?}"
        );
    }
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    for algo in all_learners() {
        for policy in policies() {
            let a = run(&algo, &policy, Budget::timesteps(3_000), 42);
            let b = run(&algo, &policy, Budget::timesteps(3_000), 42);
            assert_eq!(a, b, "{algo:?} {policy:?}");
            let bits = |o: &LearningOutcome| o.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b));
            let c = run(&algo, &policy, Budget::timesteps(3_000), 43);
            assert_ne!(
                bits(&a),
                bits(&c),
                "{algo:?} {policy:?}: the seed must matter"
            );
        }
    }
}

#[test]
fn learners_improve_on_the_course_environment() {
    // after 50 000 steps the last 5 000 rewards average well above the random walk's
    // (-1 per step nearly always); the assignment reports values near 0.5
    let algo = AlgorithmSpec::QLearning(QLearningParams {
        learning_rate: (0.25).into(),
        gamma: 1.0,
    });
    let out = run(&algo, &policies()[0], Budget::timesteps(50_000), 7);
    let tail: Vec<f64> = out.rewards.iter().skip(45_000).collect();
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    assert!(mean > 0.3, "{mean}");
}

#[test]
fn learner_problems() {
    let bad = AlgorithmSpec::NStepQLearning(NStepParams {
        learning_rate: (0.0).into(),
        gamma: -0.1,
        n: 0,
    });
    let paths: Vec<String> = bad.problems().into_iter().map(|p| p.0).collect();
    assert_eq!(paths, vec!["learning_rate", "gamma", "n"]);
    assert!(
        AlgorithmSpec::Sarsa(SarsaParams {
            learning_rate: (1.0).into(),
            gamma: 1.0
        })
        .problems()
        .is_empty()
    );
    let spec: AlgorithmSpec = serde_yaml::from_str("kind: q_learning").unwrap();
    assert_eq!(
        spec,
        AlgorithmSpec::QLearning(QLearningParams {
            learning_rate: (0.25).into(),
            gamma: 1.0
        })
    );
    assert!(spec.needs_policy());
    let p: PolicySpec = serde_yaml::from_str("kind: epsilon_greedy").unwrap();
    assert_eq!(
        p,
        PolicySpec::EpsilonGreedy(EpsilonGreedyParams { epsilon: 0.1 })
    );
}
