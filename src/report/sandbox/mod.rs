//! The template sandbox: what a templates folder handed in by a stranger may do.
//!
//! * Templates are read only from the folder itself: every file must be a regular file
//!   (a symlink is refused, whatever it points to), at most [`MAX_TEMPLATE_BYTES`] long,
//!   and at most [`MAX_TEMPLATES`] of them. Tera is built from these strings in memory,
//!   so an `include`, `import` or `extends` can only name one of them; a name that is
//!   not one (an absolute path, `../x`) is refused when the folder is loaded.
//! * No function reads the file system or the environment: `get_env` is replaced by one
//!   that fails, and the crate's Tera has no `now`/`get_random` (no default features).
//!   A template that calls them is refused when it is loaded.
//! * Rendering is bounded: include, import and macro recursion is refused when loaded
//!   (a cycle in the call graph), `for` loops nest at most [`MAX_LOOP_DEPTH`] deep in a
//!   template, `range` yields at most [`MAX_RANGE`] numbers per call and
//!   [`MAX_RANGE_TOTAL`] per rendering, `concat` at most [`MAX_RANGE_TOTAL`] items, a
//!   rendered file at most [`MAX_OUTPUT_BYTES`], and a rendering that runs longer than
//!   [`MAX_RENDER_SECONDS`] or grows the process by more than [`MAX_RENDER_MEMORY`] bytes
//!   is stopped with an error. Rendering happens before anything is written, so hitting
//!   a limit leaves the output folder as it was.
//!
//! Everything static ([`check`]) runs in `check_templates`, before any computing.

mod check;

pub use check::check;
use std::cell::Cell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The most templates a folder may hold.
pub const MAX_TEMPLATES: usize = 200;
/// The largest template file.
pub const MAX_TEMPLATE_BYTES: u64 = 1 << 20;
/// The deepest nesting of `for` loops inside one template.
pub const MAX_LOOP_DEPTH: usize = 4;
/// The most numbers one `range` call yields.
pub const MAX_RANGE: i64 = 100_000;
/// The most numbers all `range` calls of one rendering yield (and the longest `concat`).
pub const MAX_RANGE_TOTAL: i64 = 1_000_000;
/// The largest rendered file.
pub const MAX_OUTPUT_BYTES: usize = 64 << 20;
/// The longest a rendering may run.
pub const MAX_RENDER_SECONDS: u64 = 60;
/// The most a rendering may grow the process's resident memory.
pub const MAX_RENDER_MEMORY: u64 = 1 << 30;

/// Functions a template may not call (they read the environment, the clock or entropy).
const FORBIDDEN: &[&str] = &["get_env", "now", "get_random"];

/// Read one template file of a folder: a regular file (never a symlink) of bounded size.
pub fn read_template(p: &Path) -> Result<String, String> {
    let m = std::fs::symlink_metadata(p).map_err(|e| format!("cannot read template: {e}"))?;
    if m.file_type().is_symlink() {
        return Err(
            "a symlink; templates must be regular files inside the templates folder".into(),
        );
    }
    if !m.is_file() {
        return Err("cannot read template: not a regular file".into());
    }
    if m.len() > MAX_TEMPLATE_BYTES {
        return Err(format!(
            "{} bytes, more than the {MAX_TEMPLATE_BYTES} a template may have",
            m.len()
        ));
    }
    std::fs::read_to_string(p).map_err(|e| format!("cannot read template: {e}"))
}

/// The `*.tera` files of a folder (sorted), at most [`MAX_TEMPLATES`].
pub fn list_folder(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| format!("cannot read the templates folder: {e}"))? {
        let Ok(e) = e else { continue };
        let p = e.path();
        if p.extension().is_some_and(|x| x == "tera") {
            v.push(p);
            if v.len() > MAX_TEMPLATES {
                return Err(format!(
                    "more than {MAX_TEMPLATES} templates in the templates folder"
                ));
            }
        }
    }
    v.sort();
    Ok(v)
}

