//! Tests of the accumulator and assembly on synthetic outcomes with known rewards.

use super::*;
use crate::run::algo::Budget;
use crate::run::outcome::{DpOutcome, LearningOutcome, Outcome, QSnapshot};
use crate::run::outcome::{EpisodeRecord, Recorder, RewardRuns, RolloutEstimate};
use crate::suite::model::{CheckSpec, CurveMetric, ReportOptions, Smoothing, SmoothingMethod};
use crate::suite::plan::SuiteMeta;
use serde_json::json;

fn config(id: &str, alg: serde_json::Value, timesteps: u64, reps: u32) -> RunConfig {
    let needs_policy = alg["kind"] != "q_value_iteration";
    RunConfig {
        id: id.to_string(),
        label: id.to_string(),
        params: BTreeMap::from([("algorithm.kind".to_string(), alg["kind"].clone())]),
        environment_name: "windy".to_string(),
        environment: serde_json::from_value(json!({"kind": "windy_gridworld"})).unwrap(),
        algorithm: serde_json::from_value(alg).unwrap(),
        policy: needs_policy.then(|| {
            serde_json::from_value(json!({"kind": "epsilon_greedy", "epsilon": 0.1})).unwrap()
        }),
        budget: Budget {
            timesteps: Some(timesteps),
            episodes: None,
            max_episode_length: None,
        },
        repetitions: reps,
        canonical: id.to_string(),
        agent: None,
        notes: vec![],
        stage: Default::default(),
    }
}

fn plan(configs: Vec<RunConfig>, smoothing: Smoothing, points: usize) -> Plan {
    Plan {
        suite: SuiteMeta {
            name: "t".into(),
            title: "T".into(),
            description: String::new(),
            seed: 1,
            digest: "ab".into(),
            file: "suites/t.yaml".into(),
            overrides: vec!["seed=2".into()],
            notes: vec![],
        },
        report: ReportOptions {
            smoothing: smoothing.clone(),
            final_fraction: 0.1,
            points,
            templates: None,
            statistics: Default::default(),
        },
        experiments: vec![PlannedExperiment {
            adaptive: None,
            id: "e".into(),
            title: "E".into(),
            description: String::new(),
            swept: vec!["algorithm.kind".into()],
            fixed: BTreeMap::new(),
            figures: vec![],
            smoothing,
            indicators: vec![],
            evaluate: None,
            default_figure: None,
            rms_episodes: None,
            configs,
        }],
        checks: vec![],
    }
}

fn none() -> Smoothing {
    Smoothing {
        method: SmoothingMethod::None,
        window: 1,
        order: 0,
    }
}

fn learning(rewards: &[f64], ends: &[(u64, bool)]) -> Outcome {
    let mut rec = Recorder::new();
    let mut e = ends.iter().peekable();
    for (t, &r) in rewards.iter().enumerate() {
        rec.step(0, 0, r);
        if let Some(&&(end, term)) = e.peek()
            && end == t as u64 + 1
        {
            rec.end_episode(term);
            e.next();
        }
    }
    Outcome::Learning(rec.finish(vec![0.0; 4]))
}

fn ql() -> serde_json::Value {
    json!({"kind": "q_learning", "learning_rate": 0.25, "gamma": 1.0})
}

#[test]
fn plot_indices_cover_ends() {
    assert_eq!(plot_indices(5, 400), vec![0, 1, 2, 3, 4]);
    let v = plot_indices(50_000, 400);
    assert_eq!(v.len(), 400);
    assert_eq!((v[0], v[399]), (0, 49_999));
    assert!(v.windows(2).all(|w| w[0] < w[1]));
    assert!(plot_indices(0, 10).is_empty());
}

