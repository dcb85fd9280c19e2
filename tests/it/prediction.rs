//! Prediction and eligibility traces (Sutton & Barto 2018, ch. 6, 7 and 12) against
//! facts solved by hand, identities between the algorithms on the same random numbers,
//! and the shapes of the book's random-walk figures with the intervals the report
//! prints (`suites/sutton_barto_ch7_ch12.yaml`).

use rlsuite::analysis::{ConfigResult, ExperimentResult};
use rlsuite::exec::executor::{Progress, RunOptions, execute};
use rlsuite::run::algo::{AlgorithmSpec, Budget, prediction};
use rlsuite::run::env::random_walk::{RandomWalk, RandomWalkParams};
use rlsuite::run::env::{EnvSpec, Environment};
use rlsuite::run::outcome::{LearningOutcome, Outcome};
use rlsuite::run::policy::PolicySpec;
use rlsuite::run::policy::random::Random;
use rlsuite::run::rng::RunRng;
use rlsuite::suite::{self, LoadOptions};
use serde_json::json;

const SUITE: &str = "suites/sutton_barto_ch7_ch12.yaml";

fn walk(states: usize, left: f64) -> RandomWalkParams {
    RandomWalkParams {
        states,
        left_reward: left,
        ..Default::default()
    }
}

fn algo(v: serde_json::Value) -> AlgorithmSpec {
    serde_json::from_value(v).unwrap()
}

/// One repetition of `a` on `env` without a policy (the walk's own), seeded `seed`.
fn learn(
    a: &AlgorithmSpec,
    env: &EnvSpec,
    policy: Option<&PolicySpec>,
    budget: Budget,
    seed: u64,
) -> LearningOutcome {
    assert!(a.problems().is_empty(), "{:?}", a.problems());
    let mut rng = RunRng::seed_from_u64(seed);
    match a.run(env, policy, &budget, &mut rng) {
        Outcome::Learning(l) => l,
        other => panic!("{other:?}"),
    }
}

fn walk_budget(episodes: u64) -> Budget {
    Budget {
        timesteps: None,
        episodes: Some(episodes),
        max_episode_length: Some(1_000_000),
    }
}

#[test]
fn true_values_of_the_two_walks() {
    // Example 6.2: 1/6 ... 5/6.
    let t = prediction::true_values(&RandomWalk::new(&walk(5, 0.0)), &Random, 1.0).unwrap();
    let want = [
        0.0,
        1.0 / 6.0,
        2.0 / 6.0,
        3.0 / 6.0,
        4.0 / 6.0,
        5.0 / 6.0,
        0.0,
    ];
    for (v, w) in t.values.iter().zip(want) {
        assert!((v - w).abs() < 1e-12, "{:?}", t.values);
    }
    // Example 7.1: -0.9, -0.8, ..., 0.9.
    let t = prediction::true_values(&RandomWalk::new(&walk(19, -1.0)), &Random, 1.0).unwrap();
    assert_eq!(t.states, (1..=19).collect::<Vec<_>>());
    for i in 1..=19 {
        assert!(
            (t.values[i] - (i as f64 - 10.0) / 10.0).abs() < 1e-12,
            "{:?}",
            t.values
        );
    }
    // Discounted: v(i) = gamma/2 (v(i-1) + v(i+1)) away from the ends; check the system.
    let g = 0.9;
    let t = prediction::true_values(&RandomWalk::new(&walk(5, 0.0)), &Random, g).unwrap();
    let v = &t.values;
    for i in 1..=5 {
        let right = if i == 5 { 1.0 } else { g * v[i + 1] };
        let left = g * v[i - 1];
        assert!((v[i] - 0.5 * (left + right)).abs() < 1e-12);
    }
}

