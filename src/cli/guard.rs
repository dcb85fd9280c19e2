//! The checks the commands make on their folders before any work: a cache folder that is
//! a folder, an output folder holding another suite's results (`--force`), the folder
//! `rlsuite report` is given, the suite's own template folder; and the command line that
//! computes what is missing (shown by `status` and `--merge`).

use crate::error::Error;
use crate::exec::emit::quote;
use crate::suite::plan::Plan;
use std::path::{Path, PathBuf};

/// A cache folder must be a folder (or not exist yet), not a file or a symlink, and
/// rlsuite's own cache (its `CACHEDIR.TAG`) unless it is empty: rlsuite writes its
/// packs into, and `cache prune` deletes from, no folder of someone else's.
pub fn check_cache_dir(dir: &Path) -> Result<(), Error> {
    if std::fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir())
        && !crate::exec::cache::is_rlsuite_cache(dir)
    {
        // What another rlsuite process creating this cache right now has made before
        // its tag is in place (shards of a job array start together): its folders and
        // the tag's temporary file.
        let being_created = |name: &str, dir: bool| {
            (dir && (name == crate::exec::pack::PACKS || name == "shards"))
                || (!dir
                    && name
                        .strip_prefix(".CACHEDIR.TAG")
                        .is_some_and(crate::exec::cache::is_temporary_tail))
        };
        let mut held: Vec<String> = std::fs::read_dir(dir)
            .map(|rd| {
                rd.flatten()
                    .filter(|e| {
                        let d = e.file_type().is_ok_and(|t| t.is_dir());
                        !being_created(&e.file_name().to_string_lossy(), d)
                    })
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        held.sort();
        if !held.is_empty() {
            return Err(Error::Usage(format!(
                "{} is not an rlsuite cache: it holds {} {} ({}) and no CACHEDIR.TAG of rlsuite's; rlsuite uses as its cache only a new or empty folder or one of its own caches (a copied cache keeps its CACHEDIR.TAG): choose another --cache",
                dir.display(),
                held.len(),
                if held.len() == 1 { "entry" } else { "entries" },
                crate::outdir::owned::few(&held)
            )));
        }
    }
    match std::fs::symlink_metadata(dir) {
        Ok(m) if !m.is_dir() => Err(Error::Usage(format!(
            "cannot use {} as the cache folder: it exists and is not a folder{}",
            dir.display(),
            if m.file_type().is_symlink() {
                " (a symlink)"
            } else {
                ""
            }
        ))),
        _ => Ok(()),
    }
}

/// `rlsuite run SUITE [--set ...] --cache DIR`, to show how to compute a missing shard.
pub fn rerun_prefix(suite: &str, set: &[String], allow_large: bool, cache: &Path) -> String {
    let mut s = format!("rlsuite run {}", quote(suite));
    for o in set {
        s.push_str(" --set ");
        s.push_str(&quote(o));
    }
    if allow_large {
        s.push_str(" --allow-large");
    }
    s.push_str(" --cache ");
    s.push_str(&quote(&cache.to_string_lossy()));
    s
}

/// The suite's own template folder (`report.templates`), relative to the suite file and
/// inside its folder tree.
pub fn suite_templates(plan: &Plan, suite_file: &str) -> Result<Option<PathBuf>, Error> {
    let Some(t) = plan.report.templates.as_ref() else {
        return Ok(None);
    };
    crate::report::sandbox::suite_templates_dir(Path::new(suite_file), t)
        .map(Some)
        .map_err(|m| Error::Usage(format!("{}: {m}", plan.suite.file)))
}

/// `rlsuite report` takes an output folder; its `results.json` named instead is accepted.
pub fn results_folder(dir: PathBuf) -> Result<PathBuf, Error> {
    if !dir.is_file() {
        return Ok(dir);
    }
    if dir.file_name().is_some_and(|n| n == "results.json") {
        let parent = dir.parent().unwrap_or(Path::new(""));
        return Ok(if parent.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            parent.to_path_buf()
        });
    }
    Err(Error::Usage(format!(
        "{} is a file; `rlsuite report` takes the output folder of a run, the one holding results.json (e.g. `cargo run -- report reports/assignment1`)",
        dir.display()
    )))
}