#[test]
fn metrics_and_curves_by_hand() {
    // Two repetitions of 10 steps; final segment = last 1 step (10%).
    let c = config("a", ql(), 10, 2);
    let p = plan(vec![c.clone()], none(), 400);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    let r0 = [-1.0, -1.0, 35.0, -1.0, -1.0, -1.0, -1.0, 35.0, -1.0, -1.0];
    let r1 = [-1.0, -1.0, -1.0, -1.0, 35.0, -1.0, -1.0, -1.0, -1.0, 35.0];
    acc.push(&learning(&r0, &[(3, true), (8, true)]));
    acc.push(&learning(&r1, &[(5, true), (10, true)]));
    let res = acc.finish();
    let m = res.metrics.as_ref().unwrap();
    // auc: rep0 = (70 - 8)/10 = 6.2, rep1 = 6.2.
    assert_eq!(m.per_repetition.auc, vec![6.2, 6.2]);
    assert_eq!(m.auc_mean, 6.2);
    // Zero variance: CI collapses onto the mean.
    assert_eq!(m.auc_ci95, Some([6.2, 6.2]));
    // final: last step: rep0 -1, rep1 35 -> mean 17, sd = sqrt(648) = 25.456,
    // half width = 12.706204736174694 * 25.4558 / sqrt 2 = 228.7116...
    assert_eq!(m.per_repetition.final_, vec![-1.0, 35.0]);
    assert_eq!(m.final_mean, 17.0);
    let h = 12.706204736174694 * 648f64.sqrt() / 2f64.sqrt();
    let ci = m.final_ci95.unwrap();
    assert!((ci[0] - (17.0 - h)).abs() < 1e-9 && (ci[1] - (17.0 + h)).abs() < 1e-9);
    assert_eq!(m.final_timesteps, 1);
    // episodes: 2 terminated each (the trailing partial episode of rep0 is truncated).
    assert_eq!(m.per_repetition.episodes, vec![2, 2]);
    assert_eq!(m.episodes_mean, 2.0);

    let reward = &res.curves[0];
    assert_eq!(reward.metric, CurveMetric::Reward);
    assert_eq!(reward.x, (1..=10).collect::<Vec<u64>>());
    assert_eq!(reward.mean[2], 17.0);
    assert_eq!(reward.mean[0], -1.0);
    assert_eq!(reward.ci_low[0], Some(-1.0));
    // The band 17 +- 228.7 is clamped to the possible range of the rewards, [-1, 35].
    assert_eq!(reward.ci_high[2], Some(35.0));
    assert_eq!(reward.ci_low[2], Some(-1.0));
    assert_eq!(reward.raw_mean, reward.mean);
    assert_eq!(reward.n, vec![2; 10]);

    let eps = &res.curves[1];
    assert_eq!(eps.metric, CurveMetric::Episodes);
    // By t=3: rep0 1, rep1 0; by t=5: 1 and 1; by t=10: 2 and 2.
    assert_eq!(eps.mean[2], 0.5);
    assert_eq!(eps.mean[4], 1.0);
    assert_eq!(eps.mean[9], 2.0);
}

#[test]
fn single_repetition_has_no_ci_and_json_has_no_nan() {
    let c = config("a", ql(), 4, 1);
    let p = plan(vec![c.clone()], none(), 400);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    acc.push(&learning(&[-1.0, -1.0, -1.0, 35.0], &[(4, true)]));
    let r = acc.finish();
    let m = r.metrics.as_ref().unwrap();
    assert_eq!(m.final_ci95, None);
    assert_eq!(m.auc_ci95, None);
    assert_eq!(m.final_mean, 35.0);
    assert_eq!(m.auc_mean, 8.0);
    let js = serde_json::to_string(&r).unwrap();
    assert!(!js.contains("NaN"));
    assert!(js.contains("\"final_ci95\":null"));
    assert!(r.curves[0].ci_low.iter().all(|c| c.is_none()));
}

