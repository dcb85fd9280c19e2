//! The HTML report in a real browser: headless Chromium opens `report.html` at 1400 px
//! and at 420 px wide and checks that nothing logs a console error, nothing is fetched,
//! every figure is rendered with a non-zero size, the page does not scroll sideways at
//! 420 px (tables and figures scroll in their own boxes), and no figure text is
//! displayed below 10 px. Skipped, with a notice, when no Chromium is installed
//! (`.ci/run` installs it where apt is available).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The first of the usual Chromium binaries found on `PATH` (or `RLSUITE_CHROMIUM`).
fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("RLSUITE_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in [
            "chromium",
            "chromium-browser",
            "google-chrome",
            "google-chrome-stable",
        ] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// The measurements of `html` at `width` px (see `tests/browser/check.js`).
fn measure(chrome: &Path, html: &Path, width: u32) -> serde_json::Value {
    let page = std::fs::read_to_string(html).unwrap();
    let script = include_str!("../browser/check.js");
    let head = page.find("<head>").expect("a <head>") + "<head>".len();
    let injected = format!(
        "{}\n<script>{script}</script>\n{}",
        &page[..head],
        &page[head..]
    );
    let probe = html.with_file_name(format!("probe-{width}.html"));
    std::fs::write(&probe, injected).unwrap();
    // The report in an iframe `width` px wide: the viewport under test.
    let wrapper = html.with_file_name(format!("wrapper-{width}.html"));
    std::fs::write(
        &wrapper,
        format!(
            "<!DOCTYPE html><html><body style=\"margin:0\"><iframe src=\"probe-{width}.html\" style=\"width:{width}px;height:1000px;border:0\"></iframe><script>window.addEventListener('message', function (e) {{ var p = document.createElement('pre'); p.id = 'rlsuite-browser-check'; p.textContent = e.data; document.body.appendChild(p); }});</script></body></html>"
        ),
    )
    .unwrap();
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
            "--disable-extensions",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--window-size={},1100", width.max(500) + 40))
        .arg("--dump-dom")
        .arg(format!("file://{}", wrapper.display()))
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom
        .rfind("<pre id=\"rlsuite-browser-check\">")
        .unwrap_or_else(|| {
            panic!(
                "no measurements at {width} px; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    let rest = &dom[start..];
    let json = &rest[rest.find('>').unwrap() + 1..rest.find("</pre>").unwrap()];
    let json = json
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"))
}

#[test]
fn report_html_renders_cleanly_at_desktop_and_phone_widths() {
    let Some(chrome) = chromium() else {
        println!("browser test skipped: no chromium on PATH (apt-get install chromium)");
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .current_dir(root)
        .args(["run", "tests/suites/snapshot.yaml", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    // The snapshot suite has a deliberately failing check: exit 1, outputs written.
    assert!(
        out.join("report.html").is_file(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let mut pages = vec![out.join("report.html")];
    if let Ok(extra) = std::env::var("RLSUITE_BROWSER_PAGE") {
        // Another report to check, e.g. an older one to see the test fail.
        pages.push(PathBuf::from(extra));
    }
    // The assignment's report too, re-rendered from its committed results.
    let committed = root.join("reports/assignment1/results.json");
    if committed.is_file() {
        let a = d.path().join("assignment");
        std::fs::create_dir_all(&a).unwrap();
        std::fs::copy(&committed, a.join("results.json")).unwrap();
        let st = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .arg("report")
            .arg(&a)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        pages.push(a.join("report.html"));
    }
    for page in &pages {
        for width in [1400u32, 420] {
            let m = measure(&chrome, page, width);
            let ctx = format!("{} at {width} px: {m}", page.display());
            println!(
                "{} at {width} px: {} figures, page {} of {} px, smallest figure text {:.1} px",
                page.file_name().unwrap_or_default().to_string_lossy(),
                m["figures"].as_array().map(Vec::len).unwrap_or(0),
                m["scrollWidth"],
                m["clientWidth"],
                m["minFont"].as_f64().unwrap_or(0.0)
            );
            assert_eq!(m["errors"], serde_json::json!([]), "console errors, {ctx}");
            assert_eq!(m["resources"], serde_json::json!([]), "fetches, {ctx}");
            let figs = m["figures"].as_array().unwrap();
            assert!(!figs.is_empty(), "no figures, {ctx}");
            for f in figs {
                assert!(
                    f["width"].as_f64().unwrap() > 0.0 && f["height"].as_f64().unwrap() > 0.0,
                    "empty figure, {ctx}"
                );
            }
            let (sw, cw) = (
                m["scrollWidth"].as_f64().unwrap(),
                m["clientWidth"].as_f64().unwrap(),
            );
            if width == 420 {
                assert!(
                    sw <= cw + 0.5,
                    "the page scrolls sideways: {sw} > {cw}, {ctx}"
                );
            }
            let min = m["minFont"].as_f64().unwrap();
            assert!(
                min >= 10.0,
                "figure text at {min:.1} px ({}), {ctx}",
                m["minFontText"]
            );
        }
    }
}
