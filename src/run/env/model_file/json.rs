//! The JSON form of a model file: Gymnasium's `P` with its start ([`super`]), read with
//! the position of every value ([`super::json_text`]), so that every error, of syntax or
//! of content, names its line and column as well as its JSON path, and a key given
//! twice at any level is refused rather than merged.

use super::json_text::{Found, Pos, Text};
use super::{Loc, Raw, RawAction, RawOut, RawStart, RawState, here, state_index};
use crate::run::env::MAX_STATES;
use crate::run::env::tabular_mdp::MAX_ENTRIES;
use std::fmt;

/// What a top-level value should be, for messages.
const TOP: &str = "an object with `P` (Gymnasium's `env.unwrapped.P`) and `start`, and optionally `n_states`, `n_actions`, `environment`";
const OUTCOME: &str = "an outcome `[probability, next_state, reward, terminated]`";

/// A JSON path in `P`, shown lazily (`P.3.1[0][2]`): state key, action key, outcome,
/// value of the outcome.
struct InP<'a>(
    Option<&'a str>,
    Option<&'a str>,
    Option<usize>,
    Option<usize>,
);

impl fmt::Display for InP<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("P")?;
        for k in [self.0, self.1].into_iter().flatten() {
            write!(f, ".{}", crate::text::visible(k, false))?;
        }
        for i in [self.2, self.3].into_iter().flatten() {
            write!(f, "[{i}]")?;
        }
        Ok(())
    }
}

/// A state of `P` as read: key, key's position, value's position, actions.
type StateIn = (String, Pos, Pos, Vec<ActionIn>);
/// An action as read: key, key's position, the list's position, outcomes.
type ActionIn = (String, Pos, Pos, Vec<RawOut>);

/// The start as written: an object (key, key's position, probability, its position) or
/// a list (probability, position).
enum StartIn {
    Object(Vec<(String, Pos, f64, Pos)>),
    List(Vec<(f64, Pos)>),
}