#[test]
fn smoothed_curve_band_is_ci_of_smoothed_repetitions() {
    let sg = Smoothing {
        method: SmoothingMethod::SavitzkyGolay,
        window: 5,
        order: 1,
    };
    let c = config("a", ql(), 40, 3);
    let p = plan(vec![c.clone()], sg, 12);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    let reps: Vec<Vec<f64>> = (0..3)
        .map(|k| {
            (0..40)
                .map(|t| if (t + k) % 7 == 0 { 35.0 } else { -1.0 })
                .collect()
        })
        .collect();
    for r in &reps {
        acc.push(&learning(r, &[]));
    }
    let res = acc.finish();
    let curve = &res.curves[0];
    let idx = plot_indices(40, 12);
    assert_eq!(
        curve.x,
        idx.iter().map(|&i| i as u64 + 1).collect::<Vec<_>>()
    );
    // Each repetition's smoothed curve clamped to the range of its rewards, [-1, 35].
    let smoothed: Vec<Vec<f64>> = reps
        .iter()
        .map(|r| {
            let s = smoothing::savgol_filter(r, 5, 1).unwrap();
            s.into_iter().map(|v| v.clamp(-1.0, 35.0)).collect()
        })
        .collect();
    let means: Vec<f64> = (0..40)
        .map(|t| (reps[0][t] + reps[1][t] + reps[2][t]) / 3.0)
        .collect();
    let smoothed_mean = smoothing::savgol_filter(&means, 5, 1).unwrap();
    for (k, &i) in idx.iter().enumerate() {
        let vals: Vec<f64> = smoothed.iter().map(|s| s[i]).collect();
        let w = stats::summarize(&vals);
        let m = smoothed_mean[i].clamp(-1.0, 35.0);
        let h = w.ci95_half_width().unwrap();
        assert!((curve.mean[k] - m).abs() < 1e-9, "point {k}");
        assert!((curve.ci_low[k].unwrap() - (m - h).clamp(-1.0, 35.0)).abs() < 1e-9);
        assert!((curve.ci_high[k].unwrap() - (m + h).clamp(-1.0, 35.0)).abs() < 1e-9);
        assert!(curve.ci_low[k].unwrap() >= -1.0 && curve.ci_high[k].unwrap() <= 35.0);
        let raw = (reps[0][i] + reps[1][i] + reps[2][i]) / 3.0;
        assert!((curve.raw_mean[k] - raw).abs() < 1e-12);
    }
    assert_eq!(curve.smoothing.window, 5);
}

#[test]
fn savitzky_golay_edges_stay_in_the_range_of_the_rewards() {
    // Every reward -1 but for a spike at the start: the order-1 fit at the left edge
    // extrapolates a slope; the band must not leave [-1, 35] (the old band started at
    // -1.0117 where every reward was -1).
    let sg = Smoothing {
        method: SmoothingMethod::SavitzkyGolay,
        window: 11,
        order: 1,
    };
    let c = config("a", ql(), 60, 3);
    let p = plan(vec![c.clone()], sg, 60);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    for k in 0..3 {
        let r: Vec<f64> = (0..60)
            .map(|t| if t == 8 + k { 35.0 } else { -1.0 })
            .collect();
        acc.push(&learning(&r, &[]));
    }
    let res = acc.finish();
    let curve = &res.curves[0];
    let raw = smoothing::savgol_filter(&curve.raw_mean, 11, 1).unwrap();
    assert!(
        raw.iter().any(|&v| v < -1.0),
        "the unclamped filter leaves the range"
    );
    for k in 0..curve.x.len() {
        assert!((-1.0..=35.0).contains(&curve.mean[k]));
        assert!(
            curve.ci_low[k].unwrap() >= -1.0,
            "{k}: {:?}",
            curve.ci_low[k]
        );
        assert!(curve.ci_high[k].unwrap() <= 35.0);
    }
}

#[test]
fn rle_final_segment_spans_runs() {
    // 20 steps, final 2: the last two rewards come from different runs.
    let c = config("a", ql(), 20, 1);
    let p = plan(vec![c.clone()], none(), 400);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    let o = LearningOutcome {
        rewards: RewardRuns(vec![(-1.0, 18), (35.0, 1), (0.0, 1)]),
        episodes: vec![EpisodeRecord {
            end: 19,
            ret: 17.0,
            length: 19,
            terminated: true,
        }],
        q: vec![],
        indicators: vec![],
        rms: vec![],
        planning: None,
    };
    acc.push(&Outcome::Learning(o));
    let m = acc.finish().metrics.unwrap();
    assert_eq!(m.final_mean, 17.5);
    assert_eq!(m.auc_mean, (35.0 - 18.0) / 20.0);
}

