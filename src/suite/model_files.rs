//! Reading the model files a suite names (`tabular_mdp: { from: model.json }`): resolved
//! against the suite's folder and opened beneath it without following links
//! ([`crate::suite::file::read_beneath`]), at most [`MAX_MODEL_FILE_BYTES`] (checked
//! before reading), parsed and checked by [`crate::run::env::model_file`]; each file is
//! read once per load.

use crate::run::env::model_file::{self, Format, ModelFile};
use crate::suite::file::{self, FileError};
use crate::suite::limits::MAX_MODEL_FILE_BYTES;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::sync::Arc;

/// The model files read during one load, by the path as written: the model or the problem.
pub type ModelFiles = RefCell<BTreeMap<String, Result<Arc<ModelFile>, String>>>;

/// The model file `from` (free of path problems: relative, inside the folder) beneath
/// `base`, the suite's folder.
pub fn load(
    from: &str,
    base: &std::path::Path,
    seen: &ModelFiles,
) -> Result<Arc<ModelFile>, String> {
    seen.borrow_mut()
        .entry(from.to_string())
        .or_insert_with(|| read(from, base))
        .clone()
}

fn read(from: &str, base: &std::path::Path) -> Result<Arc<ModelFile>, String> {
    if let Some(m) = model_file::path_problem(from) {
        return Err(m);
    }
    let format = Format::of(from)?;
    let shown = crate::text::visible(from, false);
    let bytes =
        file::read_beneath(base, std::path::Path::new(from), MAX_MODEL_FILE_BYTES).map_err(
            |e| match e {
                FileError::TooBig(n, limit) => format!(
                    "the model file `{shown}` has {n} bytes or more; a model file may have at most {limit}"
                ),
                e => format!(
                    "cannot read the model file `{shown}` (relative to the suite's folder): {e}"
                ),
            },
        )?;
    model_file::parse(&bytes, format, from).map(Arc::new)
}
