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
                let want = if a == 1 && s == 3 { 1.0 } else { gamma * v(n) };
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

// ---- The figures of suites/sutton_barto_ch8.yaml, with the intervals the report prints
// (95% Student-t CIs across repetitions at each plotted point).

use rlsuite::analysis::{ConfigResult, Curve, ExperimentResult};
use rlsuite::exec::executor::{Progress, RunOptions, execute};
use rlsuite::suite::model::CurveMetric;
use rlsuite::suite::{self, LoadOptions};

const SUITE: &str = "suites/sutton_barto_ch8.yaml";

fn experiment(id: &str) -> ExperimentResult {
    let mut plan = suite::load_plan(SUITE, &LoadOptions::default()).unwrap();
    plan.experiments.retain(|e| e.id == id);
    let opts = RunOptions {
        threads: None,
        cache: None,
        fresh: true,
        progress: Progress::Quiet,
    };
    let (results, _) = execute(&plan, &opts).unwrap();
    results.experiments.into_iter().next().unwrap()
}

fn config<'a>(e: &'a ExperimentResult, pairs: &[(&str, serde_json::Value)]) -> &'a ConfigResult {
    e.configs
        .iter()
        .find(|c| pairs.iter().all(|(k, v)| c.params.get(*k) == Some(v)))
        .unwrap_or_else(|| panic!("no configuration with {pairs:?}"))
}

fn curve(c: &ConfigResult, metric: CurveMetric) -> &Curve {
    c.curves.iter().find(|k| k.metric == metric).unwrap()
}

/// `(x, mean, ci_low, ci_high)` at the plotted point nearest to `x`.
fn at(c: &Curve, x: u64) -> (u64, f64, f64, f64) {
    let i = (0..c.x.len()).min_by_key(|&i| c.x[i].abs_diff(x)).unwrap();
    (
        c.x[i],
        c.mean[i],
        c.ci_low[i].unwrap(),
        c.ci_high[i].unwrap(),
    )
}

/// Figure 8.2: steps per episode on the Dyna maze. The shortest path takes 14 steps
/// (by hand: 2 up, 8 right, with the walls in the way; also the BFS of the tracker), so no
/// episode is shorter; epsilon-greedy behaviour (epsilon 0.1) makes it about 15-17.
#[test]
fn figure_8_2_fifty_planning_steps_learn_the_maze_in_a_handful_of_episodes() {
    let e = experiment("dyna_maze");
    let n = |k: u32| config(&e, &[("algorithm.planning_steps", json!(k))]);
    let len = |k: u32| curve(n(k), CurveMetric::EpisodeLength);
    for k in [0, 5, 50] {
        assert_eq!(n(k).repetitions, 30);
        // no episode beats the shortest path
        assert!(len(k).mean.iter().all(|&m| m >= 14.0), "n = {k}");
        // the first episode: nothing is learned before the goal is first reached
        let (_, m, lo, _) = at(len(k), 1);
        assert!(lo > 300.0, "n = {k}: first episode {m}");
    }
    // n = 50: about 15 steps from the third episode on (the book: "only three episodes")
    for ep in [3, 4, 5, 10, 50] {
        let (_, m, lo, hi) = at(len(50), ep);
        assert!(
            hi < 21.0 && lo > 14.0,
            "n = 50, episode {ep}: {m} [{lo}, {hi}]"
        );
    }
    // n = 0 takes far longer: at episodes 5 and 10 still several times the shortest path
    for (ep, floor) in [(5, 100.0), (10, 60.0)] {
        let (_, m, lo, _) = at(len(0), ep);
        assert!(lo > floor, "n = 0, episode {ep}: {m}, CI low {lo}");
        assert!(lo > at(len(50), ep).3 * 3.0);
    }
    // n = 5 in between at episode 3
    let (m0, m5, m50) = (at(len(0), 3).1, at(len(5), 3).1, at(len(50), 3).1);
    assert!(m0 > m5 && m5 > m50, "{m0} {m5} {m50}");
    // planning updates: exactly n per real step
    for k in [0u64, 5, 50] {
        let c = n(k as u32);
        let m = c.metrics.as_ref().unwrap();
        let p = &m.per_repetition;
        for (u, t) in p.planning_updates.iter().zip(&p.timesteps) {
            assert_eq!(*u, k * t);
        }
    }
}