fn dp_outcome(avg: f64) -> Outcome {
    Outcome::Dp(DpOutcome {
        n_actions: 4,
        sweeps: 3,
        final_delta: 0.0,
        converged: true,
        snapshots: vec![QSnapshot {
            sweep: 1,
            q: vec![0.0; 8],
        }],
        q: vec![1.0; 8],
        v_start: 20.0,
        q_start: vec![19.0, 20.0, 18.0, 17.0],
        greedy: vec![vec![1], vec![0, 1]],
        expected_return: Some(20.0),
        expected_length: Some(20.0 / avg),
        avg_reward_per_step: Some(avg),
        rollouts: RolloutEstimate {
            episodes: 100,
            steps: 1000,
            mean: avg + 0.01,
            ci_low: avg - 0.05,
            ci_high: avg + 0.07,
        },
    })
}

#[test]
fn assemble_ranks_and_references_dp() {
    let dp_c = config(
        "dp",
        json!({"kind": "q_value_iteration", "gamma": 1.0}),
        0,
        1,
    );
    let a = config("a", ql(), 10, 3);
    let b = config("b", ql(), 10, 3);
    let p = plan(vec![dp_c.clone(), a.clone(), b.clone()], none(), 400);
    let e = &p.experiments[0];
    let mut dacc = ConfigAccumulator::with_layout(&p, e, &dp_c, None);
    dacc.push(&dp_outcome(1.5));
    let dres = dacc.finish();
    let dp = dres.dp.as_ref().unwrap();
    assert_eq!(dp.snapshots.len(), 2, "final table appended");
    assert_eq!(dp.snapshots[1].sweep, 3);
    assert_eq!(dp.rollouts_agree, Some(true));
    assert_eq!(dp.avg_reward_per_step_rollouts, [1.51, 1.45, 1.57]);
    assert!(dres.metrics.is_none());

    let run = |c: &RunConfig, finals: [f64; 3]| {
        let mut acc = ConfigAccumulator::new(&p, e, c);
        for f in finals {
            let mut r = vec![0.0; 10];
            r[9] = f;
            acc.push(&learning(&r, &[]));
        }
        acc.finish()
    };
    let ra = run(&a, [0.1, 0.2, 0.3]);
    let rb = run(&b, [1.0, 1.1, 1.2]);
    let results = assemble(&p, vec![vec![dres, ra, rb]]);
    let ex = &results.experiments[0];
    let rank = ex.ranking.as_ref().unwrap();
    assert_eq!(rank.order, vec!["b", "a"]);
    assert_eq!(rank.best, "b");
    assert_eq!(rank.distinguishable, Some(true));
    // Equal variances 0.01, n 3: t = 0.9 / sqrt(0.02/3) = 11.0227, df = 4.
    assert!((rank.t.unwrap() - 0.9 / (0.02f64 / 3.0).sqrt()).abs() < 1e-9);
    assert!((rank.df.unwrap() - 4.0).abs() < 1e-9);
    let b_res = &ex.configs[2];
    assert_eq!(b_res.dp_reference.as_ref().unwrap().config, "dp");
    assert!((b_res.gap_to_optimum.unwrap() - (1.5 - 1.1)).abs() < 1e-12);
    assert_eq!(ex.figures.len(), 1, "default figure");
    assert_eq!(results.command, "rlsuite run suites/t.yaml --set seed=2");
    // Round trip through JSON.
    let js = serde_json::to_string(&results).unwrap();
    let back: Results = serde_json::from_str(&js).unwrap();
    for (c1, c2) in back.experiments[0]
        .configs
        .iter()
        .zip(&results.experiments[0].configs)
    {
        assert_eq!(c1.metrics, c2.metrics);
        assert_eq!(c1.curves, c2.curves);
        assert_eq!(c1.dp, c2.dp);
        assert_eq!(c1, c2);
    }
    assert_eq!(back, results);
}

#[test]
fn command_quotes_overrides() {
    assert_eq!(
        command_line(
            "my suite.yaml",
            &["report.points=10".into(), "a=b c".into()]
        ),
        "rlsuite run 'my suite.yaml' --set report.points=10 --set 'a=b c'"
    );
}

