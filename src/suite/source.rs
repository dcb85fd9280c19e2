//! The suite file as bytes and as a name: read within its size limit (a regular file
//! only, never blocking), and named in diagnostics and outputs without absolute paths.

use crate::error::{Diagnostic, Error, Result};
use crate::suite::file;
use crate::suite::limits::MAX_FILE_BYTES;

/// Read a suite file: a regular file (a FIFO, a device or a folder is refused without
/// reading it, and never blocks; [`file`]) of at most [`MAX_FILE_BYTES`].
pub(super) fn read_suite_file(name: &str) -> Result<Vec<u8>> {
    file::read(std::path::Path::new(name), MAX_FILE_BYTES).map_err(|e| match e {
        file::FileError::TooBig(n, _) => Error::Invalid(vec![Diagnostic {
            file: display_path(name),
            line: None,
            path: String::new(),
            message: format!(
                "the file has {n} bytes or more; a suite file may have at most {MAX_FILE_BYTES}"
            ),
        }]),
        e => Error::Usage(format!("cannot read suite file {name}: {e}")),
    })
}

/// How a suite file is named in diagnostics and outputs: relative to the current folder
/// (`./a.yaml` is `a.yaml`); an absolute path outside it is reduced to the file name, so
/// no absolute path reaches a report.
pub fn display_path(file: &str) -> String {
    let p = std::path::Path::new(file);
    let rel = if p.is_absolute() {
        match std::env::current_dir()
            .ok()
            .and_then(|cwd| p.strip_prefix(cwd).ok().map(|r| r.to_path_buf()))
        {
            Some(r) => r,
            None => p
                .file_name()
                .map(std::path::PathBuf::from)
                .unwrap_or_else(|| p.to_path_buf()),
        }
    } else {
        p.components()
            .filter(|c| !matches!(c, std::path::Component::CurDir))
            .collect()
    };
    rel.to_string_lossy().into_owned()
}
