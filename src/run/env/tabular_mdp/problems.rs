//! The semantic check of a declared MDP (`tabular_mdp`'s parameters): `from` or
//! `states`, unique names, actions and outcomes of every non-terminal state,
//! probabilities that sum to 1 within [`TOLERANCE`], finite rewards, a start that names
//! declared states, and the size limit; each problem located by its path in the
//! environment.

use super::{MAX_ENTRIES, Reward, Start, TOLERANCE, TabularMdpParams};
use std::collections::HashMap;

fn closest<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let v: Vec<&str> = names.take(12).collect();
    v.join(", ")
}

impl TabularMdpParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = Vec::new();
        let mut bad = |p: String, m: String| out.push((p, m));
        if let Some(from) = &self.from {
            if !self.states.is_empty() {
                bad(
                    "states".into(),
                    "give either `states` (a declared MDP) or `from` (a model file), not both"
                        .into(),
                );
            }
            if self.start.is_some() {
                bad(
                    "start".into(),
                    "a model file (`from`) gives its own start distribution; remove `start`".into(),
                );
            }
            if let Some(m) = crate::run::env::model_file::path_problem(from) {
                bad("from".into(), m);
            }
            return out;
        }
        if self.states.is_empty() {
            bad(
                "states".into(),
                "must list at least one state (or name a model file with `from`)".into(),
            );
            return out;
        }
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, s) in self.states.iter().enumerate() {
            if let Some(j) = index.insert(s.name.as_str(), i) {
                bad(
                    format!("states[{i}].name"),
                    format!("duplicate state name `{}` (also states[{j}])", s.name),
                );
            }
        }
        let known = || closest(self.states.iter().map(|s| s.name.as_str()));
        let prob_ok = |p: f64| (0.0..=1.0).contains(&p);
        let mut entries = 0usize;
        let mut widest = 1usize;
        for (i, s) in self.states.iter().enumerate() {
            let sp = format!("states[{i}]");
            if s.terminal && !s.actions.is_empty() {
                bad(
                    format!("{sp}.actions"),
                    format!("terminal state `{}` must not have actions", s.name),
                );
            }
            if !s.terminal && s.actions.is_empty() {
                bad(
                    format!("{sp}.actions"),
                    format!(
                        "non-terminal state `{}` needs at least one action (or `terminal: true`)",
                        s.name
                    ),
                );
            }
            let mut count = 0usize;
            let mut action_names: HashMap<&str, usize> = HashMap::new();
            for (j, a) in s.actions.iter().enumerate() {
                let ap = format!("{sp}.actions[{j}]");
                if let Some(k) = action_names.insert(a.name.as_str(), j) {
                    bad(
                        format!("{ap}.name"),
                        format!(
                            "duplicate action name `{}` in state `{}` (also actions[{k}])",
                            a.name, s.name
                        ),
                    );
                }
                if a.copies == 0 || a.copies > 10_000 {
                    bad(
                        format!("{ap}.copies"),
                        format!("must be in 1 ..= 10000, found {}", a.copies),
                    );
                }
                count = count.saturating_add(a.copies);
                entries = entries.saturating_add(a.copies.saturating_mul(a.outcomes.len()));
                if a.outcomes.is_empty() {
                    bad(
                        format!("{ap}.outcomes"),
                        "must list at least one outcome".into(),
                    );
                    continue;
                }
                let mut total = 0.0;
                for (k, o) in a.outcomes.iter().enumerate() {
                    let op = format!("{ap}.outcomes[{k}]");
                    if !index.contains_key(o.next.as_str()) {
                        bad(
                            format!("{op}.next"),
                            format!("no state `{}`; expected one of {}", o.next, known()),
                        );
                    }
                    if !prob_ok(o.probability) {
                        bad(
                            format!("{op}.probability"),
                            format!("must be a probability in [0, 1], found {}", o.probability),
                        );
                    }
                    total += o.probability;
                    reward_problems(&o.reward, &format!("{op}.reward"), &mut bad);
                }
                if (total - 1.0).abs() > TOLERANCE && total.is_finite() {
                    bad(
                        format!("{ap}.outcomes"),
                        format!(
                            "the probabilities of action `{}` in state `{}` sum to {total}, expected 1 (within {TOLERANCE})",
                            a.name, s.name
                        ),
                    );
                }
            }
            widest = widest.max(count);
        }
        if self.states.len().saturating_mul(widest) > MAX_ENTRIES {
            bad(
                "states".into(),
                format!(
                    "{} states with up to {widest} actions make tables of more than {MAX_ENTRIES} entries",
                    self.states.len()
                ),
            );
        }
        if entries > MAX_ENTRIES {
            bad(
                "states".into(),
                format!(
                    "the actions' copies and outcomes make {entries} transitions; at most {MAX_ENTRIES}"
                ),
            );
        }
        let start_state =
            |name: &str, path: String, bad: &mut dyn FnMut(String, String)| match index.get(name) {
                None => bad(
                    path,
                    format!("no state `{name}`; expected one of {}", known()),
                ),
                Some(&i) if self.states[i].terminal => bad(
                    path,
                    format!("the start state `{name}` is terminal: episodes would be empty"),
                ),
                _ => {}
            };
        match &self.start {
            None => bad(
                "start".into(),
                "expected `start`: a state's name or a distribution `{ name: probability }`".into(),
            ),
            Some(Start::State(name)) => start_state(name, "start".into(), &mut bad),
            Some(Start::Distribution(d)) => {
                if d.is_empty() {
                    bad("start".into(), "the start distribution is empty".into());
                }
                let mut total = 0.0;
                for (name, &p) in d {
                    start_state(name, format!("start.{name}"), &mut bad);
                    if !prob_ok(p) {
                        bad(
                            format!("start.{name}"),
                            format!("must be a probability in [0, 1], found {p}"),
                        );
                    }
                    total += p;
                }
                if !d.is_empty() && (total - 1.0).abs() > TOLERANCE && total.is_finite() {
                    bad(
                        "start".into(),
                        format!(
                            "the start probabilities sum to {total}, expected 1 (within {TOLERANCE})"
                        ),
                    );
                }
            }
        }
        out
    }
}

