//! Small errors a newcomer hits (issue 24), each a class with several cases:
//! whole-number floats where integers belong (`timesteps: 2e4`) are integers, with the
//! same seeds as the integer written out, while a fraction stays a located error in the
//! same pass as the rest; an unknown key of a flow mapping is pointed at where the key
//! is; a `--set` that collapses a sweep says which sweep it replaced; listing figures
//! keeps the default learning-curve figure unless one of them plots curves or
//! `default_figure: false`.

use crate::common;

use rlsuite::error::{Diagnostic, Error};
use rlsuite::exec::executor::{self, Progress, RunOptions};
use rlsuite::suite::plan::Plan;
use rlsuite::suite::{LoadOptions, load_plan_from_str};

/// A small suite: `defaults` and `experiments` are spliced in (YAML, indented).
fn suite(defaults: &str, experiments: &str) -> String {
    format!(
        "name: n\nseed: 7\nenvironments:\n  windy: {{kind: windy_gridworld}}\ndefaults:\n  environment: windy\n  algorithm: {{kind: q_learning, learning_rate: 0.5, gamma: 1.0}}\n  policy: {{kind: epsilon_greedy, epsilon: 0.1}}\n{defaults}experiments:\n{experiments}"
    )
}

fn load(text: &str, sets: &[&str]) -> Result<Plan, Vec<Diagnostic>> {
    let opts = LoadOptions {
        overrides: sets.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    match load_plan_from_str("n.yaml", text, &opts) {
        Ok(p) => Ok(p),
        Err(Error::Invalid(ds)) => Err(ds),
        Err(e) => panic!("not a suite error: {e}"),
    }
}

fn plan(text: &str, sets: &[&str]) -> Plan {
    load(text, sets).unwrap_or_else(|ds| panic!("{ds:#?}\n{text}"))
}

fn errors(text: &str, sets: &[&str]) -> Vec<Diagnostic> {
    match load(text, sets) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(ds) => ds,
    }
}

/// The (line, column) of the first occurrence of `needle` in `text`, 1-based.
fn position(text: &str, needle: &str) -> (usize, usize) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle} not in {text}"));
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

/// The ids (hence seeds and cache keys) and budgets of every configuration.
fn shape(p: &Plan) -> Vec<(String, Option<u64>, u32)> {
    p.experiments
        .iter()
        .flat_map(|e| &e.configs)
        .map(|c| (c.id.clone(), c.budget.timesteps, c.repetitions))
        .collect()
}

#[test]
fn whole_number_floats_are_integers_with_the_integers_seeds() {
    let one = "  - id: a\n";
    // (written with floats, written with integers)
    let cases = [
        // An integer of `defaults`, and one of an experiment.
        (
            suite("  timesteps: 2e4\n  repetitions: 1e1\n", one),
            suite("  timesteps: 20000\n  repetitions: 10\n", one),
        ),
        (
            suite("  timesteps: 300\n", "  - id: a\n    repetitions: 3.0e0\n"),
            suite("  timesteps: 300\n", "  - id: a\n    repetitions: 3\n"),
        ),
        // In a grid, whose values are checked only after expansion.
        (
            suite(
                "  repetitions: 2\n",
                "  - id: a\n    grid: {timesteps: [1e3, 2e3], max_episode_length: [5e1]}\n",
            ),
            suite(
                "  repetitions: 2\n",
                "  - id: a\n    grid: {timesteps: [1000, 2000], max_episode_length: [50]}\n",
            ),
        ),
        // Inside a spec: the depth of n-step Q-learning, an environment's width.
        (
            suite(
                "  timesteps: 500\n",
                "  - id: a\n    algorithm: {kind: n_step_q_learning, n: 3e0, learning_rate: 0.5}\n",
            ),
            suite(
                "  timesteps: 500\n",
                "  - id: a\n    algorithm: {kind: n_step_q_learning, n: 3, learning_rate: 0.5}\n",
            ),
        ),
        (
            suite("  timesteps: 500\n", one).replace(
                "{kind: windy_gridworld}",
                "{kind: windy_gridworld, width: 1.2e1, wind: [0, 0, 0, 1, 1, 1, 2, 2, 1, 0, 0, 0]}",
            ),
            suite("  timesteps: 500\n", one).replace(
                "{kind: windy_gridworld}",
                "{kind: windy_gridworld, width: 12, wind: [0, 0, 0, 1, 1, 1, 2, 2, 1, 0, 0, 0]}",
            ),
        ),
    ];
    for (floats, ints) in &cases {
        let (a, b) = (plan(floats, &[]), plan(ints, &[]));
        assert_eq!(shape(&a), shape(&b), "{floats}");
        assert_eq!(
            a.experiments[0].configs[0].canonical,
            b.experiments[0].configs[0].canonical
        );
    }
    // `--set` values too.
    let base = suite("  timesteps: 500\n", one);
    assert_eq!(
        shape(&plan(&base, &["timesteps=3e3", "repetitions=4.0"])),
        shape(&plan(&base, &["timesteps=3000", "repetitions=4"]))
    );
    // A float where a number belongs stays a float: `gamma: 1.0` keeps its seeds.
    let p = plan(&base, &[]);
    let c = &p.experiments[0].configs[0];
    assert!(c.params["algorithm.gamma"].is_f64(), "{:?}", c.params);
    assert_eq!(c.budget.timesteps, Some(500));
}

