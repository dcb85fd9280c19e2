//! Opening the files a suite names: the suite file itself and an external agent's files
//! (its program, the scripts among its arguments, `files:`).
//!
//! They are opened the same way: regular files only (a FIFO, a device, a socket or a
//! folder is refused by what it is, checked both before opening and on the opened file, so
//! a file swapped in between is caught), opened with `O_NONBLOCK` so that a FIFO never
//! blocks the open, and read in a stream within a size limit, never more than the limit
//! plus one chunk in memory. A model file (`tabular_mdp: { from }`) is opened beneath the
//! suite's folder without following any link ([`read_beneath`]).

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
    /// A symbolic link on the way (its path as written), not followed.
    Link(String),
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileError::Os(e) => f.write_str(e),
            FileError::NotRegular(what) => write!(f, "not a regular file ({what})"),
            FileError::TooBig(n, limit) => {
                write!(f, "the file has {n} bytes or more; the limit is {limit}")
            }
            FileError::Link(p) => write!(
                f,
                "`{}` is a symbolic link, and links are not followed",
                crate::text::visible(p, false)
            ),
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

/// The whole regular file at `rel` beneath the folder `base`, of at most `limit` bytes,
/// without following a symbolic link anywhere in `rel` (each folder and the file are
/// opened relative to the one before, with `O_NOFOLLOW`), nor blocking on a FIFO; `rel`
/// holds only plain names (no `..`, checked by the caller).
pub fn read_beneath(base: &Path, rel: &Path, limit: u64) -> Result<Vec<u8>, FileError> {
    use std::ffi::CString;
    use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
    use std::os::unix::ffi::OsStrExt;
    let os = |e: std::io::Error| FileError::Os(e.to_string());
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let mut dir: OwnedFd = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_DIRECTORY | libc::O_CLOEXEC)
        .open(base)
        .map_err(os)?
        .into();
    let names: Vec<&std::ffi::OsStr> = rel
        .components()
        .filter_map(|c| match c {
            std::path::Component::Normal(n) => Some(n),
            _ => None,
        })
        .collect();
    let Some((last, folders)) = names.split_last() else {
        return Err(FileError::NotRegular("a folder"));
    };
    let mut walked = std::path::PathBuf::new();
    let open =
        |dir: &OwnedFd, name: &std::ffi::OsStr, flags: libc::c_int, walked: &std::path::Path| {
            let c = CString::new(name.as_bytes()).map_err(|e| FileError::Os(e.to_string()))?;
            // SAFETY: a valid folder descriptor and a NUL-terminated name.
            let fd = unsafe {
                libc::openat(
                    dir.as_raw_fd(),
                    c.as_ptr(),
                    flags | libc::O_NOFOLLOW | libc::O_CLOEXEC,
                )
            };
            if fd < 0 {
                let e = std::io::Error::last_os_error();
                // A link refused by `O_NOFOLLOW` (`ELOOP`, or `ENOTDIR` with `O_DIRECTORY`).
                if lstat_at(dir, &c).is_ok_and(|st| st.st_mode & libc::S_IFMT == libc::S_IFLNK) {
                    return Err(FileError::Link(walked.display().to_string()));
                }
                return Err(match e.raw_os_error() {
                    Some(libc::ELOOP) => FileError::Link(walked.display().to_string()),
                    Some(libc::ENOTDIR) if flags & libc::O_DIRECTORY != 0 => {
                        FileError::Os(format!("`{}` is not a folder", walked.display()))
                    }
                    _ => FileError::Os(e.to_string()),
                });
            }
            // SAFETY: `fd` was just opened and is owned here.
            Ok(unsafe { OwnedFd::from_raw_fd(fd) })
        };
    for name in folders {
        walked.push(name);
        dir = open(&dir, name, libc::O_RDONLY | libc::O_DIRECTORY, &walked)?;
    }
    walked.push(last);
    // What it is before opening it (a device is not opened), then on the opened file.
    let c = CString::new(last.as_bytes()).map_err(|e| FileError::Os(e.to_string()))?;
    let st = lstat_at(&dir, &c).map_err(os)?;
    match st.st_mode & libc::S_IFMT {
        libc::S_IFREG => {}
        libc::S_IFLNK => return Err(FileError::Link(walked.display().to_string())),
        libc::S_IFDIR => return Err(FileError::NotRegular("a folder")),
        libc::S_IFIFO => return Err(FileError::NotRegular("a FIFO")),
        libc::S_IFSOCK => return Err(FileError::NotRegular("a socket")),
        libc::S_IFCHR => return Err(FileError::NotRegular("a character device")),
        libc::S_IFBLK => return Err(FileError::NotRegular("a block device")),
        _ => return Err(FileError::NotRegular("not a regular file")),
    }
    let file = File::from(open(
        &dir,
        last,
        libc::O_RDONLY | libc::O_NONBLOCK,
        &walked,
    )?);
    let m = file.metadata().map_err(os)?;
    if !m.is_file() {
        return Err(FileError::NotRegular(kind(&m.file_type())));
    }
    if m.len() > limit {
        return Err(FileError::TooBig(m.len(), limit));
    }
    let mut out = Vec::with_capacity(m.len() as usize);
    file.take(limit + 1).read_to_end(&mut out).map_err(os)?;
    if out.len() as u64 > limit {
        return Err(FileError::TooBig(out.len() as u64, limit));
    }
    Ok(out)
}

/// `fstatat` of `name` in folder `dir`, not following a link.
fn lstat_at(dir: &std::os::fd::OwnedFd, name: &std::ffi::CStr) -> std::io::Result<libc::stat> {
    use std::os::fd::AsRawFd;
    // SAFETY: a zeroed `stat` filled by `fstatat` on a valid folder and a NUL-ended name.
    let mut st: libc::stat = unsafe { std::mem::zeroed() };
    let r = unsafe {
        libc::fstatat(
            dir.as_raw_fd(),
            name.as_ptr(),
            &mut st,
            libc::AT_SYMLINK_NOFOLLOW,
        )
    };
    if r == 0 {
        Ok(st)
    } else {
        Err(std::io::Error::last_os_error())
    }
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

    #[test]
    fn files_beneath_a_folder_are_read_without_following_links() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("sub")).unwrap();
        std::fs::write(d.join("sub/m.json"), b"{}").unwrap();
        assert_eq!(read_beneath(d, Path::new("sub/m.json"), 2).unwrap(), b"{}");
        assert_eq!(
            read_beneath(d, Path::new("sub/m.json"), 1),
            Err(FileError::TooBig(2, 1))
        );
        std::os::unix::fs::symlink(d.join("sub"), d.join("link")).unwrap();
        std::os::unix::fs::symlink(d.join("sub/m.json"), d.join("m.json")).unwrap();
        assert_eq!(
            read_beneath(d, Path::new("link/m.json"), 9),
            Err(FileError::Link("link".into()))
        );
        assert_eq!(
            read_beneath(d, Path::new("m.json"), 9),
            Err(FileError::Link("m.json".into()))
        );
        assert_eq!(
            read_beneath(d, Path::new("sub"), 9),
            Err(FileError::NotRegular("a folder"))
        );
    }
}
