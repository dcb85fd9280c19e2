//! A tabular MDP read from a file (`tabular_mdp: { from: model.json }`): the bytes of the
//! file parsed and checked into the tables of a [`TabularMdp`]. The file is opened by the
//! suite loader (`suite::model_files`); this module does no I/O.
//!
//! Two formats, those `rlsuite export-model` writes (`docs/src/gymnasium.md`):
//!
//! - **JSON** (`.json`): `{"P": {"s": {"a": [[p, s', r, terminated], ...]}}, "start":
//!   {"s": p}}`, Gymnasium's `env.unwrapped.P` as `json.dump` writes it (string keys),
//!   with the start distribution as an object or as a list of one probability per state
//!   (Gymnasium's `initial_state_distrib`). `n_states`, `n_actions` and `environment` may
//!   be given too; the first two must then agree with `P`. Every state `0 .. n-1` has an
//!   entry, and each state's actions are `0 .. k-1`.
//! - **CSV** (`.csv`): the header `state,action,probability,next_state,reward,terminal`,
//!   then one line per outcome; a line with empty `state` and `action` is a start:
//!   the episode starts in `next_state` with `probability`. `terminal` is `true` or
//!   `false` (`True`, `False`, `1`, `0` too). A state without lines of its own is
//!   terminal, with as many actions as the widest state; the states are `0 ..` the
//!   largest one named.
//!
//! A state is terminal when an outcome enters it with `terminated` true; the outcomes of
//! a terminal state are not read (Gymnasium lists a self-loop there, and the episode ends
//! on entering it). Every outcome of a non-terminal state must say `terminated` as its
//! next state is. Outcomes with the same next state and reward are merged in the order
//! listed and outcomes of probability 0 dropped, as for Gymnasium's environments, so an
//! exported model read back is the same tables, sampled with the same numbers: one
//! `uniform()` per step when an action has more than one outcome, one at a reset when
//! the start distribution has more than one state (in the order the file lists them).
//! Probabilities sum to one within [`TOLERANCE`]; rewards are finite, of magnitude at
//! most [`MAX_MAGNITUDE`]; the sizes are those of declared MDPs ([`MAX_ENTRIES`],
//! [`MAX_STATES`]).

use crate::run::env::MAX_STATES;
mod csv;
mod json;

use crate::run::env::tables::{RewardDist, Tables};
use crate::run::env::tabular_mdp::{MAX_ENTRIES, TOLERANCE, TabularMdp};

/// The largest magnitude of a reward in a model file (as for numbers in a suite).
pub const MAX_MAGNITUDE: f64 = 1e12;

/// A model read from a file: the environment and the SHA-256 of the file's bytes.
#[derive(Debug)]
pub struct ModelFile {
    /// Lower-case hex SHA-256 of the file (part of the cache key).
    pub digest: String,
    pub env: TabularMdp,
    /// One sweep's cost for dynamic programming: (transitions, next-state action reads).
    pub sweep_cost: (u64, u64),
}

impl PartialEq for ModelFile {
    fn eq(&self, other: &Self) -> bool {
        self.digest == other.digest
    }
}

/// The format of a model file, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Json,
    Csv,
}

impl Format {
    /// The format of the file named `from`, or the problem.
    pub fn of(from: &str) -> Result<Format, String> {
        let lower = from.to_ascii_lowercase();
        if lower.ends_with(".json") {
            Ok(Format::Json)
        } else if lower.ends_with(".csv") {
            Ok(Format::Csv)
        } else {
            Err(format!(
                "expected a `.json` file (Gymnasium's P) or a `.csv` file (state,action,probability,next_state,reward,terminal), found `{}`",
                crate::text::visible(from, false)
            ))
        }
    }
}

