//! Taxi's and Blackjack's policies drawn as panels (`src/report/svg/policy_panels.rs`):
//! the DP optimum's figures hold what the rules say the optimal policy is, independently
//! of the code that draws them, and `learned_policy` figures work on both.

use crate::common::rlsuite;
use std::path::Path;

const SUITE: &str = r#"name: panels
seed: 5
environments:
  taxi: { kind: taxi }
  blackjack: { kind: blackjack }
  lake: { kind: frozen_lake }
experiments:
  - id: optimum
    algorithm: { kind: q_value_iteration, gamma: 1.0, threshold: 0.000000000001, max_sweeps: 10000 }
    grid:
      environment: [taxi, blackjack]
  - id: taxi
    environment: taxi
    algorithm: { kind: q_learning, learning_rate: 0.1, gamma: 0.99 }
    policy: { kind: epsilon_greedy, epsilon: 0.1 }
    timesteps: 20000
    repetitions: 2
    figures:
      - learned_policy: true
  - id: blackjack
    environment: blackjack
    algorithm: { kind: monte_carlo, learning_rate: sample_average, gamma: 1.0 }
    policy: { kind: epsilon_greedy, epsilon: 0.1 }
    timesteps: 20000
    repetitions: 2
    figures:
      - learned_policy: true
"#;