#[test]
fn full_size_configuration_is_fast() {
    // 50 repetitions of 50 000 steps with the course's smoothing (window 1001, order 1).
    let c = config("a", ql(), 50_000, 50);
    let p = plan(vec![c.clone()], Smoothing::default(), 400);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    let start = std::time::Instant::now();
    for k in 0..50u64 {
        let mut runs = Vec::new();
        let mut t = 0;
        while t < 50_000 {
            let len = (17 + (k + t) % 13).min(50_000 - t);
            runs.push((-1.0, len - 1));
            runs.push((35.0, 1));
            t += len;
        }
        acc.push(&Outcome::Learning(LearningOutcome {
            rewards: RewardRuns(runs),
            episodes: vec![],
            q: vec![],
            indicators: vec![],
            rms: vec![],
            planning: None,
        }));
    }
    let r = acc.finish();
    let elapsed = start.elapsed();
    assert_eq!(r.curves[0].x.len(), 400);
    assert_eq!(
        r.metrics.unwrap().per_repetition.timesteps,
        vec![50_000; 50]
    );
    // Generous bound (shared CI machines); typically well under a second.
    assert!(elapsed.as_secs_f64() < 20.0, "{elapsed:?}");
    eprintln!("50 x 50000 steps: {elapsed:?}");
}

#[test]
fn episode_budget_gives_return_curve() {
    let mut c = config("a", ql(), 0, 2);
    c.budget = Budget {
        timesteps: None,
        episodes: Some(3),
        max_episode_length: None,
    };
    let p = plan(vec![c.clone()], none(), 400);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    // rep0: episodes of 2, 1, 3 steps; rep1: 1, 1, 1 steps (shorter: 3 timesteps).
    acc.push(&learning(
        &[-1.0, 10.0, 10.0, -1.0, -1.0, 10.0],
        &[(2, true), (3, true), (6, true)],
    ));
    acc.push(&learning(
        &[10.0, 10.0, 10.0],
        &[(1, true), (2, true), (3, true)],
    ));
    let r = acc.finish();
    assert_eq!(r.episodes, Some(3));
    // Mean timesteps per repetition: (6 + 3) / 2 = 4.5, rounded.
    assert_eq!(r.timesteps, 5);
    let ret = r
        .curves
        .iter()
        .find(|c| c.metric == CurveMetric::Return)
        .unwrap();
    assert_eq!(ret.x, vec![1, 2, 3]);
    assert_eq!(ret.mean, vec![(9.0 + 10.0) / 2.0, 10.0, (8.0 + 10.0) / 2.0]);
    // The timestep axis is repetition 0's (6 steps); repetition 1 reaches 3 of them.
    let reward = &r.curves[0];
    assert_eq!(reward.x.len(), 6);
    assert_eq!(reward.n, vec![2, 2, 2, 1, 1, 1]);
    assert_eq!(reward.raw_mean[0], 4.5);
    assert_eq!(reward.raw_mean[5], 10.0);
    assert_eq!(r.metrics.unwrap().episodes_mean, 3.0);
}

#[test]
fn fewer_repetitions_rank_after_the_most() {
    // `few` has the highest mean but only 2 repetitions; the 3-repetition configurations
    // are ranked first and the best is chosen among them.
    let few = config("few", ql(), 10, 2);
    let a = config("a", ql(), 10, 3);
    let b = config("b", ql(), 10, 3);
    let p = plan(vec![few.clone(), a.clone(), b.clone()], none(), 400);
    let e = &p.experiments[0];
    let run = |c: &RunConfig, finals: &[f64]| {
        let mut acc = ConfigAccumulator::new(&p, e, c);
        for &f in finals {
            let mut r = vec![0.0; 10];
            r[9] = f;
            acc.push(&learning(&r, &[]));
        }
        acc.finish()
    };
    let results = assemble(
        &p,
        vec![vec![
            run(&few, &[5.0, 6.0]),
            run(&a, &[0.1, 0.2, 0.3]),
            run(&b, &[1.0, 1.1, 1.2]),
        ]],
    );
    let rank = results.experiments[0].ranking.as_ref().unwrap();
    assert_eq!(rank.order, vec!["b", "a", "few"]);
    assert_eq!(rank.best, "b");
    assert_eq!(rank.runner_up.as_deref(), Some("a"));
    assert!(
        rank.criterion.contains("3 repetitions"),
        "{}",
        rank.criterion
    );
}

