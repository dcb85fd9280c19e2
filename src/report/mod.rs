//! Reports: Tera templates rendering results to Markdown and HTML, with SVG figures.
//!
//! [`write_outputs`] renders everything in memory ([`render_outputs`]) and only then
//! writes, each atomically ([`write_atomic`]): `results.json`, `curves.csv`,
//! `figures/*.svg`, `report.md` (GitHub Markdown linking the figures by relative path)
//! and `report.html` (one self-contained file: inline SVG and CSS, no network). A
//! template error thus leaves an existing output folder untouched; [`check_templates`]
//! finds syntax errors before anything is computed. The templates are built in (`templates/` in the source tree,
//! embedded with `include_str!`); a templates folder replaces any built-in template of
//! the same file name and may add partials.
//!
//! The templates receive a *view* of the results in which every number is already
//! formatted (Tera without default features has no number formatting beyond `round`), so
//! custom templates stay simple. Nothing in the outputs depends on the clock, the
//! machine or absolute paths.
//!
//! The templates are loaded and checked in `templates.rs`; `results.json`'s text is
//! written in `results_json.rs`.

mod adaptive_view;
mod aggregate_view;
mod evaluation_view;
pub mod feedback;
pub mod grades;
mod results_json;
pub mod sandbox;
mod stats_figures;
mod stats_view;
pub mod svg;
pub mod tables;
mod templates;
mod view;

use crate::analysis::Results;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

pub use results_json::results_json;
pub use templates::{BUILTIN_TEMPLATES, check_templates, load_templates};
use templates::{Templates, error_chain, load};
pub use view::{Figure, build_figures, curves_csv, view};

/// Write `bytes` to `path` atomically: a temporary file in the same folder, flushed and
/// fsynced, then renamed over `path` (readers see the old file or the new one, never a
/// partial one).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::atomic::write(path, bytes, true).map_err(|e| Error::io(path, e))
}

/// Render the Markdown and HTML reports.
pub fn render(
    results: &Results,
    figures: &[Vec<Figure>],
    templates: Option<&Path>,
) -> Result<(String, String)> {
    render_with(&load(templates)?, results, figures)
}

fn render_with(
    t: &Templates,
    results: &Results,
    figures: &[Vec<Figure>],
) -> Result<(String, String)> {
    let ctx = tera::Context::from_value(view(results, figures))
        .map_err(|e| Error::Internal(format!("report context: {e}")))?;
    let md = t.render("report.md.tera", &ctx)?;
    let html = t.render("report.html.tera", &ctx)?;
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

/// Every output rendered in memory, in the order [`write_outputs`] writes them:
/// `(path relative to the output folder, content)` for `results.json`, `curves.csv`,
/// `figures/*.svg`, `report.md` and `report.html`.
pub fn render_outputs(
    results: &Results,
    templates: Option<&Path>,
) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let t = load(templates)?;
    let (results, sidecars) = tables::attach(results);
    let results = results.as_ref();
    let mut files: Vec<(PathBuf, String)> = vec![
        (PathBuf::from("results.json"), results_json(results)?),
        (PathBuf::from("curves.csv"), curves_csv(results)),
    ];
    let figures = build_figures(results);
    for f in figures.iter().flatten() {
        files.push((PathBuf::from(&f.path), f.svg.clone()));
    }
    let (md, html) = render_with(&t, results, &figures)?;
    files.push((PathBuf::from("report.md"), md));
    files.push((PathBuf::from("report.html"), html));
    files.extend(grades::files(results));
    files.extend(feedback::render(&t, results)?);
    let mut files: Vec<(PathBuf, Vec<u8>)> = files
        .into_iter()
        .map(|(p, text)| (p, text.into_bytes()))
        .collect();
    files.extend(sidecars);
    Ok(files)
}

/// Check that `out_dir` is, or can be created as, a folder: it must not be an existing
/// file, nor lie under one. Nothing is created.
pub fn check_output_folder(out_dir: &Path) -> Result<()> {
    check_folder(out_dir, "output folder")
}

fn check_folder(dir: &Path, what: &str) -> Result<()> {
    if dir.is_dir() {
        return Ok(());
    }
    if dir.exists() {
        return Err(Error::Usage(format!(
            "cannot create the {what} {}: it exists and is not a folder",
            dir.display()
        )));
    }
    if let Some(a) = dir
        .ancestors()
        .skip(1)
        .find(|a| !a.as_os_str().is_empty() && a.exists() && !a.is_dir())
    {
        return Err(Error::Usage(format!(
            "cannot create the {what} {}: {} is not a folder",
            dir.display(),
            a.display()
        )));
    }
    Ok(())
}

