//! The CSV form of a model file: one line per outcome, and the start lines ([`super`]).
//!
//! Records are RFC 4180's: fields separated by commas, records by `\n` or `\r\n`, and any
//! field may be quoted (`"0.5"`, `"state"`), a doubled quote inside standing for one
//! (`""`), line breaks and commas inside quotes being part of the field. White space
//! around a field (quoted or not) and inside its quotes is ignored; a quote inside an
//! unquoted field, text after a closing quote, and a quote never closed are refused at
//! their line and column. A record's line is the line it starts on.
//!
//! The records and their fields are read by `csv/records.rs`; here they become the model.

mod records;

use super::json_text::Pos;
use super::{Loc, Raw, RawAction, RawOut, RawStart, RawState, here, state_index};
use crate::run::env::tabular_mdp::MAX_ENTRIES;
use records::{Field, Records};

/// The CSV header.
pub const CSV_HEADER: &str = "state,action,probability,next_state,reward,terminal";

/// The columns, in order.
const COLUMNS: [&str; 6] = [
    "state",
    "action",
    "probability",
    "next_state",
    "reward",
    "terminal",
];

/// The model of a CSV file named `name`, as read.
pub(super) fn read(bytes: &[u8], name: &str) -> Result<Raw, String> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let valid = &bytes[..e.valid_up_to()];
        let line = 1 + valid.iter().filter(|&&b| b == b'\n').count();
        let from = valid.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let col = 1 + String::from_utf8_lossy(&valid[from..]).chars().count();
        here(
            name,
            Pos {
                line: line as u32,
                col: col as u32,
            },
            "",
            "not valid UTF-8 text",
        )
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut records = Records::new(text, name);
    let mut f: Vec<Field<'_>> = Vec::new();
    let blank = |f: &[Field<'_>]| f.len() == 1 && f[0].text.is_empty();
    // The header: the first record that is not blank.
    loop {
        match records.next(&mut f)? {
            None => {
                return Err(format!(
                    "the file is empty; expected the header `{CSV_HEADER}`"
                ));
            }
            Some((_, 1)) if blank(&f) => continue,
            Some((l, _)) => {
                if !f.iter().map(|x| &*x.text).eq(COLUMNS) {
                    let found: Vec<&str> = f.iter().map(|x| &*x.text).collect();
                    return Err(here(
                        name,
                        Pos { line: l, col: 1 },
                        "",
                        &format!(
                            "expected the header `{CSV_HEADER}`, found `{}`",
                            crate::text::visible(&found.join(","), false)
                        ),
                    ));
                }
                break;
            }
        }
    }
    // (state, action, outcome), in file order.
    let mut rows: Vec<(usize, usize, RawOut)> = Vec::new();
    let mut start = Vec::new();
    let mut n_states = 0usize;
    while let Some((l, count)) = records.next(&mut f)? {
        if count == 1 && blank(&f) {
            continue;
        }
        let at = |k: usize| f.get(k).map_or(Pos { line: l, col: 1 }, |x| x.at);
        let fail = |k: usize, m: String| here(name, at(k), "", &m);
        if count != 6 {
            return Err(here(
                name,
                Pos { line: l, col: 1 },
                "",
                &format!("expected 6 fields ({CSV_HEADER}), found {count}"),
            ));
        }
        let int = |k: usize| -> Result<u64, String> {
            f[k].text.parse::<u64>().map_err(|_| {
                fail(
                    k,
                    format!(
                        "`{}` expected a whole number >= 0, found `{}`",
                        COLUMNS[k],
                        crate::text::visible(&f[k].text, false)
                    ),
                )
            })
        };
        let num = |k: usize| -> Result<f64, String> {
            f[k].text.parse::<f64>().map_err(|_| {
                fail(
                    k,
                    format!(
                        "`{}` expected a number, found `{}`",
                        COLUMNS[k],
                        crate::text::visible(&f[k].text, false)
                    ),
                )
            })
        };
        let p = num(2)?;
        let next = state_index(int(3)?, "next_state").map_err(|m| fail(3, m))?;
        n_states = n_states.max(next + 1);
        if f[0].text.is_empty() && f[1].text.is_empty() {
            if !(f[4].text.is_empty() && f[5].text.is_empty()) {
                let k = if f[4].text.is_empty() { 5 } else { 4 };
                return Err(fail(
                    k,
                    format!(
                        "a start line (empty `state` and `action`) has no `reward` or `terminal`, found `{}` in `{}`",
                        crate::text::visible(&f[k].text, false),
                        COLUMNS[k]
                    ),
                ));
            }
            start.push(RawStart {
                s: next as u64,
                p,
                at: Loc::Line,
                pos: at(3),
                p_pos: at(2),
            });
            continue;
        }
        let s = state_index(int(0)?, "state").map_err(|m| fail(0, m))?;
        let a = int(1)?;
        if a >= MAX_ENTRIES as u64 {
            return Err(fail(
                1,
                format!(
                    "action {a} is too large; a model's tables have at most {MAX_ENTRIES} entries"
                ),
            ));
        }
        let term = match &*f[5].text {
            "true" | "True" | "TRUE" | "1" => true,
            "false" | "False" | "FALSE" | "0" => false,
            other => {
                return Err(fail(
                    5,
                    format!(
                        "`terminal` expected true or false, found `{}`",
                        crate::text::visible(other, false)
                    ),
                ));
            }
        };
        if rows.len() >= MAX_ENTRIES {
            return Err(fail(
                0,
                format!("more than {MAX_ENTRIES} outcomes; a model has at most {MAX_ENTRIES}"),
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
                at: Loc::Line,
                pos: [at(2), at(3), at(4), at(5)],
            },
        ));
    }
    if n_states == 0 {
        return Err("no outcomes: expected one line per outcome after the header".into());
    }
    // Each (state, action) in order, its outcomes in file order.
    rows.sort_by_key(|r| (r.0, r.1));
    let mut states: Vec<RawState> = (0..n_states)
        .map(|_| RawState {
            actions: Vec::new(),
            pos: Pos::default(),
        })
        .collect();
    for (s, a, o) in rows {
        let state = &mut states[s];
        let acts = &mut state.actions;
        if a > acts.len() {
            return Err(here(
                name,
                Pos {
                    line: o.pos[0].line,
                    col: 1,
                },
                "",
                &format!(
                    "state {s} has action {a} but no action {}: actions are numbered 0 .. k-1",
                    acts.len()
                ),
            ));
        }
        if a == acts.len() {
            if acts.is_empty() {
                state.pos = Pos {
                    line: o.pos[0].line,
                    col: 1,
                };
            }
            acts.push(RawAction {
                outs: Vec::new(),
                pos: Pos {
                    line: o.pos[0].line,
                    col: 1,
                },
            });
        }
        acts[a].outs.push(o);
    }
    Ok(Raw {
        states,
        start,
        start_pos: Pos::default(),
        widest_for_empty: true,
    })
}