/// The model of a JSON file named `name`, as read.
pub(super) fn read(bytes: &[u8], name: &str) -> Result<Raw, String> {
    let mut t = Text::new(bytes, name)?;
    let mut p: Option<(Pos, Vec<StateIn>)> = None;
    let mut start: Option<(Pos, StartIn)> = None;
    let mut n_states: Option<(u64, Pos)> = None;
    let mut n_actions: Option<(u64, Pos)> = None;
    let top = t.object(&"", TOP, |t, key, kpos| {
        match key.as_str() {
            "P" => p = Some(read_p(t)?),
            "start" => start = Some(read_start(t)?),
            "n_states" if !t.null()? => {
                n_states = Some(t.index(&"n_states", "a number of states")?)
            }
            "n_actions" if !t.null()? => {
                n_actions = Some(t.index(&"n_actions", "a number of actions")?)
            }
            "environment" if !t.null()? => drop(t.string(&"environment", "a name")?),
            "n_states" | "n_actions" | "environment" => {}
            other => {
                return Err(t.at(
                    kpos,
                    &"",
                    &format!(
                        "unknown field `{}`; expected {TOP}",
                        crate::text::visible(other, false)
                    ),
                ));
            }
        }
        Ok(())
    })?;
    t.end()?;
    let missing = |field: &str| {
        here(
            name,
            top,
            "",
            &format!("missing field `{field}`; expected {TOP}"),
        )
    };
    let (p_pos, p) = p.ok_or_else(|| missing("P"))?;
    let (start_pos, start) = start.ok_or_else(|| missing("start"))?;

    let n = p.len();
    if n == 0 {
        return Err(here(
            name,
            p_pos,
            "P",
            "`P` is empty: expected at least one state",
        ));
    }
    state_index(n as u64 - 1, "the number of states").map_err(|m| here(name, p_pos, "P", &m))?;
    let mut states: Vec<Option<RawState>> = (0..n).map(|_| None).collect();
    for (key, kpos, spos, actions) in p {
        let s = index_key(&key, n, "state").map_err(|m| here(name, kpos, "P", &m))?;
        let k = actions.len();
        let mut by_action: Vec<Option<RawAction>> = (0..k).map(|_| None).collect();
        for (akey, akpos, apos, mut outs) in actions {
            let a = index_key(&akey, k, "action")
                .map_err(|m| here(name, akpos, &format!("P.{s}"), &m))?;
            for (i, o) in outs.iter_mut().enumerate() {
                o.at = Loc::Json(s, a, i);
            }
            by_action[a] = Some(RawAction { outs, pos: apos });
        }
        // Keys are distinct and in range, so every action is there.
        states[s] = Some(RawState {
            actions: by_action.into_iter().flatten().collect(),
            pos: spos,
        });
    }
    let states: Vec<RawState> = states.into_iter().flatten().collect();
    if let Some((ns, at)) = n_states
        && ns != n as u64
    {
        return Err(here(
            name,
            at,
            "n_states",
            &format!("`n_states` is {ns} but `P` has {n} states"),
        ));
    }
    if let Some((na, at)) = n_actions {
        let widest = states.iter().map(|s| s.actions.len()).max().unwrap_or(0);
        if na != widest as u64 {
            return Err(here(
                name,
                at,
                "n_actions",
                &format!("`n_actions` is {na} but the widest state of `P` has {widest} actions"),
            ));
        }
    }
    let start = match start {
        StartIn::Object(entries) => {
            let mut v = Vec::with_capacity(entries.len());
            for (key, kpos, p, p_pos) in entries {
                let s = key
                    .parse::<u64>()
                    .ok()
                    .filter(|_| key.bytes().all(|b| b.is_ascii_digit()))
                    .ok_or_else(|| {
                        here(
                            name,
                            kpos,
                            "start",
                            &format!(
                                "expected state numbers as keys, found `{}`",
                                crate::text::visible(&key, false)
                            ),
                        )
                    })?;
                let s = state_index(s, "start state").map_err(|m| here(name, kpos, "start", &m))?;
                v.push(RawStart {
                    s: s as u64,
                    p,
                    at: Loc::Start(s),
                    pos: kpos,
                    p_pos,
                });
            }
            v
        }
        StartIn::List(ps) => {
            if ps.len() != n {
                return Err(here(
                    name,
                    start_pos,
                    "start",
                    &format!(
                        "a list of probabilities has one per state: expected {n}, found {}",
                        ps.len()
                    ),
                ));
            }
            ps.into_iter()
                .enumerate()
                .filter(|(_, (p, _))| *p != 0.0)
                .map(|(s, (p, at))| RawStart {
                    s: s as u64,
                    p,
                    at: Loc::StartList(s),
                    pos: at,
                    p_pos: at,
                })
                .collect()
        }
    };
    Ok(Raw {
        states,
        start,
        start_pos,
        widest_for_empty: false,
    })
}

/// `P`: its position and its states as read.
/// The sizes are checked as it is read, so that what is kept stays within them.
fn read_p(t: &mut Text<'_>) -> Result<(Pos, Vec<StateIn>), String> {
    let mut states = Vec::new();
    // Actions and outcomes read so far (each at most the tables' entries).
    let (mut n_actions, mut n_outcomes) = (0usize, 0usize);
    let at = t.object(
        &InP(None, None, None, None),
        "an object of states `{\"0\": {\"0\": [[probability, next_state, reward, terminated], ...]}}`",
        |t, skey, kpos| {
            if states.len() >= MAX_STATES {
                return Err(t.at(
                    kpos,
                    &"P",
                    &format!("more than {MAX_STATES} states; a model has at most {MAX_STATES}"),
                ));
            }
            let spos = t.peek()?.1;
            let mut actions = Vec::new();
            t.object(
                &InP(Some(&skey), None, None, None),
                "an object of actions `{\"0\": [[probability, next_state, reward, terminated], ...]}`",
                |t, akey, akpos| {
                    n_actions += 1;
                    if n_actions > MAX_ENTRIES {
                        return Err(t.at(
                            akpos,
                            &InP(Some(&skey), None, None, None),
                            &format!("more than {MAX_ENTRIES} actions in all; a model's tables have at most {MAX_ENTRIES} entries"),
                        ));
                    }
                    let apos = t.peek()?.1;
                    let mut outs = Vec::new();
                    t.array(
                        &InP(Some(&skey), Some(&akey), None, None),
                        "a list of outcomes `[[probability, next_state, reward, terminated], ...]`",
                        |t, k| {
                            n_outcomes += 1;
                            if n_outcomes > MAX_ENTRIES {
                                let at = t.peek()?.1;
                                return Err(t.at(
                                    at,
                                    &InP(Some(&skey), Some(&akey), Some(k), None),
                                    &format!("more than {MAX_ENTRIES} outcomes; a model has at most {MAX_ENTRIES}"),
                                ));
                            }
                            outs.push(read_outcome(t, &skey, &akey, k)?);
                            Ok(())
                        },
                    )?;
                    actions.push((akey, akpos, apos, outs));
                    Ok(())
                },
            )?;
            states.push((skey, kpos, spos, actions));
            Ok(())
        },
    )?;
    Ok((at, states))
}

