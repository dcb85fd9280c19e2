//! The docs stay true: every relative link and anchor in README.md, ARCHITECTURE.md and
//! the book (`docs/src/`) resolves; every command in a fenced block marked runnable uses
//! real subcommands and flags and names suites that validate (and runs, for blocks
//! marked `run`); every suite snippet marked as a suite validates; the generated
//! reference chapter is what `rlsuite list --markdown` prints.
//!
//! Markers are HTML comments on the line before a fence, invisible on GitHub and in the
//! book: `<!-- check: run -->` (each `rlsuite ...` / `cargo run -- ...` line is run in a
//! scratch copy of the repository's suites and agents and must exit 0),
//! `<!-- check: validate -->` (the same lines are checked without running them) and
//! `<!-- check: suite -->` before a YAML block (validated as a suite file in `suites/`).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// README.md, ARCHITECTURE.md and every Markdown file of the book.
fn documents() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md"), root().join("ARCHITECTURE.md")];
    let mut book: Vec<PathBuf> = std::fs::read_dir(root().join("docs/src"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    book.sort();
    out.extend(book);
    out
}

/// A fenced block: its info string, the marker before it (if any), its lines, and the
/// line number of its fence.
struct Block {
    info: String,
    marker: Option<String>,
    lines: Vec<String>,
    line: usize,
}

/// The prose (with fenced blocks blanked) and the fenced blocks of a Markdown text.
fn split(text: &str) -> (String, Vec<Block>) {
    let mut prose = String::new();
    let mut blocks = Vec::new();
    let mut open: Option<Block> = None;
    let mut last_prose = String::new();
    for (i, l) in text.lines().enumerate() {
        let fence = l.trim_start().starts_with("```");
        if open.is_some() {
            if fence {
                blocks.extend(open.take());
            } else if let Some(b) = open.as_mut() {
                b.lines.push(l.to_string());
            }
            prose.push('\n');
            continue;
        }
        match fence {
            true => {
                let marker = last_prose
                    .trim()
                    .strip_prefix("<!-- check:")
                    .and_then(|m| m.strip_suffix("-->"))
                    .map(|m| m.trim().to_string());
                open = Some(Block {
                    info: l.trim_start().trim_start_matches('`').trim().to_string(),
                    marker,
                    lines: Vec::new(),
                    line: i + 1,
                });
                prose.push('\n');
            }
            false => {
                prose.push_str(l);
                prose.push('\n');
                if !l.trim().is_empty() {
                    last_prose = l.to_string();
                }
            }
        }
    }
    (prose, blocks)
}

/// GitHub's (and mdBook's) anchor of a heading: lower case, punctuation dropped, spaces
/// to hyphens; repeated headings get `-1`, `-2`, ...
fn anchors(text: &str) -> BTreeSet<String> {
    let (prose, _) = split(text);
    let mut out = BTreeSet::new();
    for l in prose.lines() {
        let Some(h) = l.strip_prefix('#') else {
            continue;
        };
        let h = h.trim_start_matches('#');
        if !h.starts_with(' ') {
            continue;
        }
        let slug: String = h
            .trim()
            .to_lowercase()
            .chars()
            .filter_map(|c| match c {
                ' ' => Some('-'),
                c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
                _ => None,
            })
            .collect();
        let mut s = slug.clone();
        let mut n = 0;
        while out.contains(&s) {
            n += 1;
            s = format!("{slug}-{n}");
        }
        out.insert(s);
    }
    out
}

/// The link targets of Markdown prose, `[text](target)`, outside inline code.
fn links(prose: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, l) in prose.lines().enumerate() {
        // Inline code spans blanked.
        let mut clean = String::new();
        let mut code = false;
        for c in l.chars() {
            if c == '`' {
                code = !code;
            }
            clean.push(if code { ' ' } else { c });
        }
        let mut rest = clean.as_str();
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((i + 1, after[..end].to_string()));
            rest = &after[end..];
        }
    }
    out
}