#[test]
fn a_policy_that_never_terminates_has_no_true_values_and_is_refused() {
    // A two-action chain where `stay` loops: evaluating "always stay" with gamma 1.
    let env: EnvSpec = serde_json::from_value(json!({
        "kind": "tabular_mdp",
        "states": [
            {"name": "a", "actions": [
                {"name": "stay", "outcomes": [{"next": "a"}]},
                {"name": "go", "outcomes": [{"next": "end", "reward": 1}]}]},
            {"name": "end", "terminal": true}],
        "start": "a"
    }))
    .unwrap();
    let stay: PolicySpec =
        serde_json::from_value(json!({"kind": "fixed", "states": [0, 0]})).unwrap();
    let p = prediction::problems(&env, Some(&stay), 1.0);
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].2.contains("never reaches a terminal state"), "{p:?}");
    // Uniformly random: v(a) = 1 (it leaves eventually, always with reward 1).
    assert!(prediction::problems(&env, None, 1.0).is_empty());
    let eps: PolicySpec =
        serde_json::from_value(json!({"kind": "epsilon_greedy", "epsilon": 0.1})).unwrap();
    let p = prediction::problems(&env, Some(&eps), 1.0);
    assert!(
        p[0].2.contains("fixed policy") && p[0].2.contains("epsilon_greedy"),
        "{p:?}"
    );
    // A fixed policy of the wrong length names the expected count.
    let short: PolicySpec =
        serde_json::from_value(json!({"kind": "fixed", "states": [1]})).unwrap();
    let p = prediction::problems(&env, Some(&short), 1.0);
    assert!(
        p[0].2
            .contains("one entry per state of the environment (2)"),
        "{p:?}"
    );
}