/// The folder a suite's `report.templates` names, which must lie inside the suite
/// file's folder tree (after resolving symlinks); the command line's `--templates` is
/// not restricted.
pub fn suite_templates_dir(suite_file: &Path, rel: &str) -> Result<PathBuf, String> {
    let rp = Path::new(rel);
    if rp.is_absolute()
        || rp
            .components()
            .any(|c| matches!(c, std::path::Component::ParentDir))
    {
        return Err(format!(
            "report.templates: `{rel}` must be a folder inside the suite file's folder (no absolute path, no `..`); name another folder with --templates"
        ));
    }
    let base = match suite_file.parent() {
        Some(b) if !b.as_os_str().is_empty() => b.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let dir = base.join(rp);
    if let (Ok(b), Ok(d)) = (base.canonicalize(), dir.canonicalize())
        && !d.starts_with(&b)
    {
        return Err(format!(
            "report.templates: `{rel}` resolves to {} outside the suite file's folder {} (a symlink?); name it with --templates to use it",
            d.display(),
            b.display()
        ));
    }
    Ok(dir)
}

/// Register the sandboxed functions and filters on `tera`.
pub fn harden(tera: &mut tera::Tera) {
    tera.register_function("get_env", |_: &HashMap<String, tera::Value>| {
        Err(tera::Error::msg(
            "get_env is disabled: templates cannot read the environment",
        ))
    });
    tera.register_function("range", range);
    tera.register_filter("concat", concat);
}

thread_local! {
    /// Numbers `range` may still yield in this thread's rendering.
    static BUDGET: Cell<i64> = const { Cell::new(MAX_RANGE_TOTAL) };
}

fn int_arg(
    args: &HashMap<String, tera::Value>,
    k: &str,
    default: Option<i64>,
) -> tera::Result<i64> {
    match args.get(k) {
        Some(v) => v
            .as_i64()
            .ok_or_else(|| tera::Error::msg(format!("range: `{k}` must be an integer, found {v}"))),
        None => default.ok_or_else(|| tera::Error::msg(format!("range: `{k}` is required"))),
    }
}

fn range(args: &HashMap<String, tera::Value>) -> tera::Result<tera::Value> {
    let start = int_arg(args, "start", Some(0))?;
    let end = int_arg(args, "end", None)?;
    let step = int_arg(args, "step_by", Some(1))?;
    if step <= 0 {
        return Err(tera::Error::msg("range: `step_by` must be positive"));
    }
    let n = if end > start {
        (end as i128 - start as i128 + step as i128 - 1) / step as i128
    } else {
        0
    };
    if n > MAX_RANGE as i128 {
        return Err(tera::Error::msg(format!(
            "range: {n} numbers, more than the {MAX_RANGE} a range may yield"
        )));
    }
    let n = n as i64;
    let left = BUDGET.with(|b| {
        let left = b.get() - n;
        b.set(left);
        left
    });
    if left < 0 {
        return Err(tera::Error::msg(format!(
            "range: the rendering asked for more than {MAX_RANGE_TOTAL} numbers in all (nested loops?)"
        )));
    }
    Ok(tera::Value::Array(
        (0..n).map(|i| (start + i * step).into()).collect(),
    ))
}

fn concat(value: &tera::Value, args: &HashMap<String, tera::Value>) -> tera::Result<tera::Value> {
    let mut arr = match value {
        tera::Value::Array(a) => a.clone(),
        _ => return Err(tera::Error::msg("concat: expected an array")),
    };
    match args.get("with") {
        Some(tera::Value::Array(w)) => arr.extend(w.iter().cloned()),
        Some(v) => arr.push(v.clone()),
        None => return Err(tera::Error::msg("concat: `with` is required")),
    }
    if arr.len() as i64 > MAX_RANGE_TOTAL {
        return Err(tera::Error::msg(format!(
            "concat: more than {MAX_RANGE_TOTAL} items"
        )));
    }
    Ok(tera::Value::Array(arr))
}

/// Bounds of one rendering.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    pub seconds: f64,
    pub memory: u64,
    pub output: usize,
}

/// The bounds reports are rendered with.
pub const BOUNDS: Bounds = Bounds {
    seconds: MAX_RENDER_SECONDS as f64,
    memory: MAX_RENDER_MEMORY,
    output: MAX_OUTPUT_BYTES,
};

/// Render `name` on a thread of its own with a large stack, bounded in time and memory.
pub fn render(tera: &tera::Tera, name: &str, ctx: &tera::Context) -> Result<String, String> {
    render_bounded(tera, name, ctx, BOUNDS)
}