#[test]
fn fractions_where_integers_belong_are_located_errors_in_one_pass() {
    // Each with an independent second error (a misspelt key) reported in the same pass.
    let cases = [
        (
            suite(
                "  timesteps: 2.5e0\n",
                "  - id: a\n    algorithm: {kind: q_learning, lerning_rate: 0.2}\n",
            ),
            "timesteps: 2.5e0",
        ),
        (
            suite(
                "  timesteps: 100\n",
                "  - id: a\n    repetitions: 1.5\n  - id: b\n    policy: {kind: epsilon_greedy, epsiln: 0.1}\n",
            ),
            "repetitions: 1.5",
        ),
        (
            suite(
                "  timesteps: 100\n",
                "  - id: a\n    grid: {repetitions: [2, 2.5]}\n  - id: b\n    algorithm: {kind: q_learning, lerning_rate: 0.2}\n",
            ),
            "2.5]",
        ),
    ];
    for (text, at) in &cases {
        let ds = errors(text, &[]);
        let frac = ds
            .iter()
            .find(|d| d.message.contains("integer"))
            .unwrap_or_else(|| panic!("no integer error: {ds:#?}"));
        let (line, _) = position(text, at);
        assert_eq!(frac.line.map(|l| l.0), Some(line), "{frac:?}\n{text}");
        assert!(frac.message.contains("found"), "{frac:?}");
        assert!(
            ds.iter().any(|d| d.message.contains("unknown key")),
            "the other error in the same pass: {ds:#?}"
        );
    }
}

#[test]
fn an_unknown_key_of_a_flow_mapping_is_pointed_at_where_the_key_is() {
    let cases = [
        (
            suite(
                "  timesteps: 100\n",
                "  - id: a\n    algorithm: {kind: q_learning, lerning_rate: 0.25}\n",
            ),
            "lerning_rate",
        ),
        (
            suite(
                "  timesteps: 100\n",
                "  - id: a\n    algorithm: { kind: q_learning,   lerning_rate: 0.25 }\n",
            ),
            "lerning_rate",
        ),
        (
            suite(
                "  timesteps: 100\n",
                "  - id: a\n    policy: {kind: epsilon_greedy, epsiln: 0.1}\n",
            ),
            "epsiln",
        ),
        (
            suite("  timesteps: 100\n", "  - id: a\n").replace(
                "{kind: windy_gridworld}",
                "{kind: windy_gridworld, widht: 10}",
            ),
            "widht",
        ),
        (
            suite("  timesteps: 100\n", "  - {id: a, repetitoins: 2}\n"),
            "repetitoins",
        ),
    ];
    for (text, key) in &cases {
        let ds = errors(text, &[]);
        let d = ds
            .iter()
            .find(|d| d.message.contains(&format!("unknown key `{key}`")))
            .unwrap_or_else(|| panic!("{ds:#?}"));
        assert_eq!(d.line, Some(position(text, key)), "{d:?}\n{text}");
    }
    // A value's own problem in a flow mapping is shown at its key too, as in a block one.
    let text = suite(
        "  timesteps: 100\n",
        "  - id: a\n    policy: {kind: epsilon_greedy, epsilon: 7}\n",
    );
    let ds = errors(&text, &[]);
    assert_eq!(ds[0].line, Some(position(&text, "epsilon: 7")), "{ds:#?}");
}

