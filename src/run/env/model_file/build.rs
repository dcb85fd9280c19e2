//! A model file as read, checked and compiled into the tables of a [`TabularMdp`]
//! ([`super`]): every problem located, up to ten at once.

use super::{Loc, MAX_MAGNITUDE, Pos, Raw, here};
use crate::run::env::tables::{RewardDist, Tables};
use crate::run::env::tabular_mdp::{MAX_ENTRIES, TOLERANCE, TabularMdp};

/// Check the model as read and compile its tables.
pub(super) fn build(raw: Raw, name: &str) -> Result<(TabularMdp, (u64, u64)), String> {
    let n = raw.states.len();
    let widest = raw
        .states
        .iter()
        .map(|s| s.actions.len())
        .max()
        .unwrap_or(0)
        .max(1);
    if n.saturating_mul(widest) > MAX_ENTRIES {
        return Err(format!(
            "{n} states with up to {widest} actions make tables of more than {MAX_ENTRIES} entries"
        ));
    }
    let total: usize = raw
        .states
        .iter()
        .flat_map(|s| s.actions.iter().map(|a| a.outs.len()))
        .fold(0, usize::saturating_add);
    if total > MAX_ENTRIES {
        return Err(format!(
            "{total} outcomes; a model has at most {MAX_ENTRIES}"
        ));
    }
    let outcomes = || {
        raw.states
            .iter()
            .flat_map(|s| s.actions.iter().flat_map(|a| a.outs.iter()))
    };
    // Next states in range, and the states entered as terminated.
    // In CSV, a state without lines (actions) of its own is terminal too.
    let mut terminal: Vec<bool> = raw
        .states
        .iter()
        .map(|s| raw.widest_for_empty && s.actions.is_empty())
        .collect();
    for o in outcomes() {
        if o.next >= n as u64 {
            return Err(here(
                name,
                o.pos[1],
                &o.at.path(),
                &format!(
                    "next state {} is out of range: the states are 0 .. {}",
                    o.next,
                    n - 1
                ),
            ));
        }
        if o.term {
            terminal[o.next as usize] = true;
        }
    }
    let mut problems: Vec<String> = Vec::new();
    let mut bad = |pos: Pos, path: &str, m: String| {
        if problems.len() < 10 {
            problems.push(here(name, pos, path, &m));
        }
    };
    for (s, state) in raw.states.iter().enumerate() {
        if terminal[s] {
            continue;
        }
        if state.actions.is_empty() {
            bad(
                state.pos,
                &format!("P.{s}"),
                format!(
                    "state {s} has no actions but is not terminal: no outcome enters it with `terminated` true"
                ),
            );
            continue;
        }
        for (a, action) in state.actions.iter().enumerate() {
            let outs = &action.outs;
            if outs.is_empty() {
                bad(
                    action.pos,
                    &format!("P.{s}.{a}"),
                    format!("action {a} of state {s} has no outcomes; expected at least one"),
                );
                continue;
            }
            let mut sum = 0.0;
            for o in outs {
                let at = o.at.path();
                // Within the tolerance above 1: a merged outcome's sum may round up.
                if !(0.0..=1.0 + TOLERANCE).contains(&o.p) {
                    bad(
                        o.pos[0],
                        &at,
                        format!("expected a probability in [0, 1], found {}", o.p),
                    );
                }
                sum += o.p;
                if !o.r.is_finite() || o.r.abs() > MAX_MAGNITUDE {
                    bad(
                        o.pos[2],
                        &at,
                        format!(
                            "expected a finite reward of magnitude at most {MAX_MAGNITUDE:e}, found {}",
                            o.r
                        ),
                    );
                }
                let t = terminal[o.next as usize];
                if o.term != t {
                    bad(
                        o.pos[3],
                        &at,
                        format!(
                            "says `terminated` {} for next state {}, but state {} is {}",
                            o.term,
                            o.next,
                            o.next,
                            if t {
                                "terminal (another outcome enters it as terminated, or it has no actions of its own)"
                            } else {
                                "not terminal (no outcome enters it as terminated)"
                            }
                        ),
                    );
                }
            }
            if sum.is_finite() && (sum - 1.0).abs() > TOLERANCE {
                // The action's list in JSON (`P.s.a`), its first line in CSV.
                let path = match outs[0].at {
                    Loc::Json(..) => format!("P.{s}.{a}"),
                    _ => String::new(),
                };
                bad(
                    action.pos,
                    &path,
                    format!(
                        "the probabilities of action {a} in state {s} sum to {sum}, expected 1 (within {TOLERANCE})"
                    ),
                );
            }
        }
    }
    if raw.start.is_empty() {
        bad(raw.start_pos, "", "the start distribution is empty: expected at least one start state (`start` in JSON, a line with empty `state` and `action` in CSV)".into());
    }
    let mut seen = vec![false; n];
    let mut start_sum = 0.0;
    for e in &raw.start {
        let (s, p) = (e.s, e.p);
        let at = e.at.path();
        if s >= n as u64 {
            bad(
                e.pos,
                &at,
                format!(
                    "start state {s} is out of range: the states are 0 .. {}",
                    n - 1
                ),
            );
            continue;
        }
        if std::mem::replace(&mut seen[s as usize], true) {
            bad(e.pos, &at, format!("start state {s} is listed twice"));
        }
        if terminal[s as usize] && p > 0.0 {
            bad(
                e.pos,
                &at,
                format!("start state {s} is terminal: episodes would be empty"),
            );
        }
        if !(0.0..=1.0).contains(&p) {
            bad(
                e.p_pos,
                &at,
                format!("expected a probability in [0, 1], found {p}"),
            );
        }
        start_sum += p;
    }
    if !raw.start.is_empty() && start_sum.is_finite() && (start_sum - 1.0).abs() > TOLERANCE {
        bad(
            raw.start_pos,
            "",
            format!("the start probabilities sum to {start_sum}, expected 1 (within {TOLERANCE})"),
        );
    }
    if !problems.is_empty() {
        return Err(problems.join("; "));
    }
    let actions: Vec<usize> = raw
        .states
        .iter()
        .map(|a| match a.actions.len() {
            0 if raw.widest_for_empty => widest,
            k => k.max(1),
        })
        .collect();
    let mut t = Tables::new(actions.clone(), terminal.clone());
    let na = t.n_actions;
    let mut merged: Vec<(usize, f64, RewardDist)> = Vec::new();
    let (mut transitions, mut reads) = (0u64, 0u64);
    for (s, state) in raw.states.iter().enumerate() {
        for a in 0..na {
            merged.clear();
            if !terminal[s]
                && let Some(action) = state.actions.get(a)
            {
                // As `Tables::from_outcomes`: same next state and reward merged in order.
                for o in &action.outs {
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
        .filter(|e| e.p > 0.0)
        .map(|e| (e.s as usize, e.p))
        .collect();
    t.set_starts(starts);
    Ok((TabularMdp::from_tables(t), (transitions, reads)))
}