/// [`render`] with explicit bounds.
pub fn render_bounded(
    tera: &tera::Tera,
    name: &str,
    ctx: &tera::Context,
    bounds: Bounds,
) -> Result<String, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    let (t, n, c) = (tera.clone(), name.to_string(), ctx.clone());
    let spawned = std::thread::Builder::new()
        .name("render".into())
        .stack_size(256 << 20)
        .spawn(move || {
            let r = t.render(&n, &c).map_err(|e| super::error_chain(&e));
            let _ = tx.send(r);
        });
    if spawned.is_err() {
        // No thread to spare: render here (the static checks still bound recursion).
        return tera
            .render(name, ctx)
            .map_err(|e| super::error_chain(&e))
            .and_then(|s| check_size(name, s, bounds.output));
    }
    let start = std::time::Instant::now();
    let base = resident_bytes();
    loop {
        match rx.recv_timeout(std::time::Duration::from_millis(50)) {
            Ok(r) => return r.and_then(|s| check_size(name, s, bounds.output)),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err("the rendering stopped without a result".into());
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
        }
        if start.elapsed().as_secs_f64() >= bounds.seconds {
            return Err(format!(
                "the rendering ran longer than {} s; stopped",
                bounds.seconds
            ));
        }
        if let (Some(b), Some(now)) = (base, resident_bytes())
            && now.saturating_sub(b) > bounds.memory
        {
            return Err(format!(
                "the rendering used more than {} MB of memory; stopped",
                bounds.memory >> 20
            ));
        }
    }
}

fn check_size(name: &str, s: String, limit: usize) -> Result<String, String> {
    if s.len() > limit {
        return Err(format!(
            "{name} rendered to {} bytes, more than the {limit} a report may have",
            s.len()
        ));
    }
    Ok(s)
}

/// The process's resident memory in bytes, where the platform tells (Linux).
fn resident_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = s.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

#[cfg(test)]
mod tests {
    use crate::error::Error;
    use crate::report::{check_templates, write_outputs};
    use std::path::Path;

