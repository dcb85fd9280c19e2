//! Reports: Tera templates rendering results to Markdown and HTML, with SVG figures.
//!
//! [`write_outputs`] writes, each atomically ([`write_atomic`]):
//! `results.json`, `curves.csv`, `figures/*.svg`, `report.md` (GitHub Markdown linking the
//! figures by relative path) and `report.html` (one self-contained file: inline SVG and
//! CSS, no network). The templates are built in (`templates/` in the source tree,
//! embedded with `include_str!`); a templates folder replaces any built-in template of
//! the same file name and may add partials.
//!
//! The templates receive a *view* of the results in which every number is already
//! formatted (Tera without default features has no number formatting beyond `round`), so
//! custom templates stay simple. Nothing in the outputs depends on the clock, the
//! machine or absolute paths.

pub mod svg;
mod view;

use crate::analysis::Results;
use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

pub use view::{Figure, build_figures, curves_csv, view};

/// The built-in templates: `(file name, content)`.
pub const BUILTIN_TEMPLATES: &[(&str, &str)] = &[
    (
        "report.md.tera",
        include_str!("../../templates/report.md.tera"),
    ),
    (
        "_hyperparameters.md.tera",
        include_str!("../../templates/_hyperparameters.md.tera"),
    ),
    (
        "_summary_table.md.tera",
        include_str!("../../templates/_summary_table.md.tera"),
    ),
    ("_dp.md.tera", include_str!("../../templates/_dp.md.tera")),
    (
        "report.html.tera",
        include_str!("../../templates/report.html.tera"),
    ),
    (
        "_summary_table.html.tera",
        include_str!("../../templates/_summary_table.html.tera"),
    ),
    (
        "_style.css.tera",
        include_str!("../../templates/_style.css.tera"),
    ),
];

/// Write `bytes` to `path` atomically: a temporary file in the same folder, flushed and
/// fsynced, then renamed over `path` (readers see the old file or the new one, never a
/// partial one).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::Internal(format!("{}: not a file path", path.display())))?
        .to_string_lossy()
        .into_owned();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // Persist the rename (best effort: not every platform can open a folder).
        if let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Tera with the built-in templates, each replaced by the file of the same name in
/// `templates` when present; other `*.tera` files there are added (as partials).
pub fn load_templates(templates: Option<&Path>) -> Result<tera::Tera> {
    let mut list: Vec<(String, String)> = Vec::new();
    for (name, content) in BUILTIN_TEMPLATES {
        let mut text = content.to_string();
        if let Some(dir) = templates {
            let p = dir.join(name);
            if p.is_file() {
                text = std::fs::read_to_string(&p).map_err(|e| {
                    Error::Usage(format!("{}: cannot read template: {e}", p.display()))
                })?;
            }
        }
        list.push((name.to_string(), text));
    }
    if let Some(dir) = templates {
        if !dir.is_dir() {
            return Err(Error::Usage(format!(
                "{}: templates folder not found",
                dir.display()
            )));
        }
        let mut extra: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| Error::Usage(format!("{}: {e}", dir.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "tera") && p.is_file())
            .collect();
        extra.sort();
        for p in extra {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if list.iter().any(|(n, _)| *n == name) {
                continue;
            }
            let text = std::fs::read_to_string(&p)
                .map_err(|e| Error::Usage(format!("{}: cannot read template: {e}", p.display())))?;
            list.push((name, text));
        }
    }
    let mut t = tera::Tera::default();
    t.add_raw_templates(list)
        .map_err(|e| template_error(templates, &e))?;
    Ok(t)
}

fn template_error(templates: Option<&Path>, e: &tera::Error) -> Error {
    let mut msg = e.to_string();
    let mut src = std::error::Error::source(e);
    while let Some(s) = src {
        msg.push_str(": ");
        msg.push_str(&s.to_string());
        src = s.source();
    }
    match templates {
        Some(d) => Error::Usage(format!("templates in {}: {msg}", d.display())),
        None => Error::Internal(format!("built-in template: {msg}")),
    }
}

/// Render the Markdown and HTML reports.
pub fn render(
    results: &Results,
    figures: &[Vec<Figure>],
    templates: Option<&Path>,
) -> Result<(String, String)> {
    let tera = load_templates(templates)?;
    let ctx = tera::Context::from_value(view(results, figures))
        .map_err(|e| Error::Internal(format!("report context: {e}")))?;
    let md = tera
        .render("report.md.tera", &ctx)
        .map_err(|e| template_error(templates, &e))?;
    let html = tera
        .render("report.html.tera", &ctx)
        .map_err(|e| template_error(templates, &e))?;
    Ok((tidy_markdown(&md), html))
}