/// `[probability, next_state, reward, terminated]` at `P.s.a[k]`.
fn read_outcome(t: &mut Text<'_>, s: &str, a: &str, k: usize) -> Result<RawOut, String> {
    let mut o = RawOut {
        p: 0.0,
        next: 0,
        r: 0.0,
        term: false,
        at: Loc::Line,
        pos: [Pos::default(); 4],
    };
    let (at, len) = t.array(&InP(Some(s), Some(a), Some(k), None), OUTCOME, |t, i| {
        let path = InP(Some(s), Some(a), Some(k), Some(i));
        match i {
            0 => (o.p, o.pos[0]) = t.number(&path, "a probability")?,
            1 => (o.next, o.pos[1]) = t.index(&path, "a next state (a whole number >= 0)")?,
            2 => (o.r, o.pos[2]) = t.number(&path, "a reward")?,
            3 => (o.term, o.pos[3]) = t.boolean(&path, "`terminated`, true or false")?,
            _ => {
                let at = t.peek()?.1;
                return Err(t.at(
                    at,
                    &path,
                    &format!("expected {OUTCOME}: four values, found more"),
                ));
            }
        }
        Ok(())
    })?;
    if len != 4 {
        return Err(t.at(
            at,
            &InP(Some(s), Some(a), Some(k), None),
            &format!("expected {OUTCOME}: four values, found {len}"),
        ));
    }
    Ok(o)
}

/// `start`: an object `{"state": probability}` or a list of one probability per state.
fn read_start(t: &mut Text<'_>) -> Result<(Pos, StartIn), String> {
    const EXPECTED: &str =
        "an object `{\"state\": probability}` or a list of one probability per state";
    let (kind, at) = t.peek()?;
    if kind == Found::Array {
        let mut ps = Vec::new();
        t.array(&"start", EXPECTED, |t, i| {
            if i >= MAX_STATES {
                return Err(too_many_starts(t));
            }
            ps.push(t.number(&format_args!("start[{i}]"), "a probability")?);
            Ok(())
        })?;
        return Ok((at, StartIn::List(ps)));
    }
    let mut entries = Vec::new();
    t.object(&"start", EXPECTED, |t, key, kpos| {
        if entries.len() >= MAX_STATES {
            return Err(too_many_starts(t));
        }
        let (p, ppos) = t.number(
            &format_args!("start.{}", crate::text::visible(&key, false)),
            "a probability",
        )?;
        entries.push((key, kpos, p, ppos));
        Ok(())
    })?;
    Ok((at, StartIn::Object(entries)))
}

/// A start distribution longer than a model's states can be, refused where it goes on.
fn too_many_starts(t: &mut Text<'_>) -> String {
    match t.peek() {
        Ok((_, at)) => t.at(
            at,
            &"start",
            &format!(
                "more than {MAX_STATES} start states; a model has at most {MAX_STATES} states"
            ),
        ),
        Err(e) => e,
    }
}

/// The index of key `key` of an object of `len` entries numbered `0 .. len-1`.
fn index_key(key: &str, len: usize, what: &str) -> Result<usize, String> {
    match key.parse::<usize>() {
        Ok(i) if i < len && key.bytes().all(|b| b.is_ascii_digit()) && i.to_string() == key => {
            Ok(i)
        }
        _ => Err(format!(
            "expected {what}s numbered 0 .. {} (one key each), found the key `{}`{}",
            len.saturating_sub(1),
            crate::text::visible(key, false),
            if key.parse::<usize>().is_ok() {
                format!(
                    ": one is missing (with {len} keys the last would be {})",
                    len.saturating_sub(1)
                )
            } else {
                String::new()
            }
        )),
    }
}