    fn folder(files: &[(&str, &str)]) -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        for (n, t) in files {
            std::fs::write(d.path().join(n), t).unwrap();
        }
        d
    }

    fn refused(files: &[(&str, &str)], needle: &str) {
        let d = folder(files);
        let e = check_templates(Some(d.path())).unwrap_err();
        assert!(matches!(e, Error::Usage(_)), "{e}");
        assert!(e.to_string().contains(needle), "{needle}: {e}");
    }

    /// Renders with the snapshot results into a fresh folder; returns the error text.
    fn render_error(files: &[(&str, &str)]) -> String {
        let d = folder(files);
        check_templates(Some(d.path())).unwrap();
        let out = d.path().join("out");
        let r = crate::report::tests::snapshot_results();
        let e = write_outputs(&r, &out, Some(d.path())).unwrap_err();
        assert!(matches!(e, Error::Usage(_)), "{e}");
        assert!(!out.join("report.md").exists());
        e.to_string()
    }

    #[test]
    fn templates_cannot_read_the_environment_or_files() {
        refused(
            &[("report.md.tera", "{{ get_env(name=\"HOME\") }}")],
            "get_env",
        );
        refused(
            &[("report.md.tera", "{{ now() }}")],
            "`now` is not available",
        );
        refused(
            &[("report.md.tera", "{% include \"/etc/passwd\" %}")],
            "is not a template of this folder",
        );
        refused(
            &[("report.md.tera", "{% include \"../secret.tera\" %}")],
            "is not a template of this folder",
        );
        refused(
            &[("report.md.tera", "{% import \"../m.tera\" as m %}x")],
            "is not a template of this folder",
        );
    }

    #[cfg(unix)]
    #[test]
    fn symlinked_templates_are_refused() {
        let outside = tempfile::tempdir().unwrap();
        let secret = outside.path().join("secret.txt");
        std::fs::write(&secret, "secret").unwrap();
        let d = tempfile::tempdir().unwrap();
        std::os::unix::fs::symlink(&secret, d.path().join("report.md.tera")).unwrap();
        let e = check_templates(Some(d.path())).unwrap_err();
        assert!(e.to_string().contains("a symlink"), "{e}");
        let d = tempfile::tempdir().unwrap();
        std::os::unix::fs::symlink(&secret, d.path().join("_leak.tera")).unwrap();
        let e = check_templates(Some(d.path())).unwrap_err();
        assert!(e.to_string().contains("a symlink"), "{e}");
    }

    #[test]
    fn recursion_is_refused_when_loading() {
        refused(
            &[("report.md.tera", "{% include \"report.md.tera\" %}")],
            "recursion",
        );
        refused(
            &[
                ("_a.tera", "{% include \"_b.tera\" %}"),
                ("_b.tera", "{% include \"_a.tera\" %}"),
            ],
            "recursion",
        );
        refused(
            &[(
                "report.md.tera",
                "{% macro f(n) %}{{ self::f(n=n) }}{% endmacro f %}{{ self::f(n=1) }}",
            )],
            "recursion",
        );
        refused(
            &[
                (
                    "_m.tera",
                    "{% macro g() %}{% include \"_i.tera\" %}{% endmacro g %}",
                ),
                ("_i.tera", "{% import \"_m.tera\" as m %}{{ m::g() }}"),
            ],
            "recursion",
        );
    }

    #[test]
    fn loops_and_ranges_are_bounded() {
        refused(
            &[(
                "report.md.tera",
                "{% for i in range(end=100000000) %}x{% endfor %}",
            )],
            "range(end=100000000)",
        );
        let deep = "{% for a in experiments %}{% for b in experiments %}{% for c in experiments %}{% for d in experiments %}{% for e in experiments %}x{% endfor %}{% endfor %}{% endfor %}{% endfor %}{% endfor %}";
        refused(&[("report.md.tera", deep)], "nested more than");
        refused(
            &[(
                "report.md.tera",
                "{% set s = \"x\" %}{% for i in range(end=64) %}{% set_global s = s ~ s %}{% endfor %}",
            )],
            "grow without bound",
        );
        refused(
            &[(
                "report.md.tera",
                "{% set a = [1] %}{% for i in range(end=64) %}{% set_global a = a | concat(with=a) %}{% endfor %}",
            )],
            "grow without bound",
        );
        // Bounds that depend on data are found while rendering, before any write.
        let e = render_error(&[(
            "report.md.tera",
            "{% set n = 100000000 %}{% for i in range(end=n) %}x{% endfor %}",
        )]);
        assert!(e.contains("more than the 100000 a range may yield"), "{e}");
        let e = render_error(&[(
            "report.md.tera",
            "{% for i in range(end=2000) %}{% for j in range(end=2000) %}{% endfor %}{% endfor %}",
        )]);
        assert!(e.contains("nested loops"), "{e}");
    }

    #[test]
    fn rendering_is_bounded_in_time_memory_and_size() {
        let mut tera = tera::Tera::default();
        super::harden(&mut tera);
        let four = "{% for a in l %}{% for b in l %}{% for c in l %}{% for d in l %}{% endfor %}{% endfor %}{% endfor %}{% endfor %}";
        tera.add_raw_template("slow", four).unwrap();
        tera.add_raw_template("big", "{% for a in l %}xxxxxxxxxx{% endfor %}")
            .unwrap();
        let mut ctx = tera::Context::new();
        ctx.insert("l", &(0..1000).collect::<Vec<u32>>());
        let tight = super::Bounds {
            seconds: 0.3,
            memory: super::MAX_RENDER_MEMORY,
            output: 1000,
        };
        let t = std::time::Instant::now();
        let e = super::render_bounded(&tera, "slow", &ctx, tight).unwrap_err();
        assert!(e.contains("ran longer than"), "{e}");
        assert!(t.elapsed().as_secs() < 5);
        let e = super::render_bounded(&tera, "big", &ctx, tight).unwrap_err();
        assert!(e.contains("10000 bytes, more than the 1000"), "{e}");
        let ok = super::render_bounded(&tera, "big", &ctx, super::BOUNDS).unwrap();
        assert_eq!(ok.len(), 10_000);
    }

    #[test]
    fn a_suite_folder_must_lie_inside_the_suite_tree() {
        let d = tempfile::tempdir().unwrap();
        let suite = d.path().join("s.yaml");
        assert!(super::suite_templates_dir(&suite, "t").is_ok());
        for bad in ["../t", "/etc", "a/../../t"] {
            let e = super::suite_templates_dir(&suite, bad).unwrap_err();
            assert!(e.contains("inside the suite file's folder"), "{bad}: {e}");
        }
        #[cfg(unix)]
        {
            let outside = tempfile::tempdir().unwrap();
            std::os::unix::fs::symlink(outside.path(), d.path().join("link")).unwrap();
            let e = super::suite_templates_dir(&suite, "link").unwrap_err();
            assert!(e.contains("outside the suite file's folder"), "{e}");
        }
        assert!(super::suite_templates_dir(Path::new("s.yaml"), "t").is_ok());
    }
}
