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
//! Probabilities sum to one within
//! [`TOLERANCE`](crate::run::env::tabular_mdp::TOLERANCE); rewards are finite, of
//! magnitude at most [`MAX_MAGNITUDE`]; the sizes are those of declared MDPs
//! ([`MAX_ENTRIES`](crate::run::env::tabular_mdp::MAX_ENTRIES), [`MAX_STATES`]), counted
//! while reading. Errors are located as `file:line:column`, with the JSON path in JSON.

use crate::run::env::MAX_STATES;
mod build;
mod csv;
mod json;
mod json_text;

use crate::run::env::tabular_mdp::TabularMdp;
use build::build;
use json_text::Pos;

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

/// One outcome as read: probability, next state, reward, terminated, where it is, and
/// where each of its four values is.
struct RawOut {
    p: f64,
    next: u64,
    r: f64,
    term: bool,
    at: Loc,
    pos: [Pos; 4],
}

/// One action as read: its outcomes, and where it is (its list in JSON, its first line
/// in CSV).
struct RawAction {
    outs: Vec<RawOut>,
    pos: Pos,
}

/// One state as read: its actions, and where it is.
struct RawState {
    actions: Vec<RawAction>,
    pos: Pos,
}

/// One start entry as read: state, probability, where it is, where the state and the
/// probability are.
struct RawStart {
    s: u64,
    p: f64,
    at: Loc,
    pos: Pos,
    p_pos: Pos,
}

/// The path of something in a JSON file (CSV places are their line and column only).
#[derive(Clone, Copy)]
enum Loc {
    /// `P.s.a[k]`.
    Json(usize, usize, usize),
    /// A CSV line.
    Line,
    /// The start distribution of a JSON file: its key `s`.
    Start(usize),
    /// Index `s` of the start list of a JSON file.
    StartList(usize),
}

impl Loc {
    fn path(self) -> String {
        match self {
            Loc::Json(s, a, k) => format!("P.{s}.{a}[{k}]"),
            Loc::Line => String::new(),
            Loc::Start(s) => format!("start.{s}"),
            Loc::StartList(s) => format!("start[{s}]"),
        }
    }
}

/// A located message: `name:line:column: at `path`: message`, the position left out
/// when unknown (line 0) and the path when empty.
fn here(name: &str, pos: Pos, path: &str, message: &str) -> String {
    let mut out = String::new();
    if pos.line > 0 {
        out.push_str(&format!("{name}:{}:{}: ", pos.line, pos.col));
    }
    if !path.is_empty() {
        out.push_str(&format!("at `{path}`: "));
    }
    out.push_str(message);
    out
}

/// The model as read, before it is checked: per state, per action, its outcomes.
struct Raw {
    states: Vec<RawState>,
    start: Vec<RawStart>,
    /// Where the start distribution is (JSON), if anywhere.
    start_pos: Pos,
    /// Whether a state without actions is terminal with the widest count (CSV).
    widest_for_empty: bool,
}