/// Why `from` is not a path inside the suite's folder, if it is not (checked before any
/// file is opened; links are refused when it is).
pub fn path_problem(from: &str) -> Option<String> {
    use std::path::Component;
    let shown = crate::text::visible(from, false);
    if from.is_empty() {
        return Some("expected the path of a model file, found an empty string".into());
    }
    let p = std::path::Path::new(from);
    if p.is_absolute() {
        return Some(format!(
            "expected a path relative to the suite's folder, found the absolute path `{shown}`"
        ));
    }
    if p.components()
        .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
    {
        return Some(format!(
            "expected a path inside the suite's folder, found `{shown}`, which leaves it (`..`)"
        ));
    }
    if p.components().all(|c| c == Component::CurDir) {
        return Some(format!(
            "expected the path of a model file, found `{shown}`"
        ));
    }
    Format::of(from).err()
}

/// One outcome as read: probability, next state, reward, terminated, and where it is.
struct RawOut {
    p: f64,
    next: u64,
    r: f64,
    term: bool,
    at: Loc,
}

/// Where something is in the file.
#[derive(Clone, Copy)]
enum Loc {
    /// `P.s.a[k]`.
    Json(usize, usize, usize),
    /// A line of a CSV file (1-based).
    Line(usize),
    /// The start distribution of a JSON file: its key `s`, or index `s` of the list.
    Start(usize),
}

impl Loc {
    fn show(self) -> String {
        match self {
            Loc::Json(s, a, k) => format!("at `P.{s}.{a}[{k}]`"),
            Loc::Line(l) => format!("line {l}"),
            Loc::Start(s) => format!("at `start.{s}`"),
        }
    }
}

/// The model as read, before it is checked: per state, per action, its outcomes.
struct Raw {
    states: Vec<Vec<Vec<RawOut>>>,
    start: Vec<(u64, f64, Loc)>,
    /// Whether a state without actions is terminal with the widest count (CSV).
    widest_for_empty: bool,
}

