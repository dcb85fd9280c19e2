//! Imports between the top-level modules run one way (ARCHITECTURE.md): `run` (pure
//! simulation) uses none of the stages; `suite` uses only `run`; `analysis` uses `suite`
//! and `run`; `exec` uses those three; `report` never reaches into `exec`.

use std::path::Path;

/// Every `crate::<module>` named in code (not comments) under `src/<stage>/`.
fn uses(stage: &str) -> Vec<(String, String)> {
    fn walk(dir: &Path, out: &mut Vec<(String, String)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            for line in text.lines() {
                let code = line.split("//").next().unwrap_or("");
                let mut rest = code;
                while let Some(i) = rest.find("crate::") {
                    let name: String = rest[i + 7..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    out.push((p.display().to_string(), name));
                    rest = &rest[i + 7..];
                }
            }
        }
    }
    let mut out = Vec::new();
    walk(&Path::new("src").join(stage), &mut out);
    out
}

#[test]
fn imports_between_the_stages_run_one_way() {
    let forbidden: [(&str, &[&str]); 5] = [
        (
            "run",
            &["suite", "exec", "analysis", "report", "cli", "verify"],
        ),
        ("suite", &["exec", "analysis", "report", "verify"]),
        ("analysis", &["exec", "report", "verify"]),
        ("exec", &["report", "verify"]),
        ("report", &["exec", "verify"]),
    ];
    let mut bad = Vec::new();
    for (stage, not) in forbidden {
        for (file, used) in uses(stage) {
            if not.contains(&used.as_str()) {
                bad.push(format!("{file} uses crate::{used}"));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
