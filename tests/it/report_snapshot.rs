//! End-to-end report test: a small hand-built plan and synthetic outcomes go through
//! `ConfigAccumulator`, `assemble` and `write_outputs`; the Markdown report and
//! `results.json` are snapshotted, and the outputs are checked for determinism.

use rlsuite::analysis::{ConfigAccumulator, Results, assemble};
use rlsuite::report::{render_from_dir, write_outputs};
use rlsuite::run::algo::Budget;
use rlsuite::run::env::Layout;
use rlsuite::run::outcome::{DpOutcome, Outcome, QSnapshot, Recorder, RolloutEstimate};
use rlsuite::suite::model::{
    CheckSpec, CurveMetric, FigureSpec, ReportOptions, Smoothing, SmoothingMethod,
};
use rlsuite::suite::plan::{Plan, PlannedExperiment, RunConfig, SuiteMeta};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::Path;

const T: u64 = 200;

fn env() -> rlsuite::run::env::EnvSpec {
    serde_json::from_value(json!({"kind": "windy_gridworld"})).unwrap()
}

fn learner(alpha: f64, reps: u32) -> RunConfig {
    let params: BTreeMap<String, Value> = [
        ("algorithm.kind", json!("q_learning")),
        ("algorithm.learning_rate", json!(alpha)),
        ("algorithm.gamma", json!(1.0)),
        ("policy.kind", json!("epsilon_greedy")),
        ("policy.epsilon", json!(0.1)),
        ("repetitions", json!(reps)),
        ("timesteps", json!(T)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    RunConfig {
        id: format!("ql-a{alpha}-r{reps}"),
        label: format!("q_learning, epsilon_greedy epsilon=0.1, alpha={alpha}, repetitions={reps}"),
        params,
        environment_name: "windy".into(),
        environment: env(),
        algorithm: serde_json::from_value(
            json!({"kind": "q_learning", "learning_rate": alpha, "gamma": 1.0}),
        )
        .unwrap(),
        policy: Some(
            serde_json::from_value(json!({"kind": "epsilon_greedy", "epsilon": 0.1})).unwrap(),
        ),
        budget: Budget {
            timesteps: Some(T),
            episodes: None,
            max_episode_length: None,
        },
        repetitions: reps,
        canonical: format!("ql-a{alpha}"),
        agent: None,
        notes: vec![],
        stage: Default::default(),
    }
}

fn dp_config() -> RunConfig {
    RunConfig {
        id: "qvi".into(),
        label: "q_value_iteration".into(),
        params: BTreeMap::from([("algorithm.kind".to_string(), json!("q_value_iteration"))]),
        environment_name: "windy".into(),
        environment: env(),
        algorithm: serde_json::from_value(json!({"kind": "q_value_iteration"})).unwrap(),
        policy: None,
        budget: Budget {
            timesteps: None,
            episodes: None,
            max_episode_length: None,
        },
        repetitions: 1,
        canonical: "qvi".into(),
        agent: None,
        notes: vec![],
        stage: Default::default(),
    }
}

fn plan() -> Plan {
    let smoothing = Smoothing {
        method: SmoothingMethod::SavitzkyGolay,
        window: 21,
        order: 1,
    };
    let learners = vec![
        learner(0.1, 2),
        learner(0.5, 2),
        learner(0.1, 3),
        learner(0.5, 3),
    ];
    Plan {
        suite: SuiteMeta {
            name: "mini".into(),
            title: "Mini suite".into(),
            description: "A *small* suite for the snapshot test.".into(),
            seed: 7,
            digest: "0123456789abcdef".into(),
            file: "suites/mini.yaml".into(),
            overrides: vec!["report.points=12".into()],
            notes: vec![],
        },
        report: ReportOptions {
            smoothing: smoothing.clone(),
            final_fraction: 0.1,
            points: 12,
            templates: None,
            statistics: Default::default(),
        },
        experiments: vec![
            PlannedExperiment {
                id: "dp".into(),
                title: "Dynamic programming".into(),
                description: "Q-value iteration on a 3 x 2 grid.".into(),
                swept: vec![],
                fixed: BTreeMap::from([
                    ("algorithm.kind".to_string(), json!("q_value_iteration")),
                    ("algorithm.threshold".to_string(), json!(0.001)),
                ]),
                figures: vec![],
                smoothing: smoothing.clone(),
                indicators: vec![],
                evaluate: None,
                default_figure: None,
                rms_episodes: None,
                adaptive: None,
                configs: vec![dp_config()],
            },
            PlannedExperiment {
                id: "explore".into(),
                title: "Learning rates".into(),
                description: "Two learning rates, 2 and 3 repetitions.".into(),
                swept: vec!["algorithm.learning_rate".into(), "repetitions".into()],
                fixed: BTreeMap::from([
                    ("algorithm.kind".to_string(), json!("q_learning")),
                    ("policy.epsilon".to_string(), json!(0.1)),
                    ("timesteps".to_string(), json!(T)),
                    ("environment.kind".to_string(), json!("windy_gridworld")),
                    ("environment.wind_probability".to_string(), json!(0.8)),
                ]),
                figures: vec![
                    FigureSpec {
                        title: Some("Learning curves by repetitions".into()),
                        facet: Some("repetitions".into()),
                        filter: BTreeMap::new(),
                        metric: CurveMetric::Reward,
                        sensitivity: None,
                        ..Default::default()
                    },
                    FigureSpec {
                        title: None,
                        facet: None,
                        filter: BTreeMap::from([("repetitions".to_string(), json!(3))]),
                        metric: CurveMetric::Episodes,
                        sensitivity: None,
                        ..Default::default()
                    },
                ],
                smoothing,
                indicators: vec![],
                configs: learners,
                evaluate: None,
                default_figure: None,
                rms_episodes: None,
                adaptive: None,
            },
        ],
        checks: vec![
            CheckSpec {
                name: "alpha 0.5 beats alpha 0.1 (3 repetitions)".into(),
                experiment: "explore".into(),
                config: BTreeMap::from([
                    ("algorithm.learning_rate".to_string(), json!(0.5)),
                    ("repetitions".to_string(), json!(3)),
                ]),
                metric: Some("final_mean".into()),
                below: None,
                above: None,
                beats: Some(BTreeMap::from([
                    ("algorithm.learning_rate".to_string(), json!(0.1)),
                    ("repetitions".to_string(), json!(3)),
                ])),
                rollouts_agree: None,
                significance: None,
                stage: Default::default(),
                points: 1.0,
                visibility: Default::default(),
            },
            CheckSpec {
                name: "DP optimum agrees with the rollouts".into(),
                experiment: "dp".into(),
                config: BTreeMap::new(),
                metric: None,
                below: None,
                above: None,
                beats: None,
                rollouts_agree: Some(true),
                significance: None,
                stage: Default::default(),
                points: 1.0,
                visibility: Default::default(),
            },
        ],
    }
}

/// A 3 x 2 grid: states s = x * 2 + y, start (0,0), goal (2,0), wind 0 1 0.
fn layout() -> Layout {
    Layout {
        width: 3,
        height: 2,
        cells: (0..3).flat_map(|x| (0..2).map(move |y| (x, y))).collect(),
        start: (0, 0),
        goals: vec![((2, 0), 10.0)],
        walls: vec![],
        cliffs: vec![],
        holes: false,
        wind: vec![0, 1, 0],
        actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
    }
}

fn dp_outcome() -> Outcome {
    let mut q = vec![0.0; 6 * 4];
    // Right is best everywhere but in the goal (state 4).
    for s in 0..6 {
        if s == 4 {
            continue;
        }
        for a in 0..4 {
            q[s * 4 + a] = if a == 1 { 8.0 } else { 6.5 };
        }
    }
    Outcome::Dp(DpOutcome {
        n_actions: 4,
        sweeps: 4,
        final_delta: 0.0004,
        converged: true,
        snapshots: vec![
            QSnapshot {
                sweep: 1,
                q: vec![0.0; 24],
            },
            QSnapshot {
                sweep: 2,
                q: q.iter().map(|v| v / 2.0).collect(),
            },
        ],
        q,
        v_start: 8.0,
        q_start: vec![6.5, 8.0, 6.5, 6.5],
        greedy: (0..6)
            .map(|s| if s == 4 { vec![0, 1, 2, 3] } else { vec![1] })
            .collect(),
        expected_return: Some(8.0),
        expected_length: Some(3.0),
        avg_reward_per_step: Some(8.0 / 3.0),
        rollouts: RolloutEstimate {
            episodes: 1000,
            steps: 3010,
            mean: 2.65,
            ci_low: 2.6,
            ci_high: 2.7,
        },
    })
}

/// Repetition `k` of the learner with learning rate `alpha`: episodes of varying length
/// (shorter with alpha 0.5), rewards -1 per step and +10 on the step entering the goal.
fn learning_outcome(alpha: f64, k: u32) -> Outcome {
    let mut rec = Recorder::new();
    let mut ep = 0u64;
    let base = if alpha > 0.3 { 4 } else { 7 };
    while rec.timesteps() < T {
        // A fixed hash of (k, ep) makes the lengths vary between repetitions.
        let h = ((k as u64 + 1) * 2_654_435_761 + ep * 40_503 + base * 97) % 1_000_003;
        let len = base + h % 6 + 6u64.saturating_sub(ep);
        let mut reached = false;
        for i in 0..len {
            if rec.timesteps() == T {
                break;
            }
            reached = i + 1 == len;
            rec.step(0, 0, if reached { 10.0 } else { -1.0 });
        }
        rec.end_episode(reached);
        ep += 1;
    }
    Outcome::Learning(rec.finish(vec![0.0; 4]))
}

fn results() -> Results {
    let p = plan();
    let mut all = Vec::new();
    for e in &p.experiments {
        let mut res = Vec::new();
        for c in &e.configs {
            if c.id == "qvi" {
                let mut acc = ConfigAccumulator::with_layout(&p, e, c, Some(layout()));
                acc.push(&dp_outcome());
                res.push(acc.finish());
            } else {
                let alpha = c.params["algorithm.learning_rate"].as_f64().unwrap();
                let mut acc = ConfigAccumulator::new(&p, e, c);
                for k in 0..c.repetitions {
                    acc.push(&learning_outcome(alpha, k));
                }
                res.push(acc.finish());
            }
        }
        all.push(res);
    }
    assemble(&p, all)
}

fn rel(dir: &Path, paths: &[std::path::PathBuf]) -> Vec<String> {
    paths
        .iter()
        .map(|p| p.strip_prefix(dir).unwrap().to_string_lossy().into_owned())
        .collect()
}

/// Tags balance (void elements aside) and attribute quotes pair up.
fn assert_balanced(html: &str) {
    let void = ["meta", "br", "img", "hr", "input", "link", "!DOCTYPE"];
    let mut stack: Vec<String> = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let j = rest.find('>').expect("unclosed tag");
        let tag = &rest[..j];
        assert_eq!(tag.matches('"').count() % 2, 0, "quotes in <{tag}>");
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
        } else if !tag.ends_with('/') {
            let name = tag.split_whitespace().next().unwrap().to_string();
            if !void.contains(&name.as_str()) {
                stack.push(name);
            }
        }
        rest = &rest[j + 1..];
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

#[test]
fn report_snapshot() {
    let r = results();
    let d = tempfile::tempdir().unwrap();
    let written = write_outputs(&r, d.path(), None).unwrap();
    if let Ok(keep) = std::env::var("RLSUITE_KEEP_REPORT") {
        // For looking at the outputs by hand.
        write_outputs(&r, Path::new(&keep), None).unwrap();
    }
    assert_eq!(
        rel(d.path(), &written),
        vec![
            "results.json",
            "curves.csv",
            "figures/dp-c1-policy.svg",
            "figures/dp-c1-q-sweep1.svg",
            "figures/dp-c1-q-sweep2.svg",
            "figures/dp-c1-q-sweep4.svg",
            "figures/explore-1.svg",
            "figures/explore-2.svg",
            "report.md",
            "report.html",
        ]
    );
    let md = read(d.path(), "report.md");
    insta::assert_snapshot!("report_md", md);
    let json: Value = serde_json::from_str(&read(d.path(), "results.json")).unwrap();
    insta::assert_json_snapshot!("results_json", json);

    // The results.json contract.
    let ex = &json["experiments"][1];
    let best = &ex["configs"][1];
    assert_eq!(best["params"]["algorithm.learning_rate"], json!(0.5));
    for key in [
        "final_mean",
        "final_ci95",
        "auc_mean",
        "auc_ci95",
        "episodes_mean",
    ] {
        assert!(best["metrics"].get(key).is_some(), "{key}");
    }
    let dp = &json["experiments"][0]["configs"][0]["dp"];
    assert_eq!(dp["sweeps"], json!(4));
    assert_eq!(dp["q_start"], json!([6.5, 8.0, 6.5, 6.5]));
    assert_eq!(dp["avg_reward_per_step_rollouts"], json!([2.65, 2.6, 2.7]));
    assert_eq!(
        best["dp_reference"]["avg_reward_per_step"]
            .as_f64()
            .unwrap(),
        8.0 / 3.0
    );

    // Markdown facts.
    assert!(md.contains("rlsuite run suites/mini.yaml --set report.points=12"));
    assert!(md.contains("![Learning curves by repetitions](figures/explore-1.svg)"));
    // The lead of the highest is not significant: no "(best)", but tied for best.
    assert!(!md.contains("(best)"));
    assert!(md.contains("are **tied for best**"));
    assert!(md.contains("Welch's two-sample t-test"));
    assert!(md.contains("| V*(start) | 8.000 |"));
    assert!(md.contains("2 of 2 checks passed."));
    assert!(
        md.contains("| `environment` | fixed | windy: windy_gridworld (wind_probability=0.8) |")
    );
    assert!(md.contains("| optimal average reward per timestep, exact | 2.667 |"));
    // The contents list names every section, as in the HTML.
    assert!(md.contains(
        "- [Checks](#checks)\n- [Metrics](#metrics)\n- [Reproducibility](#reproducibility)\n"
    ));
    // Labels in the one readable style: the algorithm, the policy, the swept parameters.
    // (Nothing is marked best here: the lead is not significant, see above.)
    assert!(
        md.contains("| Q-learning, ε-greedy, α = 0.5, repetitions = 3 |"),
        "{md}"
    );

    // HTML: self-contained, inline figures, table of contents.
    let html = read(d.path(), "report.html");
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert_balanced(&html);
    assert_eq!(html.matches("<svg").count(), 6);
    assert!(!html.contains("src=") && !html.contains("href=\"http") && !html.contains("@import"));
    assert!(html.contains("<a href=\"#exp-explore\">Learning rates</a>"));
    assert!(!html.contains("<tr class=\"best\">"));
    assert!(html.contains("<strong>tied for best</strong>"));
    // Interval cells never wrap; tables scroll in their own box.
    assert!(html.contains("<td class=\"ci\">["));
    assert!(html.contains("<div class=\"scroll\">\n<table class=\"summary\">"));
    // Every figure fits the Markdown view's width, with text of 11 px or more.
    for f in written
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
    {
        let svg = std::fs::read_to_string(f).unwrap();
        let w: f64 = svg
            .split("width=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(w <= 880.0, "{}: {w}", f.display());
        for fs in svg.split("font-size=\"").skip(1) {
            let v: f64 = fs.split('"').next().unwrap().parse().unwrap();
            assert!(v >= 11.0, "{}: font-size {v}", f.display());
        }
    }

    // CSV: tidy, union of swept parameters.
    let csv = read(d.path(), "curves.csv");
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "experiment,config,algorithm.learning_rate,repetitions,metric,x,mean,ci_low,ci_high,raw_mean,n"
    );
    // 4 learners x (reward + episodes) x 12 points.
    assert_eq!(csv.lines().count(), 1 + 4 * 2 * 12);

    // No absolute paths or dates anywhere.
    let tmp = d.path().to_string_lossy().into_owned();
    for f in &written {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            !text.contains(&tmp),
            "{} contains the output path",
            f.display()
        );
        assert!(!text.contains("NaN"));
    }

    // Deterministic: a second run and a re-render from results.json give identical bytes.
    let d2 = tempfile::tempdir().unwrap();
    let w2 = write_outputs(&results(), d2.path(), None).unwrap();
    let w3 = render_from_dir(d.path(), None).unwrap();
    assert_eq!(rel(d.path(), &written), rel(d2.path(), &w2));
    assert_eq!(rel(d.path(), &written), rel(d.path(), &w3));
    for name in rel(d.path(), &written) {
        assert_eq!(read(d.path(), &name), read(d2.path(), &name), "{name}");
    }
    assert_eq!(read(d.path(), "report.md"), md);
}

#[test]
fn templates_folder_overrides_by_name() {
    let r = results();
    let t = tempfile::tempdir().unwrap();
    std::fs::write(
        t.path().join("_summary_table.md.tera"),
        "{% for r in e.summary %}* {{ r.label }}: {{ r.final_mean }}\n{% endfor %}",
    )
    .unwrap();
    let d = tempfile::tempdir().unwrap();
    write_outputs(&r, d.path(), Some(t.path())).unwrap();
    let md = read(d.path(), "report.md");
    assert!(
        md.contains("* Q-learning, ε-greedy, α = 0.5, repetitions = 3: "),
        "{md}"
    );
    assert!(!md.contains("| rank | configuration |"));
    // The rest is the built-in template.
    assert!(md.contains("## Reproducibility"));

    std::fs::write(t.path().join("report.md.tera"), "{% if %}").unwrap();
    let e = write_outputs(&r, d.path(), Some(t.path())).unwrap_err();
    assert_eq!(e.exit_code(), rlsuite::error::EXIT_INVALID);
}

/// Everything the suite supplies reaches report.md escaped: no raw HTML passes, neither
/// from titles, names and labels nor from a description (which stays Markdown).
#[test]
fn suite_text_cannot_inject_html_into_the_reports() {
    let mut r = results();
    let evil = "<script>alert(1)</script><img src=x onerror=alert(2)>";
    r.title = format!("Title {evil}");
    r.description = format!("Intro *ok* {evil}\n\n<div onclick=x>raw block</div>");
    r.file = "suites/`evil`.yaml".into();
    r.command = "rlsuite run x\n```\n<b>out</b>".into();
    for e in &mut r.experiments {
        e.title = format!("Exp {evil} [link](javascript:alert(3))");
        e.description = format!("Desc {evil}");
        for c in &mut e.configs {
            c.label = format!("{} {evil}", c.label);
            c.environment = format!("env {evil}");
        }
    }
    for c in &mut r.checks {
        c.name = format!("check {evil}");
        c.detail = format!("detail {evil}");
    }
    let d = tempfile::tempdir().unwrap();
    write_outputs(&r, d.path(), None).unwrap();
    let md = read(d.path(), "report.md");
    // Outside code (fenced blocks and spans, which GitHub shows literally), no tag opens.
    let mut fence: Option<usize> = None;
    for line in md.lines() {
        let ticks = line.chars().take_while(|&c| c == '`').count();
        match fence {
            Some(n) if ticks >= n && line.trim_end().len() == ticks => fence = None,
            Some(_) => {}
            None if ticks >= 3 => fence = Some(ticks),
            None => {}
        }
        if fence.is_some() || ticks >= 3 {
            continue;
        }
        let outside: String = line.split('`').step_by(2).collect();
        for tag in ["<script", "<img", "<div", "<b>"] {
            assert!(!outside.contains(tag), "raw HTML in report.md: {line}");
        }
        assert!(
            !outside.replace("\\](", "").contains("](javascript:"),
            "link injected: {line}"
        );
    }
    assert!(md.contains("&lt;script>") || md.contains("&lt;script&gt;"));
    assert!(md.contains("*ok*"), "the description stays Markdown");
    let html = read(d.path(), "report.html");
    for tag in ["<script", "<img", "<div onclick"] {
        assert!(!html.contains(tag), "raw HTML in report.html: {tag}");
    }
    for f in std::fs::read_dir(d.path().join("figures")).unwrap() {
        let svg = std::fs::read_to_string(f.unwrap().path()).unwrap();
        assert!(!svg.contains("<script") && !svg.contains("<img"));
    }
}

/// The assignment's report.html, re-rendered from its committed results, weighs less
/// than 600 KB (it was 1.25 MB with absolute two-decimal coordinates and every point;
/// 405 KB before the two learned policies and Q-grids of about 55 KB each were added).
#[test]
fn assignment_report_weighs_under_600_kb() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/assignment1/results.json");
    if !committed.is_file() {
        println!("skipped: no reports/assignment1/results.json");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(&committed, d.path().join("results.json")).unwrap();
    render_from_dir(d.path(), None).unwrap();
    let html = std::fs::metadata(d.path().join("report.html"))
        .unwrap()
        .len();
    assert!(html < 600_000, "report.html is {html} bytes");
}