/// Parse and check the bytes of a model file named `name` in diagnostics.
pub fn parse(bytes: &[u8], format: Format, name: &str) -> Result<ModelFile, String> {
    use sha2::{Digest, Sha256};
    let name = crate::text::visible(name, false);
    let raw = match format {
        Format::Json => json::read(bytes),
        Format::Csv => csv::read(bytes),
    }
    .map_err(|m| format!("model file `{name}`: {m}"))?;
    let (env, sweep_cost) = build(raw).map_err(|m| format!("model file `{name}`: {m}"))?;
    Ok(ModelFile {
        digest: Sha256::digest(bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect(),
        env,
        sweep_cost,
    })
}

/// A state index read as `found`, checked against the limit before anything is sized by it.
fn state_index(v: u64, what: &str, at: &str) -> Result<usize, String> {
    if v >= MAX_STATES as u64 {
        return Err(format!(
            "{at}: {what} {v} is too large; a model has at most {MAX_STATES} states"
        ));
    }
    Ok(v as usize)
}

/// Check the model as read and compile its tables.
fn build(raw: Raw) -> Result<(TabularMdp, (u64, u64)), String> {
    let n = raw.states.len();
    let widest = raw.states.iter().map(Vec::len).max().unwrap_or(0).max(1);
    if n.saturating_mul(widest) > MAX_ENTRIES {
        return Err(format!(
            "{n} states with up to {widest} actions make tables of more than {MAX_ENTRIES} entries"
        ));
    }
    let total: usize = raw
        .states
        .iter()
        .flat_map(|s| s.iter().map(Vec::len))
        .fold(0, usize::saturating_add);
    if total > MAX_ENTRIES {
        return Err(format!(
            "{total} outcomes; a model has at most {MAX_ENTRIES}"
        ));
    }
    // Next states in range, and the states entered as terminated.
    // In CSV, a state without lines (actions) of its own is terminal too.
    let mut terminal: Vec<bool> = raw
        .states
        .iter()
        .map(|a| raw.widest_for_empty && a.is_empty())
        .collect();
    for o in raw.states.iter().flatten().flatten() {
        if o.next >= n as u64 {
            return Err(format!(
                "{}: next state {} is out of range: the states are 0 .. {}",
                o.at.show(),
                o.next,
                n - 1
            ));
        }
        if o.term {
            terminal[o.next as usize] = true;
        }
    }
    let mut problems: Vec<String> = Vec::new();
    let mut bad = |m: String| {
        if problems.len() < 10 {
            problems.push(m);
        }
    };
    for (s, acts) in raw.states.iter().enumerate() {
        if terminal[s] {
            continue;
        }
        if acts.is_empty() {
            bad(format!(
                "`P.{s}`: state {s} has no actions but is not terminal: no outcome enters it with `terminated` true"
            ));
            continue;
        }
        for (a, outs) in acts.iter().enumerate() {
            if outs.is_empty() {
                bad(format!(
                    "`P.{s}.{a}`: action {a} of state {s} has no outcomes; expected at least one"
                ));
                continue;
            }
            let mut sum = 0.0;
            for o in outs {
                let at = o.at.show();
                // Within the tolerance above 1: a merged outcome's sum may round up.
                if !(0.0..=1.0 + TOLERANCE).contains(&o.p) {
                    bad(format!(
                        "{at}: expected a probability in [0, 1], found {}",
                        o.p
                    ));
                }
                sum += o.p;
                if !o.r.is_finite() || o.r.abs() > MAX_MAGNITUDE {
                    bad(format!(
                        "{at}: expected a finite reward of magnitude at most {MAX_MAGNITUDE:e}, found {}",
                        o.r
                    ));
                }
                let t = terminal[o.next as usize];
                if o.term != t {
                    bad(format!(
                        "{at}: says `terminated` {} for next state {}, but state {} is {}",
                        o.term,
                        o.next,
                        o.next,
                        if t {
                            "terminal (another outcome enters it as terminated, or it has no actions of its own)"
                        } else {
                            "not terminal (no outcome enters it as terminated)"
                        }
                    ));
                }
            }
            if sum.is_finite() && (sum - 1.0).abs() > TOLERANCE {
                let first = outs[0].at.show();
                bad(format!(
                    "{first}: the probabilities of action {a} in state {s} sum to {sum}, expected 1 (within {TOLERANCE})"
                ));
            }
        }
    }
    if raw.start.is_empty() {
        bad("the start distribution is empty: expected at least one start state (`start` in JSON, a line with empty `state` and `action` in CSV)".into());
    }
    let mut seen = vec![false; n];
    let mut start_sum = 0.0;
    for &(s, p, at) in &raw.start {
        let at = at.show();
        if s >= n as u64 {
            bad(format!(
                "{at}: start state {s} is out of range: the states are 0 .. {}",
                n - 1
            ));
            continue;
        }
        if std::mem::replace(&mut seen[s as usize], true) {
            bad(format!("{at}: start state {s} is listed twice"));
        }
        if terminal[s as usize] && p > 0.0 {
            bad(format!(
                "{at}: start state {s} is terminal: episodes would be empty"
            ));
        }
        if !(0.0..=1.0).contains(&p) {
            bad(format!("{at}: expected a probability in [0, 1], found {p}"));
        }
        start_sum += p;
    }
    if !raw.start.is_empty() && start_sum.is_finite() && (start_sum - 1.0).abs() > TOLERANCE {
        bad(format!(
            "the start probabilities sum to {start_sum}, expected 1 (within {TOLERANCE})"
        ));
    }
    if !problems.is_empty() {
        return Err(problems.join("; "));
    }
    let actions: Vec<usize> = raw
        .states
        .iter()
        .map(|a| match a.len() {
            0 if raw.widest_for_empty => widest,
            k => k.max(1),
        })
        .collect();
    let mut t = Tables::new(actions.clone(), terminal.clone());
    let na = t.n_actions;
    let mut merged: Vec<(usize, f64, RewardDist)> = Vec::new();
    let (mut transitions, mut reads) = (0u64, 0u64);
    for (s, acts) in raw.states.iter().enumerate() {
        for a in 0..na {
            merged.clear();
            if !terminal[s]
                && let Some(outs) = acts.get(a)
            {
                // As `Tables::from_outcomes`: same next state and reward merged in order.
                for o in outs {
                    if o.p == 0.0 {
                        continue;
                    }
                    let next = o.next as usize;
                    match merged.iter_mut().find(|m| {
                        m.0 == next
                            && matches!(m.2, RewardDist::Fixed(x) if x.to_bits() == o.r.to_bits())
                    }) {
                        Some(m) => m.1 += o.p,
                        None => merged.push((next, o.p, RewardDist::Fixed(o.r))),
                    }
                }
            }
            for m in &merged {
                transitions += 1;
                reads += actions[m.0] as u64;
            }
            t.push(merged.iter().copied());
        }
    }
    let starts: Vec<(usize, f64)> = raw
        .start
        .iter()
        .filter(|e| e.1 > 0.0)
        .map(|e| (e.0 as usize, e.1))
        .collect();
    t.set_starts(starts);
    Ok((TabularMdp::from_tables(t), (transitions, reads)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Environment;

    const TWO: &str = r#"{"P": {"0": {"0": [[0.5, 0, -1, false], [0.5, 1, 1.0, true]], "1": [[1.0, 1, 0, true]]},
        "1": {"0": [[1.0, 1, 0, true]], "1": [[1.0, 1, 0, true]]}}, "start": {"0": 1.0}}"#;

    #[test]
    fn a_json_model_builds_with_its_terminal_states_and_start() {
        let m = parse(TWO.as_bytes(), Format::Json, "m.json").unwrap();
        let e = &m.env;
        assert_eq!((e.n_states(), e.n_actions()), (2, 2));
        assert!(!e.is_terminal(0) && e.is_terminal(1));
        let model = e.model();
        assert_eq!(model.outcomes(0, 0).len(), 2);
        assert_eq!(model.outcomes(0, 0)[1].reward, 1.0);
        assert_eq!(e.starts(), vec![(0, 1.0)]);
        assert_eq!(m.sweep_cost, (3, 6));
    }

    #[test]
    fn a_csv_model_is_the_same_model() {
        let csv = "state,action,probability,next_state,reward,terminal\n,,1,0,,\n0,0,0.5,0,-1,false\n0,0,0.5,1,1,true\n0,1,1,1,0,true\n";
        let c = parse(csv.as_bytes(), Format::Csv, "m.csv").unwrap();
        let j = parse(TWO.as_bytes(), Format::Json, "m.json").unwrap();
        assert_eq!(
            format!("{:?}", c.env.model()),
            format!("{:?}", j.env.model())
        );
        assert_eq!(c.env.starts(), j.env.starts());
    }

    #[test]
    fn bad_models_are_refused_with_their_place() {
        let bad = |text: &str, f: Format, needle: &str| {
            let e = parse(text.as_bytes(), f, "m").unwrap_err();
            assert!(e.contains(needle), "{needle:?} not in {e:?}");
        };
        bad(
            &TWO.replace("0.5, 1", "0.4, 1"),
            Format::Json,
            "at `P.0.0[0]`: the probabilities of action 0 in state 0 sum to 0.9",
        );
        bad(
            &TWO.replace("[1.0, 1, 0, true]], \"1\"", "[1.0, 7, 0, true]], \"1\""),
            Format::Json,
            "at `P.1.0[0]`: next state 7 is out of range",
        );
        bad(
            &TWO.replace(
                "\"1\": [[1.0, 1, 0, true]]},",
                "\"2\": [[1.0, 1, 0, true]]},",
            ),
            Format::Json,
            "`P.0`: expected actions numbered 0 .. 1",
        );
        bad(
            &TWO.replace("{\"0\": 1.0}", "{\"1\": 1.0}"),
            Format::Json,
            "start state 1 is terminal",
        );
        bad(
            "state,action,prob\n",
            Format::Csv,
            "line 1: expected the header",
        );
        bad(
            "state,action,probability,next_state,reward,terminal\n,,1,0,,\n0,0,1,0,x,false\n",
            Format::Csv,
            "line 3: `reward` expected a number, found `x`",
        );
        bad(
            "state,action,probability,next_state,reward,terminal\n,,1,0,,\n0,1,1,0,0,false\n",
            Format::Csv,
            "state 0 has action 1 but no action 0",
        );
        bad(
            &TWO.replace("-1", "1e300"),
            Format::Json,
            "expected a finite reward",
        );
    }
}