#[test]
fn every_relative_link_and_anchor_resolves() {
    let mut problems = Vec::new();
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        let (prose, _) = split(&text);
        let name = doc.strip_prefix(root()).unwrap().display().to_string();
        for (line, target) in links(&prose) {
            let target = target.split_whitespace().next().unwrap_or("").to_string();
            if target.is_empty()
                || target.starts_with("http://")
                || target.starts_with("https://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            let (path, anchor) = match target.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (target.as_str(), None),
            };
            let file = if path.is_empty() {
                doc.clone()
            } else {
                doc.parent().unwrap().join(path)
            };
            if !file.exists() {
                problems.push(format!("{name}:{line}: `{target}`: no file {path}"));
                continue;
            }
            if let Some(a) = anchor {
                let Ok(t) = std::fs::read_to_string(&file) else {
                    problems.push(format!("{name}:{line}: `{target}`: anchor into a folder"));
                    continue;
                };
                if !anchors(&t).contains(a) {
                    problems.push(format!("{name}:{line}: `{target}`: no heading #{a}"));
                }
            }
        }
    }
    assert!(
        problems.is_empty(),
        "broken links:\n{}",
        problems.join("\n")
    );
}

/// A scratch copy of what the docs' commands read: suites, agents, scripts, templates,
/// the Python helper.
fn scratch() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for folder in ["suites", "agents", "python", "scripts", "templates"] {
        copy(&root().join(folder), &d.path().join(folder));
    }
    // A class's hand-ins, for the grading commands: the example agents under students'
    // names.
    std::fs::create_dir(d.path().join("handins")).unwrap();
    for (from, to) in [("q_learning.py", "alice.py"), ("sarsa.py", "bob.py")] {
        std::fs::copy(
            root().join("agents").join(from),
            d.path().join("handins").join(to),
        )
        .unwrap();
    }
    d
}

fn copy(from: &Path, to: &Path) {
    if !from.exists() {
        return;
    }
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let t = e.file_type().unwrap();
        if t.is_dir() {
            copy(&e.path(), &to.join(e.file_name()));
        } else if t.is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// The arguments of a documented `rlsuite ...` or `cargo run -- ...` line (a trailing
/// `# comment` dropped; single and double quotes grouped), or `None` for other lines.
fn command(line: &str) -> Option<Vec<String>> {
    let mut words = Vec::new();
    let mut w = String::new();
    let mut quote: Option<char> = None;
    let mut any = false;
    let line = line.trim();
    let line = line.strip_prefix("$ ").unwrap_or(line);
    for c in line.chars() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => w.push(c),
            None if c == '\'' || c == '"' => {
                quote = Some(c);
                any = true;
            }
            None if c == '#' && w.is_empty() => break,
            None if c.is_whitespace() => {
                if !w.is_empty() || any {
                    words.push(std::mem::take(&mut w));
                    any = false;
                }
            }
            None => w.push(c),
        }
    }
    if !w.is_empty() || any {
        words.push(w);
    }
    match words.first().map(String::as_str) {
        Some("rlsuite") => Some(words[1..].to_vec()),
        Some("cargo") if words.get(1).is_some_and(|w| w == "run") => {
            let dd = words.iter().position(|w| w == "--")?;
            Some(words[dd + 1..].to_vec())
        }
        _ => None,
    }
}

fn rlsuite(dir: &Path, args: &[String]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .current_dir(dir)
        .args(args)
        .env("RLSUITE_AGENT_PIN", "off")
        .output()
        .unwrap()
}

