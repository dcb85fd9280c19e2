//! Opening the files a suite names: the suite file itself and an external agent's files
//! (its program, the scripts among its arguments, `files:`).
//!
//! They are opened the same way: regular files only (a FIFO, a device, a socket or a
//! folder is refused by what it is, checked both before opening and on the opened file, so
//! a file swapped in between is caught), opened with `O_NONBLOCK` so that a FIFO never
//! blocks the open, and read in a stream within a size limit, never more than the limit
//! plus one chunk in memory.

use sha2::{Digest, Sha256};
use std::fs::{File, FileType};
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

/// Why a file was not read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FileError {
    /// The system's error (no such file, permission denied, ...).
    Os(String),
    /// Not a regular file: what it is (`a FIFO`, `a folder`, ...).
    NotRegular(&'static str),
    /// More bytes than the limit: (bytes found, or at least this many; the limit).
    TooBig(u64, u64),
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileError::Os(e) => f.write_str(e),
            FileError::NotRegular(what) => write!(f, "not a regular file ({what})"),
            FileError::TooBig(n, limit) => {
                write!(f, "the file has {n} bytes or more; the limit is {limit}")
            }
        }
    }
}

/// What a file of type `t` is, in words.
pub fn kind(t: &FileType) -> &'static str {
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// Open `path` (links followed) for reading if it is a regular file, without blocking.
/// Returns the file and its size.
pub fn open_regular(path: &Path) -> Result<(File, u64), FileError> {
    let before = std::fs::metadata(path).map_err(|e| FileError::Os(e.to_string()))?;
    if !before.is_file() {
        return Err(FileError::NotRegular(kind(&before.file_type())));
    }
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_CLOEXEC)
        .open(path)
        .map_err(|e| FileError::Os(e.to_string()))?;
    let m = file.metadata().map_err(|e| FileError::Os(e.to_string()))?;
    if !m.is_file() {
        return Err(FileError::NotRegular(kind(&m.file_type())));
    }
    Ok((file, m.len()))
}

/// Feed the bytes of the regular file at `path` to `sink` in chunks, at most `limit`
/// bytes (a larger file is refused, even one that grows while it is read). Returns the
/// number of bytes read.
pub fn stream(path: &Path, limit: u64, sink: &mut dyn FnMut(&[u8])) -> Result<u64, FileError> {
    let (file, len) = open_regular(path)?;
    if len > limit {
        return Err(FileError::TooBig(len, limit));
    }
    let mut buf = vec![0u8; 64 << 10];
    let mut total = 0u64;
    let mut r = file.take(limit + 1);
    loop {
        let n = match r.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(FileError::Os(e.to_string())),
        };
        total += n as u64;
        if total > limit {
            return Err(FileError::TooBig(total, limit));
        }
        sink(&buf[..n]);
    }
    Ok(total)
}

/// The whole regular file at `path`, of at most `limit` bytes.
pub fn read(path: &Path, limit: u64) -> Result<Vec<u8>, FileError> {
    let mut out = Vec::new();
    stream(path, limit, &mut |b| out.extend_from_slice(b))?;
    Ok(out)
}

/// The SHA-256 of the regular file at `path` (of at most `limit` bytes) and its size,
/// computed in a stream.
pub fn sha256(path: &Path, limit: u64) -> Result<([u8; 32], u64), FileError> {
    let mut h = Sha256::new();
    let n = stream(path, limit, &mut |b| h.update(b))?;
    Ok((h.finalize().into(), n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_files_are_read_within_their_limit_and_the_rest_refused() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a");
        std::fs::write(&f, b"hello").unwrap();
        assert_eq!(read(&f, 5).unwrap(), b"hello");
        assert_eq!(read(&f, 4), Err(FileError::TooBig(5, 4)));
        assert_eq!(
            sha256(&f, 5).unwrap().0,
            <[u8; 32]>::from(Sha256::digest(b"hello"))
        );
        assert_eq!(read(dir.path(), 10), Err(FileError::NotRegular("a folder")));
        assert_eq!(
            read(Path::new("/dev/zero"), 10),
            Err(FileError::NotRegular("a character device"))
        );
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: creating a FIFO at a fresh path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert_eq!(read(&fifo, 10), Err(FileError::NotRegular("a FIFO")));
        assert!(matches!(
            read(&dir.path().join("missing"), 10),
            Err(FileError::Os(_))
        ));
    }
}