fn reward_problems(r: &Reward, path: &str, bad: &mut impl FnMut(String, String)) {
    match r {
        Reward::Fixed(v) if !v.is_finite() => {
            bad(path.into(), format!("must be a finite number, found {v}"))
        }
        Reward::Fixed(_) => {}
        Reward::Normal(n) => {
            if !n.normal.mean.is_finite() {
                bad(
                    format!("{path}.normal.mean"),
                    format!("must be a finite number, found {}", n.normal.mean),
                );
            }
            if !(n.normal.sd.is_finite() && n.normal.sd >= 0.0) {
                bad(
                    format!("{path}.normal.sd"),
                    format!("must be a finite number >= 0, found {}", n.normal.sd),
                );
            }
        }
        Reward::Discrete(d) => {
            if d.discrete.is_empty() {
                bad(
                    format!("{path}.discrete"),
                    "must list at least one value".into(),
                );
                return;
            }
            let mut total = 0.0;
            for (k, v) in d.discrete.iter().enumerate() {
                if !v.value.is_finite() {
                    bad(
                        format!("{path}.discrete[{k}].value"),
                        format!("must be a finite number, found {}", v.value),
                    );
                }
                if !(0.0..=1.0).contains(&v.probability) {
                    bad(
                        format!("{path}.discrete[{k}].probability"),
                        format!("must be a probability in [0, 1], found {}", v.probability),
                    );
                }
                total += v.probability;
            }
            if (total - 1.0).abs() > TOLERANCE && total.is_finite() {
                bad(
                    format!("{path}.discrete"),
                    format!("the probabilities sum to {total}, expected 1 (within {TOLERANCE})"),
                );
            }
        }
    }
}