/// Refuse to replace results that came from another suite file or other `--set`
/// overrides (a copy of a suite that kept its `name`, or `--set repetitions=2` without
/// `--out`, would otherwise overwrite a committed report); `--force` skips this.
pub fn check_same_origin(plan: &Plan, out: &Path) -> Result<(), Error> {
    if std::fs::symlink_metadata(out.join("results.json")).is_err() {
        return Ok(());
    }
    // Read as `verify` does: a FIFO, a device or a huge file is not read (its origin is
    // then unknown, and replacing it needs `--force`).
    let theirs = crate::verify::read_results(out).unwrap_or_default();
    let file = theirs.get("file").and_then(|v| v.as_str());
    let overrides: Option<Vec<String>> = theirs
        .get("overrides")
        .and_then(|v| serde_json::from_value(v.clone()).ok());
    let ours = &plan.suite;
    if file == Some(ours.file.as_str()) && overrides.as_ref() == Some(&ours.overrides) {
        return Ok(());
    }
    let describe = |file: Option<&str>, overrides: Option<&Vec<String>>| {
        let sets = match overrides {
            Some(o) if !o.is_empty() => o
                .iter()
                .map(|x| format!("--set {x}"))
                .collect::<Vec<_>>()
                .join(" "),
            Some(_) => "no overrides".to_string(),
            None => "unknown overrides".to_string(),
        };
        format!("{} ({sets})", file.unwrap_or("an unknown suite file"))
    };
    // Where to write instead: a folder named after the suite file, or after the overrides.
    let slug = |s: &str| {
        let mut x: String = s
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        while x.contains("--") {
            x = x.replace("--", "-");
        }
        x.trim_matches('-').to_string()
    };
    // Whole names: overrides too long for a readable name are named by their digest.
    let sets = slug(&ours.overrides.join("-"));
    let sets = if sets.len() <= 60 {
        sets
    } else {
        use sha2::Digest;
        let d = sha2::Sha256::digest(ours.overrides.join("\n").as_bytes());
        let hex: String = d.iter().take(4).map(|b| format!("{b:02x}")).collect();
        format!("set-{hex}")
    };
    let stem = Path::new(&ours.file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| ours.name.clone());
    let mut name = if file != Some(ours.file.as_str()) {
        slug(&stem)
    } else {
        match sets.as_str() {
            "" => format!("{}-no-overrides", ours.name),
            _ => format!("{}-{sets}", ours.name),
        }
    };
    let parent = out.parent().unwrap_or(Path::new("reports"));
    if parent.join(&name) == out {
        name.push_str("-2");
    }
    Err(Error::Usage(format!(
        "{} holds the results of {}; this run is of {} and would replace them. Write elsewhere with `--out {}`, or pass `--force` to replace them",
        out.display(),
        describe(file, overrides.as_ref()),
        describe(Some(&ours.file), Some(&ours.overrides)),
        parent.join(name).display()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cache_folder_is_used_when_empty_tagged_or_being_created_by_rlsuite() {
        let d = tempfile::tempdir().unwrap();
        let c = d.path().join("c");
        assert!(check_cache_dir(&c).is_ok(), "a new folder");
        std::fs::create_dir(&c).unwrap();
        assert!(check_cache_dir(&c).is_ok(), "an empty folder");
        // Another shard is creating it: its folders and the tag's temporary file.
        std::fs::create_dir(c.join("packs")).unwrap();
        std::fs::create_dir(c.join("shards")).unwrap();
        std::fs::write(
            c.join(".CACHEDIR.TAG.tmp-0123456789abcdef0123456789abcdef"),
            "",
        )
        .unwrap();
        assert!(check_cache_dir(&c).is_ok(), "a cache being created");
        for (name, is_dir) in [
            ("notes.txt", false),
            (".CACHEDIR.TAG.tmp-x", false),
            ("packs2", true),
        ] {
            let p = c.join(name);
            if is_dir {
                std::fs::create_dir(&p).unwrap();
            } else {
                std::fs::write(&p, "mine").unwrap();
            }
            let e = check_cache_dir(&c).unwrap_err();
            assert!(e.to_string().contains("not an rlsuite cache"), "{e}");
            assert!(e.to_string().contains(name), "{e}");
            if is_dir {
                std::fs::remove_dir(&p).unwrap();
            } else {
                std::fs::remove_file(&p).unwrap();
            }
        }
        crate::exec::cache::tag(&c);
        std::fs::write(c.join("notes.txt"), "mine").unwrap();
        assert!(check_cache_dir(&c).is_ok(), "rlsuite's own cache");
    }
}