#[test]
fn a_fixed_policy_is_evaluated_exactly_and_by_sampling() {
    // a: `stay` (reward -1, back to a) or `go` (reward 1, end); pi(go) = 0.25:
    // v(a) = 0.25 * 1 + 0.75 * (-1 + v(a))  =>  v(a) = (0.25 - 0.75) / 0.25 = -2.
    let env: EnvSpec = serde_json::from_value(json!({
        "kind": "tabular_mdp",
        "states": [
            {"name": "a", "actions": [
                {"name": "stay", "outcomes": [{"next": "a", "reward": -1}]},
                {"name": "go", "outcomes": [{"next": "end", "reward": 1}]}]},
            {"name": "end", "terminal": true}],
        "start": "a"
    }))
    .unwrap();
    let pol: PolicySpec =
        serde_json::from_value(json!({"kind": "fixed", "states": [[0.75, 0.25], 0]})).unwrap();
    assert!(prediction::problems(&env, Some(&pol), 1.0).is_empty());
    // Monte Carlo with a small step: the mean of the final estimates over 200 repetitions
    // lies within 4 standard errors of -2.
    let mc = algo(json!({"kind": "mc_prediction", "alpha": 0.01}));
    let finals: Vec<f64> = (0..200)
        .map(|seed| learn(&mc, &env, Some(&pol), walk_budget(400), seed).q[0])
        .collect();
    let n = finals.len() as f64;
    let mean = finals.iter().sum::<f64>() / n;
    let sd = (finals.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(
        (mean + 2.0).abs() < 4.0 * sd / n.sqrt() + 0.05,
        "mean {mean}, sd {sd}"
    );
}

#[test]
fn td_lambda_zero_is_td0_and_n_step_one_is_td0() {
    let env = EnvSpec::RandomWalk(walk(19, -1.0));
    let td0 = learn(
        &algo(json!({"kind": "td0", "alpha": 0.1})),
        &env,
        None,
        walk_budget(50),
        7,
    );
    for kind in [
        json!({"kind": "td_lambda", "alpha": 0.1, "lambda": 0.0}),
        json!({"kind": "td_lambda", "alpha": 0.1, "lambda": 0.0, "trace": "replacing"}),
        json!({"kind": "true_online_td_lambda", "alpha": 0.1, "lambda": 0.0}),
        json!({"kind": "n_step_td", "alpha": 0.1, "n": 1}),
    ] {
        let other = learn(&algo(kind.clone()), &env, None, walk_budget(50), 7);
        assert_eq!(other.rms.len(), 50);
        for (a, b) in td0.q.iter().zip(&other.q) {
            assert!(
                (a - b).abs() < 1e-12,
                "{kind}: {:?} vs {:?}",
                td0.q,
                other.q
            );
        }
        for (a, b) in td0.rms.iter().zip(&other.rms) {
            assert!((a - b).abs() < 1e-12, "{kind}");
        }
        assert_eq!(td0.episodes, other.episodes, "{kind}: the same episodes");
    }
}

#[test]
fn offline_lambda_return_with_lambda_one_is_every_visit_monte_carlo() {
    let env = EnvSpec::RandomWalk(walk(5, 0.0));
    let mc = learn(
        &algo(json!({"kind": "mc_prediction", "alpha": 0.02, "initial_value": 0.5})),
        &env,
        None,
        walk_budget(100),
        3,
    );
    let lr = learn(
        &algo(
            json!({"kind": "offline_lambda_return", "alpha": 0.02, "initial_value": 0.5, "lambda": 1.0}),
        ),
        &env,
        None,
        walk_budget(100),
        3,
    );
    assert_eq!(mc.q, lr.q, "bit for bit");
    assert_eq!(mc.rms, lr.rms);
    // ... and with lambda 0 it is TD(0) with its updates made at the episode's end:
    // different values from online TD(0), the same episodes.
    let off0 = learn(
        &algo(
            json!({"kind": "offline_lambda_return", "alpha": 0.02, "initial_value": 0.5, "lambda": 0.0}),
        ),
        &env,
        None,
        walk_budget(100),
        3,
    );
    assert_eq!(off0.episodes, mc.episodes);
    assert_ne!(off0.q, mc.q);
}

/// The episode a walk learner sees from `seed`: the walk's only random numbers are one
/// `below(2)` per step (no policy draws with one action).
fn replay(w: &RandomWalk, seed: u64) -> (Vec<usize>, Vec<f64>) {
    let mut rng = RunRng::seed_from_u64(seed);
    let mut s = w.reset(&mut rng);
    let (mut states, mut rewards) = (vec![s], vec![]);
    loop {
        let st = w.step(s, 0, &mut rng);
        states.push(st.next);
        rewards.push(st.reward);
        s = st.next;
        if st.terminal {
            return (states, rewards);
        }
    }
}

/// The online lambda-return algorithm (§12.4), tabular, by brute force: for every
/// horizon `h`, redo the updates `t = 0 .. h-1` from the episode's start with the
/// truncated lambda-returns `G^lambda_{t:h}`, whose n-step returns bootstrap from the
/// values at the end of horizon `t + n - 1`.
fn online_lambda_return(
    states: &[usize],
    rewards: &[f64],
    v0: &[f64],
    alpha: f64,
    gamma: f64,
    lambda: f64,
) -> Vec<f64> {
    let t_end = rewards.len();
    let mut diag: Vec<Vec<f64>> = vec![v0.to_vec()]; // diag[k]: the values after horizon k
    for h in 1..=t_end {
        let mut w = v0.to_vec();
        for t in 0..h {
            // G_{t:t+n} for n = 1 ..= h - t
            let g_n = |n: usize| -> f64 {
                let mut g = 0.0;
                for i in 0..n {
                    g += gamma.powi(i as i32) * rewards[t + i];
                }
                g + gamma.powi(n as i32) * diag[t + n - 1][states[t + n]]
            };
            let mut g = 0.0;
            for n in 1..(h - t) {
                g += (1.0 - lambda) * lambda.powi(n as i32 - 1) * g_n(n);
            }
            g += lambda.powi((h - t) as i32 - 1) * g_n(h - t);
            let s = states[t];
            w[s] += alpha * (g - w[s]);
        }
        diag.push(w);
    }
    diag.pop().unwrap()
}

#[test]
fn true_online_td_lambda_is_the_online_lambda_return_on_a_short_episode() {
    let p = walk(5, 0.0);
    let w = RandomWalk::new(&p);
    // a seed whose episode revisits states and is short enough to read (5 to 12 steps)
    let seed = (0..1000)
        .find(|&s| (5..=12).contains(&replay(&w, s).1.len()))
        .unwrap();
    let (states, rewards) = replay(&w, seed);
    let v0 = vec![0.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0];
    for (alpha, lambda) in [(0.3, 0.8), (0.5, 0.5), (0.1, 1.0), (0.2, 0.0)] {
        let want = online_lambda_return(&states, &rewards, &v0, alpha, 1.0, lambda);
        let got = learn(
            &algo(
                json!({"kind": "true_online_td_lambda", "alpha": alpha, "lambda": lambda, "initial_value": 0.5}),
            ),
            &EnvSpec::RandomWalk(p.clone()),
            None,
            walk_budget(1),
            seed,
        );
        for (a, b) in want.iter().zip(&got.q) {
            assert!(
                (a - b).abs() < 1e-12,
                "alpha {alpha} lambda {lambda}: {want:?} vs {:?} on {states:?}",
                got.q
            );
        }
    }
    // A hand-computed case: the episode C -> D -> E -> right end (+1), alpha 0.5,
    // lambda 0.5, values 0.5: the online lambda-return at the episode's end.
    let (s, r) = (vec![3, 4, 5, 6], vec![0.0, 0.0, 1.0]);
    let v = online_lambda_return(&s, &r, &v0, 0.5, 1.0, 0.5);
    // horizon 1: V(C) = 0.5 + 0.5 (0 + 0.5 - 0.5) = 0.5
    // horizon 2: G_{0:2} = 0.5 * G_{0:1} + 0.5 * G_{0:2} = 0.5*0.5 + 0.5*0.5 = 0.5 -> C 0.5;
    //            G_{1:2} = 0 + V_1(E) = 0.5 -> D 0.5
    // horizon 3: G_{2:3} = 1 -> E = 0.75; G_{1:3} = 0.5 G_{1:2} + 0.5 G_{1:3} = 0.25 + 0.5 = 0.75
    //            -> D = 0.625; G_{0:3} = 0.5*0.5 + 0.25*0.5 + 0.25*1 = 0.625 -> C = 0.5625
    assert!(
        (v[3] - 0.5625).abs() < 1e-12
            && (v[4] - 0.625).abs() < 1e-12
            && (v[5] - 0.75).abs() < 1e-12,
        "{v:?}"
    );
}

#[test]
fn sarsa_lambda_zero_is_sarsa_on_the_same_random_numbers() {
    let env: EnvSpec = serde_json::from_value(json!({"kind": "windy_gridworld"})).unwrap();
    let pol: PolicySpec =
        serde_json::from_value(json!({"kind": "epsilon_greedy", "epsilon": 0.1})).unwrap();
    let budget = Budget {
        timesteps: Some(5000),
        episodes: None,
        max_episode_length: Some(500),
    };
    let sarsa = learn(
        &algo(json!({"kind": "sarsa", "learning_rate": 0.25})),
        &env,
        Some(&pol),
        budget,
        11,
    );
    for trace in ["accumulating", "replacing", "dutch"] {
        let sl = learn(
            &algo(
                json!({"kind": "sarsa_lambda", "learning_rate": 0.25, "lambda": 0.0, "trace": trace}),
            ),
            &env,
            Some(&pol),
            budget,
            11,
        );
        // Every trace kind sets z(S, A) = 1 on a cleared trace (dutch: (1 - alpha) 0 + 1).
        assert_eq!(sl, sarsa, "{trace}");
    }
    // With lambda > 0 the traces change the numbers (and learn faster here).
    let sl = learn(
        &algo(json!({"kind": "sarsa_lambda", "learning_rate": 0.25, "lambda": 0.9})),
        &env,
        Some(&pol),
        budget,
        11,
    );
    assert_ne!(sl.q, sarsa.q);
}

// ---- the book's figures, from the suite ----

fn run_experiment(id: &str) -> ExperimentResult {
    let opts = LoadOptions {
        allow_large: true,
        ..LoadOptions::default()
    };
    let mut plan = suite::load_plan(SUITE, &opts).unwrap();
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

fn rms(c: &ConfigResult) -> &rlsuite::analysis::results::RmsMetrics {
    c.metrics.as_ref().unwrap().rms.as_ref().unwrap()
}

fn num(c: &ConfigResult, key: &str) -> f64 {
    c.params[key].as_f64().unwrap()
}

#[test]
fn example_6_2_td_ends_below_monte_carlo() {
    let e = run_experiment("example_6_2");
    let kind = |c: &ConfigResult| c.params["algorithm.kind"].as_str().unwrap().to_string();
    let (td, mc): (Vec<&ConfigResult>, Vec<&ConfigResult>) =
        e.configs.iter().partition(|c| kind(c) == "td0");
    assert_eq!((td.len(), mc.len()), (3, 4));
    for c in e.configs.iter() {
        assert_eq!(c.repetitions, 100);
        assert_eq!(rms(c).episodes, [1, 100]);
    }
    // Every TD(0) step size ends (after episode 100) below every MC step size; for
    // alpha 0.05 and 0.1 the intervals are apart (alpha 0.15 against MC's 0.02, the
    // closest pair, overlap at 100 repetitions: the means are compared).
    for t in &td {
        let [_, t_hi] = rms(t).final_ci95.unwrap();
        for m in &mc {
            let [m_lo, _] = rms(m).final_ci95.unwrap();
            assert!(rms(t).final_mean < rms(m).final_mean);
            if num(t, "algorithm.alpha") > 0.1 {
                continue;
            }
            assert!(
                t_hi < m_lo,
                "TD alpha {} ends at {:?}, MC alpha {} at {:?}",
                num(t, "algorithm.alpha"),
                rms(t).final_ci95,
                num(m, "algorithm.alpha"),
                rms(m).final_ci95
            );
        }
    }
    // The rankings put a TD(0) first, lowest error first.
    let r = e.ranking.as_ref().unwrap();
    assert_eq!(r.metric, "rms_error_mean");
    assert!(r.criterion.contains("lowest first"));
    let best = e.configs.iter().find(|c| c.id == r.best).unwrap();
    assert_eq!(kind(best), "td0");
}

/// For each value of `line` (n or lambda): the configuration with the lowest average RMS.
fn best_per<'a>(e: &'a ExperimentResult, line: &str) -> Vec<(f64, &'a ConfigResult)> {
    let mut out: Vec<(f64, &ConfigResult)> = Vec::new();
    for c in &e.configs {
        let k = num(c, line);
        match out.iter_mut().find(|(v, _)| *v == k) {
            Some((_, b)) if rms(c).mean < rms(b).mean => *b = c,
            Some(_) => {}
            None => out.push((k, c)),
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[test]
fn figure_7_2_an_intermediate_n_learns_fastest() {
    let e = run_experiment("figure_7_2");
    let best = best_per(&e, "algorithm.n");
    assert_eq!(best.len(), 10);
    let (n_best, top) = best
        .iter()
        .min_by(|a, b| rms(a.1).mean.total_cmp(&rms(b.1).mean))
        .unwrap();
    assert!(
        (4.0..=16.0).contains(n_best),
        "best n {n_best}: {:?}",
        rms(top)
    );
    let [_, top_hi] = rms(top).ci95.unwrap();
    for (n, c) in &best {
        if *n == 1.0 || *n == 512.0 {
            let [lo, _] = rms(c).ci95.unwrap();
            assert!(
                lo > top_hi,
                "n = {n} at its best {:?} against n = {n_best} {:?}",
                rms(c),
                rms(top)
            );
        }
    }
}

#[test]
fn figure_12_6_td_lambda_is_best_at_an_intermediate_lambda() {
    let e = run_experiment("figure_12_6");
    let best = best_per(&e, "algorithm.lambda");
    assert_eq!(best.len(), 8);
    let (l_best, top) = best
        .iter()
        .min_by(|a, b| rms(a.1).mean.total_cmp(&rms(b.1).mean))
        .unwrap();
    assert!(*l_best > 0.0 && *l_best < 1.0, "best lambda {l_best}");
    let [_, top_hi] = rms(top).ci95.unwrap();
    for (l, c) in &best {
        if *l == 0.0 || *l == 1.0 {
            let [lo, _] = rms(c).ci95.unwrap();
            assert!(
                lo > top_hi,
                "lambda = {l} at its best {:?} against lambda = {l_best} {:?}",
                rms(c),
                rms(top)
            );
        }
    }
}