/// Figure 8.4: after 1000 steps the right-hand opening closes and one opens on the left.
/// By hand, the shortest path is 10 steps before (5 right, 5 up... with the start at
/// column 3 of 9: 5 right and 5 up) and 16 after (3 left, 5 up, 8 right), so a learner
/// collects at most 1/10 reward per step before and 1/16 after.
#[test]
fn figure_8_4_dyna_q_plus_recovers_after_the_wall_moves_and_gathers_more() {
    let e = experiment("blocking_maze");
    let kind = |k: &str| config(&e, &[("algorithm.kind", json!(k))]);
    let (q, plus) = (kind("dyna_q"), kind("dyna_q_plus"));
    let cum = |c| curve(c, CurveMetric::CumulativeReward);
    for c in [q, plus] {
        let (x1, m1, ..) = at(cum(c), 1000);
        let (x2, m2, ..) = at(cum(c), 3000);
        assert!(
            m1 <= x1 as f64 / 10.0 + 1.0,
            "before the change: {m1} by {x1}"
        );
        assert!(
            m2 - m1 <= (x2 - x1) as f64 / 16.0 + 1.0,
            "after: {m1} -> {m2}"
        );
    }
    // Dyna-Q+ gathers more, by the intervals at the end
    let (_, mq, _, hq) = at(cum(q), 3000);
    let (_, mp, lp, _) = at(cum(plus), 3000);
    assert!(
        lp > hq,
        "Dyna-Q+ {mp} (low {lp}) vs Dyna-Q {mq} (high {hq})"
    );
    // it recovers: over the last 1000 steps it reaches the goal at well over half the
    // best rate on the new map (1000 / 16 = 62.5 episodes)
    let (x, m, ..) = at(cum(plus), 2000);
    let gained = mp - m;
    assert!(
        gained > 0.5 * (3000 - x) as f64 / 16.0,
        "Dyna-Q+ gained {gained} after {x}"
    );
}

/// Figure 8.5: after 3000 steps a shortcut opens on the right. Without it the shortest
/// path takes 16 steps (3 left, 5 up, 8 right), with it 10; so a learner that does not use
/// it collects at most 1/16 reward per step, and one collecting more uses it.
#[test]
fn figure_8_5_dyna_q_plus_finds_the_shortcut_and_dyna_q_does_not() {
    let e = experiment("shortcut_maze");
    let kind = |k: &str| config(&e, &[("algorithm.kind", json!(k))]);
    let fin = |c: &ConfigResult| {
        let m = c.metrics.as_ref().unwrap();
        assert_eq!(m.final_timesteps, 600);
        (m.final_mean, m.final_ci95.unwrap())
    };
    let (mq, cq) = fin(kind("dyna_q"));
    let (mp, cp) = fin(kind("dyna_q_plus"));
    assert!(
        cp[0] > 1.0 / 16.0,
        "Dyna-Q+ over the last 600 steps: {mp} {cp:?}"
    );
    assert!(
        cq[1] < 1.0 / 16.0,
        "Dyna-Q over the last 600 steps: {mq} {cq:?}"
    );
    // and so more reward in all
    let cum = |c| at(curve(c, CurveMetric::CumulativeReward), 6000);
    assert!(cum(kind("dyna_q_plus")).2 > cum(kind("dyna_q")).3);
}

/// Example 8.4: updates (planning and real) until the greedy path is within 1.2 times
/// the shortest, on the Dyna maze scaled by 1 to 5.
#[test]
fn example_8_4_prioritized_sweeping_needs_several_times_fewer_updates() {
    let e = experiment("sweeping");
    for k in 1..=5 {
        let get = |kind: &str| {
            // scale 1 is the default, left out of the parameters
            let c = e
                .configs
                .iter()
                .find(|c| {
                    c.params.get("environment.scale").unwrap_or(&json!(1)) == &json!(k)
                        && c.params.get("algorithm.kind") == Some(&json!(kind))
                })
                .unwrap();
            let m = c.metrics.as_ref().unwrap();
            let p = m.planning.as_ref().unwrap();
            assert_eq!(p.optimal_reached, c.repetitions, "scale {k}, {kind}");
            (
                p.updates_to_optimal_mean.unwrap(),
                p.updates_to_optimal_ci95.unwrap(),
                m.per_repetition.updates_to_optimal.clone(),
            )
        };
        let (dq, dq_ci, per) = get("dyna_q");
        let (ps, ps_ci, _) = get("prioritized_sweeping");
        // Dyna-Q makes one real and 5 planning updates per step
        assert!(per.iter().all(|u| u.unwrap() % 6 == 0), "{per:?}");
        assert!(
            dq > 2.5 * ps,
            "scale {k}: Dyna-Q {dq} vs prioritized sweeping {ps}"
        );
        if k >= 2 {
            assert!(ps_ci[1] < dq_ci[0], "scale {k}: {ps_ci:?} vs {dq_ci:?}");
        }
    }
}

#[test]
fn a_change_beyond_the_budget_is_located() {
    let text = std::fs::read_to_string(SUITE).unwrap();
    let text = text.replace("      - at_step: 1000", "      - at_step: 3000");
    let err =
        suite::load_plan_from_str("ch8.yaml", &text, &LoadOptions::default()).expect_err("refused");
    let msg = format!("{err}");
    assert!(
        msg.contains("changes[0].at_step")
            && msg.contains("beyond the budget of 3000 timesteps: expected at most 2999"),
        "{msg}"
    );
}

#[test]
fn planning_work_is_bounded_before_anything_runs() {
    let text = std::fs::read_to_string(SUITE).unwrap();
    let text = text.replace(
        "gamma: 0.95, planning_steps: 50 }",
        "gamma: 0.95, planning_steps: 4000000000 }",
    );
    let err =
        suite::load_plan_from_str("ch8.yaml", &text, &LoadOptions::default()).expect_err("refused");
    let msg = format!("{err}");
    assert!(
        msg.contains("experiments[2].algorithm.planning_steps")
            && msg.contains("4000000000 per real step")
            && msg.contains("--allow-large"),
        "{msg}"
    );
}