/// Collapse runs of blank lines (template whitespace) and end with one newline.
fn tidy_markdown(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut blank = 0;
    let mut in_code = false;
    for line in s.lines() {
        let l = line.trim_end();
        if l.starts_with("```") {
            in_code = !in_code;
        }
        if l.is_empty() && !in_code {
            blank += 1;
            if blank > 1 {
                continue;
            }
        } else {
            blank = 0;
        }
        out.push_str(l);
        out.push('\n');
    }
    let trimmed = out.trim();
    format!("{trimmed}\n")
}

/// Write `results.json`, `curves.csv`, `figures/*.svg`, `report.md` and `report.html`
/// into `out_dir` (created if missing), each atomically; returns the paths written.
pub fn write_outputs(
    results: &Results,
    out_dir: &Path,
    templates: Option<&Path>,
) -> Result<Vec<PathBuf>> {
    let fig_dir = out_dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| Error::io(&fig_dir, e))?;
    let mut written = Vec::new();

    let json = results_json(results)?;
    let p = out_dir.join("results.json");
    write_atomic(&p, json.as_bytes())?;
    written.push(p);

    let p = out_dir.join("curves.csv");
    write_atomic(&p, curves_csv(results).as_bytes())?;
    written.push(p);

    let figures = build_figures(results);
    for f in figures.iter().flatten() {
        let p = out_dir.join(&f.path);
        write_atomic(&p, f.svg.as_bytes())?;
        written.push(p);
    }

    let (md, html) = render(results, &figures, templates)?;
    let p = out_dir.join("report.md");
    write_atomic(&p, md.as_bytes())?;
    written.push(p);
    let p = out_dir.join("report.html");
    write_atomic(&p, html.as_bytes())?;
    written.push(p);
    Ok(written)
}

/// `results.json` text: indented objects, arrays of numbers and strings on one line
/// (curves stay compact), a final newline. Numbers print as `serde_json` prints them
/// (shortest representation that reads back exactly).
pub fn results_json(results: &Results) -> Result<String> {
    let v =
        serde_json::to_value(results).map_err(|e| Error::Internal(format!("results.json: {e}")))?;
    let mut out = String::new();
    pretty(&v, 0, &mut out);
    out.push('\n');
    Ok(out)
}

fn pretty(v: &serde_json::Value, depth: usize, out: &mut String) {
    use serde_json::Value;
    let pad = |d: usize, out: &mut String| {
        for _ in 0..d {
            out.push_str("  ");
        }
    };
    match v {
        Value::Object(m) if !m.is_empty() => {
            out.push_str("{\n");
            for (i, (k, x)) in m.iter().enumerate() {
                pad(depth + 1, out);
                out.push_str(&Value::String(k.clone()).to_string());
                out.push_str(": ");
                pretty(x, depth + 1, out);
                if i + 1 < m.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            pad(depth, out);
            out.push('}');
        }
        Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                pad(depth + 1, out);
                pretty(x, depth + 1, out);
                if i + 1 < a.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            pad(depth, out);
            out.push(']');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(&x.to_string());
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// Read `dir/results.json` and write every output again (`rlsuite report DIR`).
pub fn render_from_dir(dir: &Path, templates: Option<&Path>) -> Result<Vec<PathBuf>> {
    let p = dir.join("results.json");
    let text = std::fs::read_to_string(&p)
        .map_err(|e| Error::Usage(format!("{}: cannot read results: {e}", p.display())))?;
    let results: Results = serde_json::from_str(&text)
        .map_err(|e| Error::Usage(format!("{}: invalid results file: {e}", p.display())))?;
    write_outputs(&results, dir, templates)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomic_replaces_and_leaves_no_temp() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let names: Vec<_> = std::fs::read_dir(d.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
        assert!(write_atomic(&d.path().join("missing/x"), b"").is_err());
    }

    #[test]
    fn render_from_dir_errors_name_the_file() {
        let d = tempfile::tempdir().unwrap();
        let e = render_from_dir(d.path(), None).unwrap_err();
        assert!(matches!(e, Error::Usage(ref m) if m.contains("results.json")));
        std::fs::write(d.path().join("results.json"), "{").unwrap();
        let e = render_from_dir(d.path(), None).unwrap_err();
        assert!(matches!(e, Error::Usage(ref m) if m.contains("invalid results file")));
    }

    #[test]
    fn pretty_json_keeps_scalar_arrays_on_one_line() {
        let v = serde_json::json!({"a": [1, 2.5, null], "b": {"c": [[1], {"d": "x"}]}, "e": {}, "f": []});
        let mut s = String::new();
        pretty(&v, 0, &mut s);
        assert_eq!(
            s,
            "{\n  \"a\": [1, 2.5, null],\n  \"b\": {\n    \"c\": [\n      [1],\n      {\n        \"d\": \"x\"\n      }\n    ]\n  },\n  \"e\": {},\n  \"f\": []\n}"
        );
        let back: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn tidy_collapses_blank_lines() {
        assert_eq!(tidy_markdown("a\n\n\n\nb\n\n"), "a\n\nb\n");
        assert_eq!(tidy_markdown("```\n\n\n```\n"), "```\n\n\n```\n");
    }
}
