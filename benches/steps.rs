//! Hot-loop benchmarks: nanoseconds per environment step of every learner x policy on the
//! course's windy gridworld (50 000 steps per iteration, reported as throughput), and
//! Q-value iteration to threshold 0.001.
//!
//! `environments/*`: Q-learning with epsilon-greedy (epsilon 0.05) on each grid and
//! Gymnasium environment, so their cost per step can be compared (`-- environments`).
//! Prediction learners: nanoseconds per step on the 19-state random walk (Example 7.1)
//! evaluating its own policy, 50 000 steps per iteration (RMS error recorded after every
//! episode, the true values solved once per repetition); control learners with traces
//! (`sarsa_lambda`, `q_lambda`) on the windy gridworld with epsilon-greedy.
//!
//! Run with `cargo bench --bench steps` (optionally a filter, e.g. `-- q_learning`).
//! Measurement is kept short (2 s per benchmark) because the machine is shared.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rlsuite::run::algo::double_q::DoubleQLearningParams;
use rlsuite::run::algo::expected_sarsa::ExpectedSarsaParams;
use rlsuite::run::algo::monte_carlo::MonteCarloParams;
use rlsuite::run::algo::n_step::NStepParams;
use rlsuite::run::algo::q_learning::QLearningParams;
use rlsuite::run::algo::sarsa::SarsaParams;
use rlsuite::run::algo::value_iteration::{self, ValueIterationParams};
use rlsuite::run::algo::{AlgorithmSpec, Budget};
use rlsuite::run::env::windy::{WindyGridworld, WindyParams};
use rlsuite::run::env::{EnvSpec, Environment};
use rlsuite::run::policy::PolicySpec;
use rlsuite::run::policy::epsilon_greedy::EpsilonGreedyParams;
use rlsuite::run::policy::greedy::GreedyParams;
use rlsuite::run::policy::softmax::SoftmaxParams;
use rlsuite::run::policy::ucb::UcbParams;
use rlsuite::run::rng::RunRng;
use std::hint::black_box;
use std::time::Duration;

const STEPS: u64 = 50_000;

fn learners() -> Vec<(&'static str, AlgorithmSpec)> {
    let (alpha, gamma) = (0.25, 1.0);
    vec![
        (
            "q_learning",
            AlgorithmSpec::QLearning(QLearningParams {
                learning_rate: (alpha).into(),
                gamma,
            }),
        ),
        (
            "sarsa",
            AlgorithmSpec::Sarsa(SarsaParams {
                learning_rate: (alpha).into(),
                gamma,
            }),
        ),
        (
            "expected_sarsa",
            AlgorithmSpec::ExpectedSarsa(ExpectedSarsaParams {
                learning_rate: (alpha).into(),
                gamma,
            }),
        ),
        (
            "double_q_learning",
            AlgorithmSpec::DoubleQLearning(DoubleQLearningParams {
                learning_rate: (alpha).into(),
                gamma,
            }),
        ),
        (
            "n_step_q_learning_n5",
            AlgorithmSpec::NStepQLearning(NStepParams {
                learning_rate: (alpha).into(),
                gamma,
                n: 5,
            }),
        ),
        (
            "monte_carlo",
            AlgorithmSpec::MonteCarlo(MonteCarloParams {
                learning_rate: (alpha).into(),
                gamma,
            }),
        ),
    ]
}

fn policies() -> Vec<(&'static str, PolicySpec)> {
    vec![
        (
            "epsilon_greedy",
            PolicySpec::EpsilonGreedy(EpsilonGreedyParams { epsilon: 0.05 }),
        ),
        ("softmax", PolicySpec::Softmax(SoftmaxParams { tau: 0.1 })),
        ("ucb", PolicySpec::Ucb(UcbParams { c: 1.0 })),
        ("greedy", PolicySpec::Greedy(GreedyParams {})),
    ]
}

fn steps(c: &mut Criterion) {
    let env = EnvSpec::WindyGridworld(WindyParams::default());
    // episode methods with the assignment's cap, so a greedy policy cannot wander forever
    let budget = Budget {
        timesteps: Some(STEPS),
        episodes: None,
        max_episode_length: Some(1000),
    };
    let mut group = c.benchmark_group("steps");
    group.throughput(Throughput::Elements(STEPS));
    for (lname, algo) in learners() {
        for (pname, policy) in policies() {
            let mut seed = 0;
            group.bench_function(format!("{lname}/{pname}"), |b| {
                b.iter(|| {
                    seed += 1;
                    let mut rng = RunRng::seed_from_u64(seed);
                    black_box(algo.run(&env, Some(&policy), &budget, &mut rng))
                })
            });
        }
    }
    group.finish();
}

