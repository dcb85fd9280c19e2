//! Planning with a learned model (Sutton & Barto ch. 8; docs/src/planning.md): Dyna-Q
//! against Q-learning and hand-computed values, and the figures' shapes.

use rlsuite::run::algo::{AlgorithmSpec, Budget};
use rlsuite::run::env::EnvSpec;
use rlsuite::run::outcome::{LearningOutcome, Outcome};
use rlsuite::run::policy::PolicySpec;
use rlsuite::run::rng::RunRng;
use serde_json::json;

fn spec<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> T {
    serde_json::from_value(v).expect("a valid spec")
}

fn learn(
    algo: serde_json::Value,
    env: serde_json::Value,
    policy: serde_json::Value,
    budget: Budget,
    seed: u64,
) -> LearningOutcome {
    let (a, e, p): (AlgorithmSpec, EnvSpec, PolicySpec) = (spec(algo), spec(env), spec(policy));
    assert!(a.problems().is_empty(), "{:?}", a.problems());
    match a.run(&e, Some(&p), &budget, &mut RunRng::seed_from_u64(seed)) {
        Outcome::Learning(o) => o,
        other => panic!("{other:?}"),
    }
}

#[test]
fn dyna_q_without_planning_is_q_learning_on_the_same_stream() {
    let env = json!({"kind": "windy_gridworld"});
    let cliff = json!({"kind": "grid_map", "rows": ["......", "S#CCCG"], "slip_probability": 0.2});
    for (env, policy) in [
        (
            env.clone(),
            json!({"kind": "epsilon_greedy", "epsilon": 0.1}),
        ),
        (cliff, json!({"kind": "softmax", "tau": 0.5})),
    ] {
        for seed in [1, 7] {
            let q = learn(
                json!({"kind": "q_learning", "learning_rate": 0.3, "gamma": 0.9}),
                env.clone(),
                policy.clone(),
                Budget::timesteps(20_000),
                seed,
            );
            let d = learn(
                json!({"kind": "dyna_q", "learning_rate": 0.3, "gamma": 0.9, "planning_steps": 0}),
                env.clone(),
                policy.clone(),
                Budget::timesteps(20_000),
                seed,
            );
            let bits = |q: &[f64]| q.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&q.q), bits(&d.q));
            assert_eq!(q.rewards, d.rewards);
            assert_eq!(q.episodes, d.episodes);
            assert!(q.planning.is_none());
            assert_eq!(d.planning.map(|p| p.updates), Some(0));
        }
    }
}

/// A corridor `S . . . G` (states 0..=4 from the left, goal reward 1, no step reward):
/// every right move from 0 to 3 has to have been tried to reach the goal, so once the
/// planning updates (alpha = 1) have converged on the model, the value of the path is
/// known by hand, `V(s) = gamma^(3 - s)`, and every modelled pair `(s, a)` has
/// `Q = gamma * V(next)` (1 into the goal), every unmodelled one 0.
#[test]
fn planning_propagates_the_goal_value_along_a_corridor_after_one_episode() {
    let gamma: f64 = 0.9;
    let env =
        json!({"kind": "grid_map", "rows": ["S...G"], "goal_reward": 1.0, "step_reward": 0.0});
    let v = |s: usize| gamma.powi(3 - s as i32);
    for seed in 0..5 {
        let o = learn(
            json!({"kind": "dyna_q", "learning_rate": 1.0, "gamma": gamma, "planning_steps": 500}),
            env.clone(),
            json!({"kind": "random"}),
            Budget::episodes(1),
            seed,
        );
        let steps = o.rewards.len();
        assert_eq!(o.episodes.len(), 1);
        assert!(o.episodes[0].terminated);
        assert_eq!(o.planning.unwrap().updates, 500 * steps);
        // actions: up 0, right 1, down 2, left 3; a single row: up and down stay put
        for s in 0..4usize {
            let next = [s, s + 1, s, s.saturating_sub(1)];
            for (a, &n) in next.iter().enumerate() {
                let q = o.q[s * 4 + a];
                let want = if a == 1 && s == 3 {
                    1.0
                } else {
                    gamma * v(n)
                };
                // an unmodelled pair stays 0; a modelled one has its hand value
                assert!(
                    q == 0.0 || (q - want).abs() < 1e-12,
                    "seed {seed}: Q({s}, {a}) = {q}, expected {want} or 0"
                );
            }
            assert!((o.q[s * 4 + 1] - if s == 3 { 1.0 } else { gamma * v(s + 1) }).abs() < 1e-12);
        }
        // without planning only the last step's pair has learned anything
        let o = learn(
            json!({"kind": "dyna_q", "learning_rate": 1.0, "gamma": gamma, "planning_steps": 0}),
            env.clone(),
            json!({"kind": "random"}),
            Budget::episodes(1),
            seed,
        );
        let nonzero: Vec<usize> = (0..20).filter(|&i| o.q[i] != 0.0).collect();
        assert_eq!(nonzero, vec![3 * 4 + 1], "seed {seed}");
    }
}
