//! The templates: the built-in ones (`templates/` in the source tree, embedded), a
//! templates folder's files replacing them by name or adding partials, each parsed alone
//! and checked by the sandbox before any rendering, errors naming the file.

use super::sandbox;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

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
        "_rankings.md.tera",
        include_str!("../../templates/_rankings.md.tera"),
    ),
    (
        "_rankings.html.tera",
        include_str!("../../templates/_rankings.html.tera"),
    ),
    (
        "_aggregates.md.tera",
        include_str!("../../templates/_aggregates.md.tera"),
    ),
    (
        "_aggregates.html.tera",
        include_str!("../../templates/_aggregates.html.tera"),
    ),
    (
        "_planning.md.tera",
        include_str!("../../templates/_planning.md.tera"),
    ),
    (
        "_planning.html.tera",
        include_str!("../../templates/_planning.html.tera"),
    ),
    (
        "_evaluation.md.tera",
        include_str!("../../templates/_evaluation.md.tera"),
    ),
    (
        "_evaluation.html.tera",
        include_str!("../../templates/_evaluation.html.tera"),
    ),
    (
        "_adaptive.md.tera",
        include_str!("../../templates/_adaptive.md.tera"),
    ),
    (
        "_adaptive.html.tera",
        include_str!("../../templates/_adaptive.html.tera"),
    ),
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
    (
        "feedback.md.tera",
        include_str!("../../templates/feedback.md.tera"),
    ),
    (
        "feedback.html.tera",
        include_str!("../../templates/feedback.html.tera"),
    ),
];

/// The loaded templates and where the folder's files come from.
pub(super) struct Templates<'a> {
    pub(super) tera: tera::Tera,
    /// The templates folder, if any.
    dir: Option<&'a Path>,
    /// Template name -> the file it was read from (built-in templates are absent).
    files: Vec<(String, PathBuf)>,
}

impl Templates<'_> {
    /// Render `name`; errors name the template file when it comes from the folder.
    pub(super) fn render(&self, name: &str, ctx: &tera::Context) -> Result<String> {
        sandbox::render(&self.tera, name, ctx).map_err(|msg| {
            match (self.files.iter().find(|(n, _)| n == name), self.dir) {
                (Some((_, p)), _) => Error::Usage(format!(
                    "{}: cannot render the template: {msg}",
                    p.display()
                )),
                (None, Some(d)) => Error::Usage(format!("templates in {}: {msg}", d.display())),
                (None, None) => Error::Internal(format!("built-in template {name}: {msg}")),
            }
        })
    }
}

/// Read and parse the templates: the built-in ones, each replaced by the file of the same
/// name in `templates` when present, plus the folder's other `*.tera` files (partials).
/// A missing folder, an unreadable file or a syntax error is a usage error naming it.
pub(super) fn load(templates: Option<&Path>) -> Result<Templates<'_>> {
    if let Some(dir) = templates
        && !dir.is_dir()
    {
        return Err(Error::Usage(if dir.exists() {
            format!("{}: the templates folder is not a folder", dir.display())
        } else {
            format!("{}: templates folder not found", dir.display())
        }));
    }
    let read = |p: &Path| {
        sandbox::read_template(p).map_err(|e| Error::Usage(format!("{}: {e}", p.display())))
    };
    let mut list: Vec<(String, String)> = Vec::new();
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    for (name, content) in BUILTIN_TEMPLATES {
        let file = templates
            .map(|d| d.join(name))
            .filter(|p| std::fs::symlink_metadata(p).is_ok());
        let text = match &file {
            Some(p) => read(p)?,
            None => content.to_string(),
        };
        if let Some(p) = file {
            files.push((name.to_string(), p));
        }
        list.push((name.to_string(), text));
    }
    if let Some(dir) = templates {
        let extra = sandbox::list_folder(dir)
            .map_err(|e| Error::Usage(format!("{}: {e}", dir.display())))?;
        for p in extra {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if list.iter().any(|(n, _)| *n == name) {
                continue;
            }
            list.push((name.clone(), read(&p)?));
            files.push((name, p));
        }
    }
    // Parse each template alone first, so a syntax error names its file.
    let mut parsed = Vec::with_capacity(list.len());
    for (name, text) in &list {
        match tera::Template::new(name, None, text) {
            Ok(t) => parsed.push((name.clone(), t)),
            Err(e) => {
                let msg = error_chain(&e);
                return Err(match files.iter().find(|(n, _)| n == name) {
                    Some((_, p)) => {
                        Error::Usage(format!("{}: template syntax error: {msg}", p.display()))
                    }
                    None => Error::Internal(format!("built-in template {name}: {msg}")),
                });
            }
        }
    }
    // What the sandbox forbids (recursion, unknown includes, get_env, ...).
    if let Err((name, msg)) = sandbox::check(&parsed) {
        return Err(match files.iter().find(|(n, _)| *n == name) {
            Some((_, p)) => Error::Usage(format!("{}: {msg}", p.display())),
            None => match templates {
                Some(d) => Error::Usage(format!("templates in {} ({name}): {msg}", d.display())),
                None => Error::Internal(format!("built-in template {name}: {msg}")),
            },
        });
    }
    let mut tera = tera::Tera::default();
    sandbox::harden(&mut tera);
    tera.add_raw_templates(list).map_err(|e| {
        let msg = error_chain(&e);
        match templates {
            Some(d) => Error::Usage(format!("templates in {}: {msg}", d.display())),
            None => Error::Internal(format!("built-in templates: {msg}")),
        }
    })?;
    Ok(Templates {
        tera,
        dir: templates,
        files,
    })
}

/// Tera with the built-in templates, each replaced by the file of the same name in
/// `templates` when present; other `*.tera` files there are added (as partials).
pub fn load_templates(templates: Option<&Path>) -> Result<tera::Tera> {
    Ok(load(templates)?.tera)
}

/// Load and parse the templates as [`write_outputs`](crate::report::write_outputs) will, without rendering: for
/// checking a templates folder before computing anything. A missing folder, an
/// unreadable file or a Tera syntax error is an [`Error::Usage`] naming it.
pub fn check_templates(templates: Option<&Path>) -> Result<()> {
    load(templates).map(|_| ())
}

/// A Tera error with its causes, `: `-separated.
pub(super) fn error_chain(e: &tera::Error) -> String {
    let mut msg = e.to_string();
    let mut src = std::error::Error::source(e);
    while let Some(s) = src {
        msg.push_str(": ");
        msg.push_str(&s.to_string());
        src = s.source();
    }
    msg
}