fn run(dir: &Path) -> std::path::PathBuf {
    std::fs::write(dir.join("panels.yaml"), SUITE).unwrap();
    let o = rlsuite(dir, &["run", "panels.yaml", "--out", "out", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir.join("out")
}

/// How many `<text>` elements read exactly `t`.
fn texts(svg: &str, t: &str) -> usize {
    svg.matches(&format!(">{t}</text>")).count()
}

#[test]
fn optimal_policies_are_drawn_as_the_rules_say() {
    let d = tempfile::tempdir().unwrap();
    let out = run(d.path());
    let fig = |name: &str| std::fs::read_to_string(out.join("figures").join(name)).unwrap();

    // Taxi: one panel per passenger location and destination (4 x 4), each with the four
    // depots and the map's 6 walls. The optimal policy picks the passenger up exactly
    // where it waits (12 panels with the passenger at a depot) and drops it off exactly
    // at the destination (4 panels with it in the taxi): an illegal pickup or drop-off
    // costs -10 and changes nothing, so it is never optimal anywhere else.
    let taxi = fig("optimum-c1-policy.svg");
    for depot in ["R", "G", "Y", "B"] {
        assert_eq!(texts(&taxi, depot), 16, "{depot}");
    }
    assert_eq!(taxi.matches(r#"stroke-width="3""#).count(), 16 * 6);
    assert_eq!(texts(&taxi, "P"), 12);
    assert_eq!(texts(&taxi, "D"), 4);
    assert_eq!(texts(&taxi, "in the taxi, to G"), 1);
    assert_eq!(texts(&taxi, "at Y, to B"), 1);

    // Blackjack: Sutton & Barto's Figure 5.2. Without a usable ace stick on 17 or more,
    // on 13-16 against 2-6 and on 12 against 4-6 (sums 4-21: 50 + 20 + 3 cells of 180);
    // with one stick on 19 or more and on 18 against 2-8 (sums 12-21: 30 + 7 of 100).
    let bj = fig("optimum-c2-policy.svg");
    assert_eq!(texts(&bj, "S"), 73 + 37);
    assert_eq!(texts(&bj, "H"), 180 + 100 - 73 - 37);
    assert_eq!(texts(&bj, "no usable ace"), 1);
    assert_eq!(texts(&bj, "usable ace"), 1);
    // The dealer's cards across, A first; the player's sums up.
    assert_eq!(texts(&bj, "A"), 2);
    assert_eq!(texts(&bj, "4"), 2 + 1);

    // results.json keeps the drawing beside the DP result, not for a gridworld's.
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let configs = &r["experiments"][0]["configs"];
    assert_eq!(
        configs[0]["dp"]["panels"]["panels"]
            .as_array()
            .unwrap()
            .len(),
        16
    );
    assert_eq!(
        configs[1]["dp"]["panels"]["panels"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    assert!(configs[0]["dp"]["layout"].is_null());

    // The learned policies are drawn the same way, and the reports show every figure.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for f in [
        "optimum-c1-policy.svg",
        "optimum-c2-policy.svg",
        "taxi-2-c1-learned-policy.svg",
        "blackjack-2-c1-learned-policy.svg",
    ] {
        assert!(out.join("figures").join(f).is_file(), "{f}");
        assert!(md.contains(&format!("figures/{f}")), "{f} in report.md");
    }
    let learned = fig("taxi-2-c1-learned-policy.svg");
    assert_eq!(texts(&learned, "R"), 16);
    assert!(html.contains("greedy policy learned in repetition 1"));
}

#[test]
fn a_learned_policy_figure_needs_a_drawable_environment() {
    // A random MDP has neither a grid nor panels: the figure is refused, located.
    let d = tempfile::tempdir().unwrap();
    let suite = "name: nodraw\nseed: 1\nenvironments:\n  m: { kind: random_mdp, n_states: 5, n_actions: 2, branching: 2 }\nexperiments:\n  - id: e\n    environment: m\n    algorithm: { kind: q_learning, learning_rate: 0.1, gamma: 0.9 }\n    policy: { kind: epsilon_greedy, epsilon: 0.1 }\n    timesteps: 100\n    figures:\n      - learned_policy: true\n";
    std::fs::write(d.path().join("s.yaml"), suite).unwrap();
    let o = rlsuite(d.path(), &["validate", "s.yaml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("s.yaml:") && err.contains("experiments[0].figures[0]"),
        "{err}"
    );
    assert!(err.contains("taxi, blackjack"), "{err}");
}

#[test]
fn a_forged_drawing_in_results_json_is_not_drawn_and_does_not_stall_the_report() {
    // `rlsuite report` reads results.json back: a drawing it holds may be anything. Each
    // forgery below would make the figure enormous (or its drawing endless); the report
    // leaves the figure out and finishes.
    let d = tempfile::tempdir().unwrap();
    let out = run(d.path());
    let path = out.join("results.json");
    let original: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let huge = serde_json::json!(1u64 << 60);
    type Forgery<'a> = Box<dyn Fn(&mut serde_json::Value) + 'a>;
    let forgeries: Vec<(&str, Forgery)> = vec![
        ("a huge grid", Box::new(|p| p["width"] = huge.clone())),
        (
            "cells far out on a huge grid",
            Box::new(|p| {
                p["height"] = huge.clone();
                p["panels"][0]["cells"][0][0] = serde_json::json!([0, 1u64 << 59]);
            }),
        ),
        (
            "too many panels",
            Box::new(|p| {
                let one = p["panels"][0].clone();
                p["panels"] = serde_json::Value::Array(vec![one; 10_000]);
            }),
        ),
        (
            "no panels",
            Box::new(|p| p["panels"] = serde_json::json!([])),
        ),
        (
            "a long letter",
            Box::new(|p| p["actions"][4]["letter"] = serde_json::json!("P".repeat(100_000))),
        ),
        (
            "many labels",
            Box::new(|p| {
                let l = p["labels"][0].clone();
                p["labels"] = serde_json::Value::Array(vec![l; 100_000]);
            }),
        ),
    ];
    let figure = out.join("figures/optimum-c1-policy.svg");
    for (what, forge) in &forgeries {
        let mut r = original.clone();
        forge(&mut r["experiments"][0]["configs"][0]["dp"]["panels"]);
        std::fs::write(&path, serde_json::to_vec(&r).unwrap()).unwrap();
        let o = rlsuite(d.path(), &["report", "out", "--force"]);
        assert!(
            o.status.success(),
            "{what}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!figure.exists(), "{what}: the figure is drawn");
        // Blackjack's drawing is untouched and still drawn.
        assert!(
            out.join("figures/optimum-c2-policy.svg").is_file(),
            "{what}"
        );
    }
}