#[test]
fn a_set_that_collapses_a_sweep_names_the_sweep_it_replaced() {
    let text = suite(
        "  timesteps: 100\n  repetitions: 2\n",
        "  - id: a\n    grid: {policy.epsilon: [0.05, 0.2]}\n  - id: b\n    grid:\n      - {algorithm.kind: [q_learning, sarsa], repetitions: [2, 3]}\n      - {algorithm.kind: [expected_sarsa], repetitions: [4]}\n",
    );
    let notes = |sets: &[&str]| plan(&text, sets).suite.notes;
    let n = notes(&["policy.epsilon=0.1"]);
    assert_eq!(n.len(), 1, "{n:?}");
    assert!(
        n[0].contains("`--set policy.epsilon=0.1`")
            && n[0].contains("`experiments[0].grid.policy.epsilon` = [0.05,0.2]")
            && n[0].contains("experiment `a`"),
        "{n:?}"
    );
    // A sweep written in two grids is named in both.
    let n = notes(&["repetitions=5"]);
    assert_eq!(n.len(), 1, "{n:?}");
    assert!(
        n[0].contains("`experiments[1].grid[0].repetitions` = [2,3]")
            && n[0].contains("`experiments[1].grid[1].repetitions` = [4]"),
        "{n:?}"
    );
    // Setting a whole spec replaces the sweeps under it; scoped to one experiment, only
    // that experiment's.
    let n = notes(&["experiments[0].policy={kind: epsilon_greedy, epsilon: 0.3}"]);
    assert_eq!(n.len(), 1, "{n:?}");
    assert!(n[0].contains("experiment `a`"), "{n:?}");
    assert!(notes(&["experiments[1].policy.epsilon=0.3"]).is_empty());
    // A setting nobody sweeps, or none at all: no note.
    assert!(notes(&["timesteps=200"]).is_empty());
    assert!(notes(&[]).is_empty());
    // The console shows it.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("n.yaml"), &text).unwrap();
    let out = common::rlsuite(
        dir.path(),
        &["validate", "n.yaml", "--set", "policy.epsilon=0.1"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.starts_with("note: `--set policy.epsilon=0.1` replaces the sweep `experiments[0].grid.policy.epsilon`"),
        "{err}"
    );
}

/// The figures the results of `text` have, by kind: `curves`, `sensitivity`.
fn figure_kinds(text: &str) -> Vec<&'static str> {
    let p = plan(text, &[]);
    let opts = RunOptions {
        threads: Some(1),
        cache: None,
        fresh: true,
        progress: Progress::Quiet,
    };
    let (results, _) = executor::execute(&p, &opts).unwrap();
    results.experiments[0]
        .figures
        .iter()
        .map(|f| {
            if f.sensitivity.is_some() {
                "sensitivity"
            } else {
                "curves"
            }
        })
        .collect()
}

#[test]
fn listing_figures_keeps_the_default_curves_unless_told() {
    let exp = |extra: &str| {
        suite(
            "  timesteps: 200\n  repetitions: 2\n",
            &format!("  - id: a\n    grid: {{algorithm.learning_rate: [0.1, 0.5]}}\n{extra}"),
        )
    };
    let sens = "      - {sensitivity: algorithm.learning_rate}\n";
    let curves = "      - {title: mine, facet: algorithm.learning_rate}\n";
    // Nothing listed: the default.
    assert_eq!(figure_kinds(&exp("")), ["curves"]);
    // Only a sensitivity figure: the curves are kept, first.
    assert_eq!(
        figure_kinds(&exp(&format!("    figures:\n{sens}"))),
        ["curves", "sensitivity"]
    );
    // A listed curves figure, of any metric, replaces the default...
    assert_eq!(
        figure_kinds(&exp(&format!("    figures:\n{curves}{sens}"))),
        ["curves", "sensitivity"]
    );
    assert_eq!(
        figure_kinds(&exp(&format!(
            "    figures:\n      - {{metric: episodes}}\n{sens}"
        ))),
        ["curves", "sensitivity"]
    );
    // ... unless asked for; and `default_figure: false` never draws it.
    assert_eq!(
        figure_kinds(&exp(&format!(
            "    default_figure: true\n    figures:\n{curves}"
        ))),
        ["curves", "curves"]
    );
    assert_eq!(
        figure_kinds(&exp(&format!(
            "    default_figure: false\n    figures:\n{sens}"
        ))),
        ["sensitivity"]
    );
    assert!(figure_kinds(&exp("    default_figure: false\n")).is_empty());
    // Misspelt, it is an error like any unknown key.
    let ds = errors(&exp("    default_figures: false\n"), &[]);
    assert!(
        ds[0].message.contains("did you mean `default_figure`"),
        "{ds:#?}"
    );
}