/// An episode-budget configuration whose repetitions are given as episodes
/// `(return, length, terminated)`.
fn episodic(id: &str, n_eps: u64, reps: &[Vec<(f64, u64, bool)>], p: &Plan) -> ConfigResult {
    let mut c = config(id, ql(), 0, reps.len() as u32);
    c.budget = Budget {
        timesteps: None,
        episodes: Some(n_eps),
        max_episode_length: Some(10),
    };
    let mut acc = ConfigAccumulator::new(p, &p.experiments[0], &c);
    for eps in reps {
        let mut rec = Recorder::new();
        for &(ret, len, term) in eps {
            // The whole return on the last step of the episode.
            for t in 0..len {
                rec.step(0, 0, if t + 1 == len { ret } else { 0.0 });
            }
            rec.end_episode(term);
        }
        acc.push(&Outcome::Learning(rec.finish(vec![0.0; 4])));
    }
    acc.finish()
}

#[test]
fn episode_budgets_get_returns_lengths_and_truncations() {
    let p = plan(vec![], none(), 400);
    // 10 episodes, final fraction 0.1: the final segment is the last episode.
    let rep = |last: f64, trunc: usize| -> Vec<(f64, u64, bool)> {
        (0..10)
            .map(|i| {
                let ret = if i == 9 { last } else { -(i as f64) };
                (ret, 2 + (i % 2) as u64, i >= trunc)
            })
            .collect()
    };
    let r = episodic("a", 10, &[rep(5.0, 0), rep(7.0, 3)], &p);
    let m = r.metrics.as_ref().unwrap();
    let ret = m.returns.as_ref().unwrap();
    assert_eq!(ret.final_episodes, 1);
    assert_eq!(m.per_repetition.return_final, vec![5.0, 7.0]);
    assert_eq!(ret.final_mean, 6.0);
    // All episodes: (-(0 + ... + 8) + last) / 10.
    assert_eq!(m.per_repetition.return_all, vec![-3.1, -2.9]);
    assert!((ret.mean - -3.0).abs() < 1e-12);
    // Student-t: sd sqrt(2), t_{0.975,1} sqrt(2) / sqrt(2).
    let [lo, hi] = ret.final_ci95.unwrap();
    assert!(
        (hi - 6.0 - 12.706204736174694).abs() < 1e-9
            && (6.0 - lo - 12.706204736174694).abs() < 1e-9
    );
    // Lengths alternate 2, 3: mean 2.5.
    assert_eq!(m.per_repetition.episode_length, vec![2.5, 2.5]);
    assert_eq!(m.episode_length_mean, Some(2.5));
    // rep0: all 10 terminated; rep1: the first 3 truncated.
    assert_eq!(m.per_repetition.episodes, vec![10, 7]);
    assert_eq!(m.per_repetition.truncated, vec![0, 3]);
    assert_eq!(m.episodes_mean, 8.5);
    assert_eq!(m.truncated_mean, 1.5);
    // Timestep budgets have no returns.
    let c = config("b", ql(), 4, 1);
    let mut acc = ConfigAccumulator::new(&p, &p.experiments[0], &c);
    acc.push(&learning(&[-1.0, -1.0, 1.0, 1.0], &[(2, true)]));
    let b = acc.finish();
    let bm = b.metrics.unwrap();
    assert!(bm.returns.is_none() && bm.per_repetition.return_all.is_empty());
    assert_eq!(bm.per_repetition.truncated, vec![1]);
}

