//! The report's layout (`docs/src/reports.md`), on the assignment's committed results
//! re-rendered by `rlsuite report`: each experiment section opens with its finding, then
//! its figures, then its summary table, and the details follow collapsed; no table
//! outside the details has more than 40 rows; one label style; both commands under
//! "Reproduce with"; `report.html` under 500 KB.

use crate::common;

use std::path::Path;

/// `reports/assignment1/results.json` rendered again into a temporary folder.
fn assignment() -> (tempfile::TempDir, String, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(
        root.join("reports/assignment1/results.json"),
        d.path().join("results.json"),
    )
    .unwrap();
    let out = common::rlsuite(root, &["report", d.path().to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(d.path().join("report.html")).unwrap();
    let md = std::fs::read_to_string(d.path().join("report.md")).unwrap();
    (d, html, md)
}

/// The experiment sections of the HTML.
fn sections(html: &str) -> Vec<&str> {
    html.split("<section id=\"exp-")
        .skip(1)
        .map(|s| &s[..s.find("</section>").unwrap()])
        .collect()
}

fn at(s: &str, what: &str) -> usize {
    s.find(what)
        .unwrap_or_else(|| panic!("no {what} in {}", &s[..200.min(s.len())]))
}

#[test]
fn each_section_leads_with_the_finding_then_figures_then_summary_then_details() {
    let (_d, html, md) = assignment();
    let secs = sections(&html);
    assert_eq!(secs.len(), 4);
    for s in &secs {
        let finding = at(s, "<p class=\"finding\">");
        let figure = at(s, "<figure");
        let details = at(s, "<details>");
        assert!(finding < figure && figure < details, "{}", &s[..300]);
        // What was run is a detail.
        assert!(at(s, "<h3>Hyperparameters</h3>") > details);
        // The summary table (or Q-value iteration's) before the details.
        let table = s
            .find("<table class=\"summary\">")
            .unwrap_or_else(|| at(s, "<th>V*(start)</th>"));
        assert!(figure < table && table < details);
    }
    // The learners' findings say who is ahead, and how surely.
    for s in &secs[1..] {
        let f = &s[at(s, "<p class=\"finding\">")..];
        let f = &f[..f.find("</p>").unwrap()];
        assert!(
            f.contains("has the highest final mean reward per timestep"),
            "{f}"
        );
        assert!(
            f.contains("tied for best") || f.contains("significantly ahead"),
            "{f}"
        );
    }
    assert!(secs[0].contains("converged in 18 sweeps"));
    // The ranking tests, robust statistics, learned policies and Q-values by sweep are
    // all in the details.
    for (s, what) in [
        (secs[1], "against the best"),
        (secs[1], "final IQM"),
        (secs[2], "learned in repetition 1"),
        (secs[0], "Q-values after sweep 1"),
        (secs[3], "Final mean by"),
    ] {
        assert!(at(s, what) > at(s, "<details>"), "{what}");
    }
    // Markdown: the same order, the details under their heading.
    for part in md.split("\n## ").skip(2).take(4) {
        let details = at(part, "### Details");
        assert!(at(part, "![") < details, "{part}");
        assert!(at(part, "#### Hyperparameters") > details);
    }
}

#[test]
fn no_long_table_before_the_details_and_one_label_style() {
    let (_d, html, md) = assignment();
    for s in sections(&html) {
        let open = &s[..at(s, "<details>")];
        for t in open.split("<table").skip(1) {
            let rows = t[..t.find("</table>").unwrap()].matches("<tr").count();
            assert!(rows <= 41, "{rows} rows before the details");
        }
    }
    // The generated labels of old (`q_learning, epsilon_greedy epsilon=0.05`) are gone
    // from tables, legends and the checks' evidence alike.
    for text in [&html, &md] {
        for old in [
            "epsilon_greedy epsilon=",
            "alpha=0.",
            ", epsilon_greedy",
            "n_step_q_learning n=",
        ] {
            assert!(!text.contains(old), "{old}");
        }
    }
    assert!(html.contains("Q-learning, ε-greedy ε = 0.05, repetitions = 50"));
    assert!(html.contains("SARSA, ε-greedy, α = 0.4"));
    // The figures' legends use the same names.
    assert!(
        html.contains(">Q-learning, ε-greedy ε = 0.05</text>"),
        "legend"
    );
}

#[test]
fn reproduce_with_both_commands_and_the_html_stays_small() {
    let (_d, html, md) = assignment();
    let html = html.replace("&#x2F;", "/");
    assert!(html.contains("<pre><code>cargo run -- run suites/assignment1.yaml\nrlsuite run suites/assignment1.yaml</code></pre>"));
    assert!(md.contains(
        "```sh\ncargo run -- run suites/assignment1.yaml\nrlsuite run suites/assignment1.yaml\n```"
    ));
    assert!(html.len() < 500_000, "report.html is {} bytes", html.len());
    // The metrics are a list, not one long line.
    let metrics = &md[at(&md, "## Metrics")..at(&md, "## Reproducibility")];
    assert!(metrics.matches("\n- ").count() >= 5);
    assert!(metrics.lines().all(|l| l.len() < 500), "{metrics}");
}
