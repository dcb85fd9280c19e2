//! Reports: Tera templates rendering results to Markdown and HTML, with SVG figures.

use crate::analysis::Results;
use crate::error::Result;
use std::path::{Path, PathBuf};

/// Write results.json, curves.csv, report.md, report.html and figures into `out_dir`.
pub fn write_outputs(
    results: &Results,
    out_dir: &Path,
    templates: Option<&Path>,
) -> Result<Vec<PathBuf>> {
    let _ = (results, out_dir, templates);
    todo!()
}

/// Re-render the reports of `dir` from its results.json.
pub fn render_from_dir(dir: &Path, templates: Option<&Path>) -> Result<Vec<PathBuf>> {
    let _ = (dir, templates);
    todo!()
}