#[test]
fn bootstrap_intervals_are_selected_by_the_suite() {
    let mut p = plan(vec![], none(), 400);
    p.report.statistics.interval = crate::suite::model::IntervalMethod::Bootstrap;
    p.report.statistics.resamples = 500;
    let reps: Vec<Vec<(f64, u64, bool)>> = (0..8)
        .map(|k| vec![(k as f64, 2, true), ((k * k) as f64, 2, true)])
        .collect();
    let a = episodic("a", 2, &reps, &p);
    let b = episodic("a", 2, &reps, &p);
    let ra = a.metrics.as_ref().unwrap().returns.as_ref().unwrap();
    assert_eq!(
        ra.ci95,
        b.metrics.as_ref().unwrap().returns.as_ref().unwrap().ci95
    );
    let xs = &a.metrics.as_ref().unwrap().per_repetition.return_all;
    let want = bootstrap::mean_interval(
        xs,
        1,
        "e/a/return_all",
        500,
        crate::suite::model::BootstrapMethod::Bca,
    );
    assert_eq!(ra.ci95, want);
    assert_ne!(ra.ci95, stats::summarize(xs).ci95());
}

#[test]
fn rankings_of_episode_budgets_use_returns_and_say_tied_for_best() {
    let p = plan(vec![], none(), 400);
    let rep = |ret: f64| vec![(ret, 3, true); 4];
    // `a` and `b` overlap; `c` is far below both. Returns per repetition vary a little.
    let mk = |id: &str, base: f64| {
        let reps: Vec<_> = (0..6).map(|k| rep(base + (k % 3) as f64)).collect();
        episodic(id, 4, &reps, &p)
    };
    let results = vec![mk("c", -50.0), mk("a", -10.0), mk("b", -10.5)];
    let r = rank(&results, 1, "e", 200, false).unwrap();
    assert_eq!(r.metric, "return_final_mean");
    assert_eq!(r.order, vec!["a", "b", "c"]);
    assert_eq!(r.comparisons.len(), 2);
    let (b, c) = (&r.comparisons[0], &r.comparisons[1]);
    assert_eq!((b.config.as_str(), c.config.as_str()), ("b", "c"));
    assert_eq!(b.significant, Some(false));
    assert_eq!(c.significant, Some(true));
    // Holm: the smaller p is doubled, the larger kept (and at least the first).
    let (pb, pc) = (b.p_value.unwrap(), c.p_value.unwrap());
    assert!(pc < pb);
    assert!((c.p_holm.unwrap() - (2.0 * pc).min(1.0)).abs() < 1e-15);
    assert_eq!(b.p_holm.unwrap(), pb.max((2.0 * pc).min(1.0)));
    assert_eq!(r.tied_for_best, vec!["a", "b"]);
    assert_eq!(r.distinguishable, Some(false));
    assert_eq!(c.probability_of_improvement, Some(1.0));
    assert!((b.difference - 0.5).abs() < 1e-12);
}

fn check(metric: &str) -> CheckSpec {
    CheckSpec {
        name: "n".into(),
        experiment: "e".into(),
        config: BTreeMap::from([("algorithm.kind".to_string(), json!("a"))]),
        metric: Some(metric.into()),
        below: None,
        above: None,
        beats: None,
        rollouts_agree: None,
        significance: None,
        stage: Default::default(),
        points: 1.0,
        visibility: Default::default(),
    }
}

