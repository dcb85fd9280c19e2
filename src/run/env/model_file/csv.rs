//! The CSV form of a model file: one line per outcome, and the start lines ([`super`]).

use super::{Loc, Raw, RawOut, state_index};
use crate::run::env::tabular_mdp::MAX_ENTRIES;

/// The CSV header.
pub const CSV_HEADER: &str = "state,action,probability,next_state,reward,terminal";

/// The model of a CSV file, as read.
pub(super) fn read(bytes: &[u8]) -> Result<Raw, String> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        format!("line {line}: not valid UTF-8 text")
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == CSV_HEADER => {}
        Some((_, h)) => {
            return Err(format!(
                "line 1: expected the header `{CSV_HEADER}`, found `{}`",
                crate::text::visible(h.trim(), false)
            ));
        }
        None => {
            return Err(format!(
                "the file is empty; expected the header `{CSV_HEADER}`"
            ));
        }
    }
    // (state, action, outcome), in file order.
    let mut rows: Vec<(usize, usize, RawOut)> = Vec::new();
    let mut start = Vec::new();
    let mut n_states = 0usize;
    for (i, line) in lines {
        let l = i + 1;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 6 {
            return Err(format!(
                "line {l}: expected 6 fields ({CSV_HEADER}), found {}",
                f.len()
            ));
        }
        let field = |k: usize| -> String {
            [
                "state",
                "action",
                "probability",
                "next_state",
                "reward",
                "terminal",
            ][k]
                .to_string()
        };
        let int = |k: usize| -> Result<u64, String> {
            f[k].parse::<u64>().map_err(|_| {
                format!(
                    "line {l}: `{}` expected a whole number >= 0, found `{}`",
                    field(k),
                    crate::text::visible(f[k], false)
                )
            })
        };
        let num = |k: usize| -> Result<f64, String> {
            f[k].parse::<f64>().map_err(|_| {
                format!(
                    "line {l}: `{}` expected a number, found `{}`",
                    field(k),
                    crate::text::visible(f[k], false)
                )
            })
        };
        let p = num(2)?;
        let next = state_index(int(3)?, "next_state", &format!("line {l}"))?;
        n_states = n_states.max(next + 1);
        if f[0].is_empty() && f[1].is_empty() {
            if !(f[4].is_empty() && f[5].is_empty()) {
                return Err(format!(
                    "line {l}: a start line (empty `state` and `action`) has no `reward` or `terminal`, found `{}`",
                    crate::text::visible(line, false)
                ));
            }
            start.push((next as u64, p, Loc::Line(l)));
            continue;
        }
        let s = state_index(int(0)?, "state", &format!("line {l}"))?;
        let a = int(1)?;
        if a >= MAX_ENTRIES as u64 {
            return Err(format!(
                "line {l}: action {a} is too large; a model's tables have at most {MAX_ENTRIES} entries"
            ));
        }
        let term = match f[5] {
            "true" | "True" | "TRUE" | "1" => true,
            "false" | "False" | "FALSE" | "0" => false,
            other => {
                return Err(format!(
                    "line {l}: `terminal` expected true or false, found `{}`",
                    crate::text::visible(other, false)
                ));
            }
        };
        if rows.len() >= MAX_ENTRIES {
            return Err(format!(
                "line {l}: more than {MAX_ENTRIES} outcomes; a model has at most {MAX_ENTRIES}"
            ));
        }
        n_states = n_states.max(s + 1);
        rows.push((
            s,
            a as usize,
            RawOut {
                p,
                next: next as u64,
                r: num(4)?,
                term,
                at: Loc::Line(l),
            },
        ));
    }
    if n_states == 0 {
        return Err("no outcomes: expected one line per outcome after the header".into());
    }
    // Each (state, action) in order, its outcomes in file order.
    rows.sort_by_key(|r| (r.0, r.1));
    let mut states: Vec<Vec<Vec<RawOut>>> = (0..n_states).map(|_| Vec::new()).collect();
    for (s, a, o) in rows {
        let acts = &mut states[s];
        if a > acts.len() {
            return Err(format!(
                "{}: state {s} has action {a} but no action {}: actions are numbered 0 .. k-1",
                o.at.show(),
                acts.len()
            ));
        }
        if a == acts.len() {
            acts.push(Vec::new());
        }
        acts[a].push(o);
    }
    Ok(Raw {
        states,
        start,
        widest_for_empty: true,
    })
}