/// Problems of one documented command: its subcommand and flags exist, and the suite it
/// names (for the commands that take one) validates with its `--set` and `--agents`.
fn check_command(dir: &Path, args: &[String], run: bool) -> Option<String> {
    let sub: Vec<String> = args
        .iter()
        .take_while(|a| !a.starts_with('-') && !a.contains('.') && !a.contains('/'))
        .take(2)
        .cloned()
        .collect();
    let mut help = sub.clone();
    help.push("--help".into());
    let h = rlsuite(dir, &help);
    if !h.status.success() {
        return Some(format!("`{}` is not a command", sub.join(" ")));
    }
    let help_text = String::from_utf8_lossy(&h.stdout).into_owned();
    for a in args.iter().filter(|a| a.starts_with("--")) {
        let flag = a.split('=').next().unwrap_or(a);
        if !help_text.contains(&format!("{flag} ")) && !help_text.contains(&format!("{flag}\n")) {
            return Some(format!("`{}` has no flag {flag}", sub.join(" ")));
        }
    }
    if run {
        let o = rlsuite(dir, args);
        if !o.status.success() {
            return Some(format!(
                "exit {:?}: {}",
                o.status.code(),
                String::from_utf8_lossy(&o.stderr)
            ));
        }
        return None;
    }
    let takes_suite = ["run", "plan", "validate", "status", "verify"];
    if sub.len() == 1 && takes_suite.contains(&sub[0].as_str()) {
        let Some(suite) = args[1..].iter().find(|a| !a.starts_with('-')) else {
            return Some("no suite file".into());
        };
        let mut plan = vec!["plan".to_string(), suite.clone()];
        let mut it = args.iter();
        while let Some(a) = it.next() {
            if a == "--set" || a == "--agents" {
                plan.push(a.clone());
                plan.extend(it.next().cloned());
            } else if a.starts_with("--set=") || a.starts_with("--agents=") {
                plan.push(a.clone());
            }
        }
        let o = rlsuite(dir, &plan);
        if !o.status.success() {
            return Some(format!(
                "`rlsuite {}`: {}",
                plan.join(" "),
                String::from_utf8_lossy(&o.stderr)
            ));
        }
    }
    None
}

#[test]
fn every_marked_command_and_suite_snippet_is_real() {
    let dir = scratch();
    let mut problems = Vec::new();
    let mut checked = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        let name = doc.strip_prefix(root()).unwrap().display().to_string();
        for (k, b) in split(&text).1.iter().enumerate() {
            let Some(marker) = &b.marker else { continue };
            let at = format!("{name}:{}", b.line);
            match marker.as_str() {
                "run" | "validate" => {
                    for l in &b.lines {
                        // `cp FROM TO` sets up what the next commands read.
                        if let Some(["cp", from, to]) = l
                            .split('#')
                            .next()
                            .map(|c| c.split_whitespace().collect::<Vec<_>>())
                            .as_deref()
                        {
                            std::fs::copy(dir.path().join(from), dir.path().join(to)).unwrap();
                            continue;
                        }
                        let Some(args) = command(l) else { continue };
                        checked += 1;
                        if let Some(p) = check_command(dir.path(), &args, marker == "run") {
                            problems.push(format!("{at}: `{}`: {p}", l.trim()));
                        }
                    }
                }
                "suite" => {
                    checked += 1;
                    assert!(b.info.starts_with("yaml"), "{at}: a suite block is YAML");
                    let file = format!("suites/docs-snippet-{k}.yaml");
                    std::fs::write(dir.path().join(&file), b.lines.join("\n")).unwrap();
                    let o = rlsuite(dir.path(), &["validate".into(), file]);
                    if !o.status.success() {
                        problems.push(format!(
                            "{at}: the suite does not validate: {}",
                            String::from_utf8_lossy(&o.stderr)
                        ));
                    }
                }
                other => problems.push(format!("{at}: unknown marker `check: {other}`")),
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(checked >= 10, "only {checked} marked commands and suites");
}

#[test]
fn the_reference_chapter_is_what_rlsuite_list_prints() {
    let o = rlsuite(&root(), &["list".into(), "--markdown".into()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let committed = std::fs::read_to_string(root().join("docs/src/reference.md")).unwrap();
    assert!(
        committed == String::from_utf8_lossy(&o.stdout),
        "docs/src/reference.md is stale: regenerate it with `cargo run -- list --markdown > docs/src/reference.md`"
    );
}

#[test]
fn the_link_and_anchor_readers_read_what_they_should() {
    let text = "# Top\n\nSee [a](b.md#x-y) and `[not](a link)`.\n```sh\n[no](link)\n```\n## X, y!\n## X, y!\n";
    let (prose, blocks) = split(text);
    assert_eq!(links(&prose), vec![(3, "b.md#x-y".to_string())]);
    assert_eq!(blocks.len(), 1);
    let a = anchors(text);
    assert!(
        a.contains("top") && a.contains("x-y") && a.contains("x-y-1"),
        "{a:?}"
    );
    assert_eq!(
        command("cargo run -- run suites/a.yaml --set 'x=1 2'  # note"),
        Some(vec![
            "run".into(),
            "suites/a.yaml".into(),
            "--set".into(),
            "x=1 2".into()
        ])
    );
    assert_eq!(command("cargo test"), None);
}