#[test]
fn checks_require_significance_and_read_interval_bounds() {
    let p = plan(vec![], none(), 400);
    let mk = |id: &str, rets: &[f64]| {
        let reps: Vec<_> = rets.iter().map(|&r| vec![(r, 2, true)]).collect();
        let mut c = episodic(id, 1, &reps, &p);
        c.params = BTreeMap::from([("algorithm.kind".to_string(), json!(id))]);
        c
    };
    let ex = ExperimentResult {
        id: "e".into(),
        title: String::new(),
        description: String::new(),
        swept: vec!["algorithm.kind".into()],
        fixed: BTreeMap::new(),
        figures: vec![],
        smoothing: none(),
        configs: vec![mk("a", &[1.0, 2.0, 3.0]), mk("b", &[0.0, 1.5, 2.5])],
        ranking: None,
        evaluation: None,
        aggregates: vec![],
        adaptive: None,
    };
    let exps = [ex];
    let beats = |level: Option<f64>| {
        let mut c = check("return_mean");
        c.beats = Some(BTreeMap::from([("algorithm.kind".to_string(), json!("b"))]));
        c.significance = level;
        checks::evaluate(&[c], &exps, false).remove(0)
    };
    // Higher mean (2 > 1.33), but far from significant with three repetitions each.
    let plain = beats(None);
    assert!(plain.passed, "{}", plain.detail);
    let sig = beats(Some(0.05));
    assert!(!sig.passed);
    assert!(
        sig.detail
            .contains("Welch's two-sided t-test on 3 and 3 repetitions"),
        "{}",
        sig.detail
    );
    assert!(sig.detail.contains("95% CI ["), "{}", sig.detail);
    // An interval bound: the lower end of a's CI is below 0 (mean 2, t-interval half
    // width 4.303 * 1 / sqrt 3 = 2.48).
    let mut low = check("return_ci95_low");
    low.above = Some(0.0);
    let r = checks::evaluate(&[low], &exps, false).remove(0);
    assert!(
        !r.passed && r.detail.starts_with("return_ci95_low = -0.48"),
        "{}",
        r.detail
    );
    // One-sample significance against a bound: mean 2, sd 1, n 3 (scipy's
    // ttest_1samp(alternative="greater"): p = 0.0608 against 0.5, 0.0371 against 0).
    let above = |bound: f64| {
        let mut c = check("return_mean");
        c.above = Some(bound);
        c.significance = Some(0.05);
        checks::evaluate(&[c], &exps, false).remove(0)
    };
    let r = above(0.5);
    assert!(!r.passed && r.detail.contains("p = 0.0608"), "{}", r.detail);
    let r = above(0.0);
    assert!(r.passed && r.detail.contains("p = 0.0371"), "{}", r.detail);
    assert!(r.detail.contains("one-sided one-sample t-test"));
    // Form problems: a metric without per-repetition values, a level out of range.
    let mut bad = check("final_ci95_low");
    bad.above = Some(0.0);
    bad.significance = Some(0.7);
    let probs = checks::form_problems(&bad);
    assert_eq!(probs.len(), 2, "{probs:?}");
}

#[test]
fn evaluation_selects_the_highest_among_the_most_repetitions_first_on_ties() {
    let p = plan(vec![], none(), 400);
    let mk = |id: &str, rets: &[f64]| {
        let reps: Vec<_> = rets.iter().map(|&r| vec![(r, 2, true)]).collect();
        episodic(id, 1, &reps, &p)
    };
    // `few` is highest but has fewer repetitions; `b` and `c` tie at the top.
    let results = vec![
        mk("a", &[1.0, 2.0, 3.0]),
        mk("few", &[9.0, 9.0]),
        mk("b", &[4.0, 5.0, 6.0]),
        mk("c", &[6.0, 5.0, 4.0]),
    ];
    let pick = |m: &str| crate::analysis::evaluation::select(&results, m).map(|i| &results[i].id);
    assert_eq!(pick("return_final_mean").map(String::as_str), Some("b"));
    assert_eq!(pick("return_mean").map(String::as_str), Some("b"));
    let r = rank(&results, 1, "e", 200, false).unwrap();
    assert_eq!(Some(&r.best), pick("return_final_mean"));
    // A metric no configuration has: nothing selected, and the evaluation says why.
    assert_eq!(pick("no_such_metric"), None);
    let spec = crate::suite::model::EvaluateSpec {
        select_by: "return_final_mean".into(),
        repetitions: 5,
    };
    let ev = crate::analysis::evaluation::evaluation(&spec, &results, None);
    assert_eq!(ev.selected.as_deref(), Some("b"));
    assert_eq!(ev.candidates, 3);
    assert_eq!(ev.tuning_value, Some(5.0));
    assert!(ev.note.unwrap().contains("not run"));
    let none = crate::analysis::evaluation::evaluation(&spec, &[], None);
    assert_eq!(none.selected, None);
    assert!(none.note.unwrap().contains("none was selected"));
}