/// Parse and check the bytes of a model file named `name` in diagnostics.
pub fn parse(bytes: &[u8], format: Format, name: &str) -> Result<ModelFile, String> {
    use sha2::{Digest, Sha256};
    let name = crate::text::visible(name, false);
    let raw = match format {
        Format::Json => json::read(bytes, &name),
        Format::Csv => csv::read(bytes, &name),
    }
    .map_err(|m| format!("model file `{name}`: {m}"))?;
    let (env, sweep_cost) = build(raw, &name).map_err(|m| format!("model file `{name}`: {m}"))?;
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
fn state_index(v: u64, what: &str) -> Result<usize, String> {
    if v >= MAX_STATES as u64 {
        return Err(format!(
            "{what} {v} is too large; a model has at most {MAX_STATES} states"
        ));
    }
    Ok(v as usize)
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

    /// The message of refusing `text`, named `m`.
    fn refusal(text: &str, f: Format) -> String {
        parse(text.as_bytes(), f, "m").unwrap_err()
    }

    #[test]
    fn bad_models_are_refused_with_their_place() {
        let bad = |text: &str, f: Format, needle: &str| {
            let e = refusal(text, f);
            assert!(e.contains(needle), "{needle:?} not in {e:?}");
        };
        bad(
            &TWO.replace(
                "\"1\": [[1.0, 1, 0, true]]},",
                "\"2\": [[1.0, 1, 0, true]]},",
            ),
            Format::Json,
            "m:1:63: at `P.0`: expected actions numbered 0 .. 1",
        );
        bad(
            &TWO.replace("{\"0\": 1.0}", "{\"1\": 1.0}"),
            Format::Json,
            "m:2:79: at `start.1`: start state 1 is terminal",
        );
        bad(
            "state,action,prob\n",
            Format::Csv,
            "m:1:1: expected the header",
        );
        bad(
            "state,action,probability,next_state,reward,terminal\n,,1,0,,\n0,0,1,0,x,false\n",
            Format::Csv,
            "m:3:9: `reward` expected a number, found `x`",
        );
        bad(
            "state,action,probability,next_state,reward,terminal\n,,1,0,,\n0,1,1,0,0,false\n",
            Format::Csv,
            "m:3:1: state 0 has action 1 but no action 0",
        );
    }

    /// Content errors of JSON, each at the line and column of the offending value
    /// (counted by hand in `TWO`: line 2 starts with 8 spaces).
    #[test]
    fn json_content_errors_name_the_line_and_column_of_the_value() {
        for (from, to, message) in [
            // The sum: at the action's list.
            (
                "0.5, 1",
                "0.4, 1",
                "model file `m`: m:1:19: at `P.0.0`: the probabilities of action 0 in state 0 sum to 0.9, expected 1 (within 0.000000001)",
            ),
            // A next state out of range: at the next state.
            (
                "[[1.0, 1, 0, true]], \"1\"",
                "[[1.0, 7, 0, true]], \"1\"",
                "model file `m`: m:2:27: at `P.1.0[0]`: next state 7 is out of range: the states are 0 .. 1",
            ),
            // A probability out of range: at the probability (the sum too, at the list).
            (
                "[[0.5, 0, -1",
                "[[1.5, 0, -1",
                "model file `m`: m:1:21: at `P.0.0[0]`: expected a probability in [0, 1], found 1.5; m:1:19: at `P.0.0`: the probabilities",
            ),
            // A reward too large: at the reward.
            (
                "-1",
                "1e300",
                "model file `m`: m:1:29: at `P.0.0[0]`: expected a finite reward of magnitude at most 1e12, found 1000000000000000000000000000000",
            ),
            // `terminated` against the next state: at the boolean.
            (
                "[0.5, 1, 1.0, true]",
                "[0.5, 1, 1.0, false]",
                "at `P.0.0[1]`: says `terminated` false for next state 1",
            ),
            // Wrong types: at the value, with its path inside the outcome.
            (
                "[0.5, 0, -1, false]",
                "[\"0.5\", 0, -1, false]",
                "model file `m`: m:1:21: at `P.0.0[0][0]`: expected a probability, found a string",
            ),
            (
                "[0.5, 0, -1, false]",
                "[0.5, 0.0, -1, false]",
                "m:1:26: at `P.0.0[0][1]`: expected a next state (a whole number >= 0), found `0.0`",
            ),
            (
                "[0.5, 0, -1, false]",
                "[0.5, 0, -1, 0]",
                "m:1:33: at `P.0.0[0][3]`: expected `terminated`, true or false, found a number `0`",
            ),
            (
                "[0.5, 0, -1, false]",
                "[0.5, 0, -1]",
                "m:1:20: at `P.0.0[0]`: expected an outcome `[probability, next_state, reward, terminated]`: four values, found 3",
            ),
            (
                "{\"0\": 1.0}",
                "{\"0\": true}",
                "m:2:84: at `start.0`: expected a probability, found a boolean `true`",
            ),
            (
                "{\"0\": 1.0}",
                "{\"x\": 1.0}",
                "m:2:79: at `start`: expected state numbers as keys, found `x`",
            ),
            (
                "{\"0\": 1.0}",
                "{\"0\": 0.5}",
                "m:2:78: the start probabilities sum to 0.5",
            ),
            (
                "{\"0\": 1.0}",
                "[1.0]",
                "m:2:78: at `start`: a list of probabilities has one per state: expected 2, found 1",
            ),
            (
                "\"start\"",
                "\"n_states\": 3, \"start\"",
                "m:2:81: at `n_states`: `n_states` is 3 but `P` has 2 states",
            ),
            (
                "\"start\"",
                "\"extra\": 1, \"start\"",
                "m:2:69: unknown field `extra`",
            ),
            // A syntax error: serde_json's kind of message, located.
            (
                "\"start\": {",
                "\"start\" {",
                "model file `m`: m:2:77: not the JSON expected: expected `:` after the key, found `{`",
            ),
        ] {
            assert!(TWO.contains(from), "{from}");
            let e = refusal(&TWO.replacen(from, to, 1), Format::Json);
            assert!(e.contains(message), "{message:?} not in {e:?}");
        }
        let e = refusal(&TWO.replace(", \"start\": {\"0\": 1.0}", ""), Format::Json);
        assert!(e.contains("m:1:1: missing field `start`"), "{e}");
    }

    #[test]
    fn a_key_given_twice_is_refused_at_any_level() {
        for (from, to, message) in [
            // A state.
            (
                "\n        \"1\": {",
                "\n        \"0\": {",
                "m:2:9: at `P`: key \"0\" appears twice, first at line 1, column 8",
            ),
            // An action.
            (
                "\"1\": [[1.0, 1, 0, true]]},\n",
                "\"0\": [[1.0, 1, 0, true]]},\n",
                "m:1:63: at `P.0`: key \"0\" appears twice, first at line 1, column 14",
            ),
            // A top-level key.
            (
                "\"start\": {\"0\": 1.0}}",
                "\"start\": {\"0\": 1.0}, \"start\": {\"1\": 1.0}}",
                "m:2:90: key \"start\" appears twice, first at line 2, column 69",
            ),
            // A start state.
            (
                "{\"0\": 1.0}",
                "{\"0\": 0.5, \"0\": 0.5}",
                "m:2:89: at `start`: key \"0\" appears twice, first at line 2, column 79",
            ),
        ] {
            assert!(TWO.contains(from), "{from}");
            let e = refusal(&TWO.replacen(from, to, 1), Format::Json);
            assert_eq!(e, format!("model file `m`: {message}"));
        }
    }

    #[test]
    fn deep_nesting_anywhere_is_refused_at_once_without_exhausting_the_stack() {
        let deep = format!("{}1{}", "[".repeat(100_000), "]".repeat(100_000));
        for (place, text, message) in [
            (
                "the file",
                deep.clone(),
                "m:1:1: expected an object with `P`",
            ),
            (
                "P",
                format!("{{\"P\": {deep}}}"),
                "m:1:7: at `P`: expected an object of states",
            ),
            (
                "a state",
                format!("{{\"P\": {{\"0\": {deep}}}}}"),
                "m:1:13: at `P.0`: expected an object of actions",
            ),
            (
                "an outcome",
                format!("{{\"P\": {{\"0\": {{\"0\": [{deep}]}}}}}}"),
                "m:1:21: at `P.0.0[0][0]`: expected a probability, found a list",
            ),
            (
                "start",
                format!("{{\"start\": {deep}}}"),
                "m:1:12: at `start[0]`: expected a probability, found a list",
            ),
            (
                "environment",
                format!("{{\"environment\": {deep}}}"),
                "m:1:17: at `environment`: expected a name, found a list",
            ),
        ] {
            let t = std::time::Instant::now();
            let e = refusal(&text, Format::Json);
            assert!(e.contains(message), "{place}: {message:?} not in {e:?}");
            assert!(t.elapsed().as_secs_f64() < 1.0, "{place}");
        }
    }

    /// The CSV of `a_csv_model_is_the_same_model` with every field quoted in some way.
    const QUOTED: &str = "\u{feff}\"state\",\"action\", \"probability\" ,next_state,\"reward\",\"terminal\"\r\n\"\",\"\",\"1\",\"0\",,\r\n\"0\",\"0\",\" 0.5 \",0,\"-1\",\"false\"\r\n0,0,0.5,\"1\",1,\"true\"\r\n\"0\",\"1\",1,1,\"0\",\"true\"\r\n";

    #[test]
    fn quoted_csv_fields_read_as_unquoted_ones() {
        let plain = "state,action,probability,next_state,reward,terminal\n,,1,0,,\n0,0,0.5,0,-1,false\n0,0,0.5,1,1,true\n0,1,1,1,0,true\n";
        let q = parse(QUOTED.as_bytes(), Format::Csv, "q.csv").unwrap();
        let p = parse(plain.as_bytes(), Format::Csv, "p.csv").unwrap();
        assert_eq!(
            format!("{:?}", q.env.model()),
            format!("{:?}", p.env.model())
        );
        assert_eq!(q.env.starts(), p.env.starts());
        // A line break inside quotes belongs to the field: later records count their
        // lines from the line the field ends on, and a field starting after it is on
        // that line.
        let h = "state,action,probability,next_state,reward,terminal\n,,1,0,,\n";
        for (body, message) in [
            (
                "\"0\n1\",0,1,0,0,false\n",
                "m:3:1: `state` expected a whole number >= 0, found `0\\u{a}1`",
            ),
            (
                "0,\"0\n\",0.5,0,0,false\n0,0,x,0,0,false\n",
                "m:5:5: `probability` expected a number, found `x`",
            ),
            (
                "0,\"0\n\",0.5,0,0,maybe\n",
                "m:4:11: `terminal` expected true or false, found `maybe`",
            ),
        ] {
            let e = refusal(&format!("{h}{body}"), Format::Csv);
            assert!(e.contains(message), "{body:?}: {message:?} not in {e:?}");
        }
    }

    #[test]
    fn bad_quotes_in_csv_are_refused_at_their_place() {
        let h = "state,action,probability,next_state,reward,terminal\n";
        for (body, message) in [
            // Unterminated: at the opening quote, however far the file goes on.
            (
                ",,1,0,,\n0,0,\"0.5,1,0,false\n0,0,0.5,1,0,true\n",
                "m:3:5: the quote opened here is not closed",
            ),
            (
                "\"\",\"\",1,0,,\n0,0,1,0,0,\"false",
                "m:3:11: the quote opened here is not closed",
            ),
            // Text after the closing quote.
            (
                ",,1,0,,\n0,0,\"0.5\"x,1,0,false\n",
                "m:3:10: expected `,` or the end of the line after the closing quote of the field opened at line 3, column 5, found `x`",
            ),
            // A quote inside an unquoted field.
            (
                ",,1,0,,\n0,0,0.5\",1,0,false\n",
                "m:3:8: a quote inside an unquoted field",
            ),
            // A doubled quote is one quote, so this field is `0.5"`.
            (
                ",,1,0,,\n0,0,\"0.5\"\"\",1,0,false\n",
                "m:3:5: `probability` expected a number, found `0.5\"`",
            ),
            // Quoted names must still be the header's.
            ("", "expected the header"),
        ] {
            let text = if body.is_empty() {
                "\"state\",\"action\",\"prob\"\n".to_string()
            } else {
                format!("{h}{body}")
            };
            let e = refusal(&text, Format::Csv);
            assert!(e.contains(message), "{body:?}: {message:?} not in {e:?}");
        }
    }

    #[test]
    fn sizes_are_checked_while_reading_not_after() {
        let t = std::time::Instant::now();
        // A record of a million fields: counted, refused, quickly (columns are counted
        // once along the line, not from its start for every field).
        let wide = format!(
            "state,action,probability,next_state,reward,terminal\n{}\n",
            ",".repeat(1_000_000)
        );
        let e = refusal(&wide, Format::Csv);
        assert!(e.contains("m:2:1: expected 6 fields (state,action,probability,next_state,reward,terminal), found 1000001"), "{e}");
        let quoted = format!(
            "state,action,probability,next_state,reward,terminal\n{}x\n",
            "\"\",".repeat(300_000)
        );
        let e = refusal(&quoted, Format::Csv);
        assert!(
            e.contains("m:2:1: expected 6 fields") && e.contains("found 300001"),
            "{e}"
        );
        // More start probabilities than a model can have states: refused at the first
        // one too many.
        let start = format!("{{\"start\": [{}0]}}", "0, ".repeat(MAX_STATES));
        let e = refusal(&start, Format::Json);
        let col = 12 + 3 * MAX_STATES;
        assert!(
            e.contains(&format!(
                "m:1:{col}: at `start`: more than {MAX_STATES} start states"
            )),
            "{e}"
        );
        // More states than a model can have.
        let states: Vec<String> = (0..=MAX_STATES).map(|i| format!("\"{i}\": {{}}")).collect();
        let e = refusal(
            &format!("{{\"P\": {{{}}}}}", states.join(",")),
            Format::Json,
        );
        assert!(
            e.contains(&format!("at `P`: more than {MAX_STATES} states")),
            "{e}"
        );
        assert!(t.elapsed().as_secs_f64() < 10.0, "{:?}", t.elapsed());
    }
}