/// Create the folder `dir` (and its parents); errors name it as the `what`.
fn create_folder(dir: &Path, what: &str) -> Result<()> {
    check_folder(dir, what)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::Internal(format!("cannot create the {what} {}: {e}", dir.display())))
}

/// Write `results.json`, `curves.csv`, `figures/*.svg`, `report.md` and `report.html`
/// into `out_dir` (created if missing); returns the paths written.
///
/// Everything is rendered in memory first ([`render_outputs`]), so a template error
/// leaves the folder as it was; then the whole set is switched into place as a unit
/// ([`crate::outdir::commit`]): the `figures/` folder is replaced whole, so it holds
/// exactly the report's figures. Callers that may race another writer hold
/// [`crate::outdir::lock`].
pub fn write_outputs(
    results: &Results,
    out_dir: &Path,
    templates: Option<&Path>,
) -> Result<Vec<PathBuf>> {
    let files = render_outputs(results, templates)?;
    create_folder(out_dir, "output folder")?;
    crate::outdir::commit(out_dir, &files)
}

/// The largest `results.json` that `rlsuite report` reads.
pub const MAX_RESULTS_BYTES: u64 = 512 << 20;

/// Read `dir/results.json` and write every output again (`rlsuite report DIR`).
pub fn render_from_dir(dir: &Path, templates: Option<&Path>) -> Result<Vec<PathBuf>> {
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: not an output folder of `rlsuite run`",
            dir.display()
        )));
    }
    let p = dir.join("results.json");
    // Nothing to re-render: say so without creating a lock file there.
    if let Err(e) = std::fs::symlink_metadata(&p) {
        return Err(Error::Usage(format!(
            "{}: cannot read results: {e}",
            p.display()
        )));
    }
    // The same lock as `run`: two writers never interleave.
    let _lock = crate::outdir::lock(dir)?;
    match std::fs::symlink_metadata(&p) {
        Ok(m) if !m.is_file() => {
            return Err(Error::Usage(format!(
                "{}: not a regular file (a symlink, a folder or a device); refusing to read it",
                p.display()
            )));
        }
        Ok(m) if m.len() > MAX_RESULTS_BYTES => {
            return Err(Error::Usage(format!(
                "{}: {} bytes, more than the {MAX_RESULTS_BYTES} a results file may have",
                p.display(),
                m.len()
            )));
        }
        _ => {}
    }
    let text = std::fs::read_to_string(&p)
        .map_err(|e| Error::Usage(format!("{}: cannot read results: {e}", p.display())))?;
    let mut results: Results = serde_json::from_str(&text)
        .map_err(|e| Error::Usage(format!("{}: invalid results file: {e}", p.display())))?;
    tables::load(dir, &mut results)?;
    write_outputs(&results, dir, templates)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The snapshot suite's results (`tests/suites/snapshot.yaml`), from its snapshot.
    pub(crate) fn snapshot_results() -> Results {
        let snap = include_str!("../../tests/it/snapshots/it__suite_snapshot__results_json.snap");
        let json = snap.splitn(3, "---\n").nth(2).unwrap();
        serde_json::from_str(json).unwrap()
    }

    fn files_of(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        for e in walk(dir) {
            out.push((
                e.strip_prefix(dir).unwrap().to_path_buf(),
                std::fs::read(&e).unwrap(),
            ));
        }
        out.sort();
        out
    }

    fn walk(dir: &Path) -> Vec<PathBuf> {
        let mut v = Vec::new();
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.file_name().is_some_and(|n| n == ".lock") {
                continue;
            }
            if p.is_dir() {
                v.extend(walk(&p));
            } else {
                v.push(p);
            }
        }
        v
    }

    #[test]
    fn a_template_error_leaves_the_output_folder_untouched() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        let mut r = snapshot_results();
        let written = write_outputs(&r, &out, None).unwrap();
        assert_eq!(written.len(), 14);
        let before = files_of(&out);

        // A template that parses but fails to render (an unknown variable).
        let t = d.path().join("templates");
        std::fs::create_dir(&t).unwrap();
        std::fs::write(t.join("report.html.tera"), "{{ no_such_variable }}").unwrap();
        check_templates(Some(&t)).unwrap();
        r.seed += 1;
        let e = write_outputs(&r, &out, Some(&t)).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Usage(_)), "{msg}");
        assert!(
            msg.contains(&t.join("report.html.tera").display().to_string()),
            "{msg}"
        );
        assert_eq!(
            files_of(&out),
            before,
            "nothing written, no temporary files"
        );

        // The same from `rlsuite report DIR`.
        let e = render_from_dir(&out, Some(&t)).unwrap_err();
        assert!(matches!(e, Error::Usage(_)));
        assert_eq!(files_of(&out), before);

        // Into a new folder: the folder is not even created.
        let fresh = d.path().join("fresh");
        assert!(write_outputs(&r, &fresh, Some(&t)).is_err());
        assert!(!fresh.exists());
    }

    #[test]
    fn check_templates_names_the_faulty_file() {
        let d = tempfile::tempdir().unwrap();
        check_templates(None).unwrap();
        check_templates(Some(d.path())).unwrap();

        let missing = d.path().join("nope");
        let e = check_templates(Some(&missing)).unwrap_err();
        assert!(
            matches!(e, Error::Usage(ref m) if m.contains("nope") && m.contains("not found")),
            "{e}"
        );

        // A syntax error in a replaced partial, then in an added one.
        let p = d.path().join("_dp.md.tera");
        std::fs::write(&p, "{% if d.policy %}unclosed").unwrap();
        let e = check_templates(Some(d.path())).unwrap_err();
        assert!(
            matches!(e, Error::Usage(ref m) if m.starts_with(&format!("{}: template syntax error", p.display()))),
            "{e}"
        );
        std::fs::remove_file(&p).unwrap();
        let p = d.path().join("_extra.md.tera");
        std::fs::write(&p, "{{ broken ").unwrap();
        let e = check_templates(Some(d.path())).unwrap_err();
        assert!(
            matches!(e, Error::Usage(ref m) if m.contains("_extra.md.tera")),
            "{e}"
        );
        std::fs::remove_file(&p).unwrap();

        // An unreadable template (a folder of that name) and a folder that is a file.
        let p = d.path().join("report.md.tera");
        std::fs::create_dir(&p).unwrap();
        let e = check_templates(Some(d.path())).unwrap_err();
        assert!(
            matches!(e, Error::Usage(ref m) if m.contains(&format!("{}: cannot read template", p.display()))),
            "{e}"
        );
        let f = d.path().join("file");
        std::fs::write(&f, "").unwrap();
        assert!(matches!(check_templates(Some(&f)), Err(Error::Usage(_))));

        // write_outputs uses the same loader.
        let out = d.path().join("out");
        let e = write_outputs(&snapshot_results(), &out, Some(d.path())).unwrap_err();
        assert!(matches!(e, Error::Usage(ref m) if m.contains("report.md.tera")));
        assert!(!out.exists());
    }

    #[test]
    fn an_output_folder_that_is_a_file_is_named() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("taken");
        std::fs::write(&f, "x").unwrap();
        let r = snapshot_results();
        let e = write_outputs(&r, &f, None).unwrap_err();
        assert!(matches!(e, Error::Usage(_)));
        assert_eq!(
            e.to_string(),
            format!(
                "error: cannot create the output folder {}: it exists and is not a folder",
                f.display()
            )
        );
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "x");
        let under = f.join("sub");
        let e = write_outputs(&r, &under, None).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "error: cannot create the output folder {}: {} is not a folder",
                under.display(),
                f.display()
            )
        );
        assert!(check_output_folder(&f).is_err());
        assert!(check_output_folder(&d.path().join("new/deeper")).is_ok());
        assert!(check_output_folder(d.path()).is_ok());
    }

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
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            0,
            "wrote a lock"
        );
        std::fs::write(d.path().join("results.json"), "{").unwrap();
        let e = render_from_dir(d.path(), None).unwrap_err();
        assert!(matches!(e, Error::Usage(ref m) if m.contains("invalid results file")));
    }

    #[test]
    fn tidy_collapses_blank_lines() {
        assert_eq!(tidy_markdown("a\n\n\n\nb\n\n"), "a\n\nb\n");
        assert_eq!(tidy_markdown("```\n\n\n```\n"), "```\n\n\n```\n");
    }
}