/// Q-learning with epsilon-greedy on each environment, `STEPS` steps per iteration.
fn environments(c: &mut Criterion) {
    let spec = |v: serde_json::Value| -> EnvSpec { serde_json::from_value(v).unwrap() };
    let envs = [
        (
            "windy_gridworld",
            spec(serde_json::json!({ "kind": "windy_gridworld" })),
        ),
        (
            "grid_map_cliff",
            spec(serde_json::json!({ "kind": "grid_map", "rows": [
                "............", "............", "............", "SCCCCCCCCCCG"],
                "goal_reward": -1 })),
        ),
        (
            "grid_map_lake_slippery",
            spec(
                serde_json::json!({ "kind": "grid_map", "rows": ["S...", ".C.C", "...C", "C..G"],
                "slip_probability": 1.0, "slip_mode": "uniform_of_three" }),
            ),
        ),
        (
            "frozen_lake_4x4",
            spec(serde_json::json!({ "kind": "frozen_lake" })),
        ),
        (
            "frozen_lake_8x8",
            spec(serde_json::json!({ "kind": "frozen_lake", "map_name": "8x8" })),
        ),
        (
            "cliff_walking",
            spec(serde_json::json!({ "kind": "cliff_walking" })),
        ),
        ("taxi", spec(serde_json::json!({ "kind": "taxi" }))),
        (
            "taxi_rainy",
            spec(serde_json::json!({ "kind": "taxi", "is_rainy": true })),
        ),
        (
            "blackjack",
            spec(serde_json::json!({ "kind": "blackjack" })),
        ),
    ];
    let algo = AlgorithmSpec::QLearning(QLearningParams {
        learning_rate: (0.25).into(),
        gamma: 0.99,
    });
    let policy = PolicySpec::EpsilonGreedy(EpsilonGreedyParams { epsilon: 0.05 });
    let budget = Budget {
        timesteps: Some(STEPS),
        episodes: None,
        max_episode_length: Some(200),
    };
    let mut group = c.benchmark_group("environments");
    group.throughput(Throughput::Elements(STEPS));
    for (name, env) in &envs {
        assert!(env.problems().is_empty(), "{name}");
        let mut seed = 0;
        group.bench_function(*name, |b| {
            b.iter(|| {
                seed += 1;
                let mut rng = RunRng::seed_from_u64(seed);
                black_box(algo.run(env, Some(&policy), &budget, &mut rng))
            })
        });
    }
    group.finish();
}

fn value_iteration(c: &mut Criterion) {
    let env = WindyGridworld::new(&WindyParams::default());
    let model = env.model();
    let p = ValueIterationParams::default();
    let mut group = c.benchmark_group("q_value_iteration");
    group.bench_function("sweeps_to_threshold_0.001", |b| {
        b.iter(|| {
            black_box(value_iteration::solve(black_box(&model), &p, u32::MAX, |_, _| {}).sweeps)
        })
    });
    group.bench_function("model_build", |b| b.iter(|| black_box(env.model())));
    group.bench_function("full_run_with_exact_and_1000_rollouts", |b| {
        b.iter(|| {
            black_box(value_iteration::run(
                &p,
                &env,
                &mut RunRng::seed_from_u64(1),
            ))
        })
    });
    group.finish();
}

fn prediction_learners() -> Vec<(&'static str, AlgorithmSpec)> {
    let a = |v: serde_json::Value| -> AlgorithmSpec { serde_json::from_value(v).unwrap() };
    use serde_json::json;
    vec![
        ("td0", a(json!({"kind": "td0", "alpha": 0.1}))),
        (
            "mc_prediction",
            a(json!({"kind": "mc_prediction", "alpha": 0.02})),
        ),
        (
            "n_step_td_n4",
            a(json!({"kind": "n_step_td", "alpha": 0.4, "n": 4})),
        ),
        (
            "n_step_td_n64",
            a(json!({"kind": "n_step_td", "alpha": 0.1, "n": 64})),
        ),
        (
            "td_lambda_0.8",
            a(json!({"kind": "td_lambda", "alpha": 0.3, "lambda": 0.8})),
        ),
        (
            "td_lambda_0.8_replacing",
            a(json!({"kind": "td_lambda", "alpha": 0.3, "lambda": 0.8, "trace": "replacing"})),
        ),
        (
            "true_online_td_lambda_0.8",
            a(json!({"kind": "true_online_td_lambda", "alpha": 0.4, "lambda": 0.8})),
        ),
        (
            "offline_lambda_return_0.8",
            a(json!({"kind": "offline_lambda_return", "alpha": 0.4, "lambda": 0.8})),
        ),
    ]
}

fn prediction_steps(c: &mut Criterion) {
    let env = EnvSpec::RandomWalk(rlsuite::run::env::random_walk::RandomWalkParams {
        states: 19,
        left_reward: -1.0,
        ..Default::default()
    });
    let budget = Budget {
        timesteps: Some(STEPS),
        episodes: None,
        max_episode_length: Some(100_000),
    };
    let mut group = c.benchmark_group("prediction_steps");
    group.throughput(Throughput::Elements(STEPS));
    for (name, algo) in prediction_learners() {
        let mut seed = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                let mut rng = RunRng::seed_from_u64(seed);
                black_box(algo.run(&env, None, &budget, &mut rng))
            })
        });
    }
    group.finish();
    // Control with traces, beside `steps/sarsa/epsilon_greedy`.
    let env = EnvSpec::WindyGridworld(WindyParams::default());
    let budget = Budget {
        timesteps: Some(STEPS),
        episodes: None,
        max_episode_length: Some(1000),
    };
    let policy = PolicySpec::EpsilonGreedy(EpsilonGreedyParams { epsilon: 0.05 });
    let a = |v: serde_json::Value| -> AlgorithmSpec { serde_json::from_value(v).unwrap() };
    let mut group = c.benchmark_group("trace_steps");
    group.throughput(Throughput::Elements(STEPS));
    for (name, algo) in [
        (
            "sarsa_lambda_0.9",
            a(serde_json::json!({"kind": "sarsa_lambda", "lambda": 0.9})),
        ),
        (
            "sarsa_lambda_0.9_dutch",
            a(serde_json::json!({"kind": "sarsa_lambda", "lambda": 0.9, "trace": "dutch"})),
        ),
        (
            "q_lambda_0.9",
            a(serde_json::json!({"kind": "q_lambda", "lambda": 0.9})),
        ),
    ] {
        let mut seed = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                let mut rng = RunRng::seed_from_u64(seed);
                black_box(algo.run(&env, Some(&policy), &budget, &mut rng))
            })
        });
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(20)
}

criterion_group! {
    name = benches;
    config = config();
    targets = steps, environments, value_iteration, prediction_steps
}
criterion_main!(benches);
