//! Indicators: per-step or per-episode events a suite asks to record, such as "action
//! `left` taken in state `A`" (Sutton & Barto, Figure 6.5) or "an optimal action taken"
//! (Figure 2.2). Each compiles to a mask over the dense `(state, action)` table, so the
//! recorder's test per step is one lookup; with no indicators it costs one branch.
//!
//! A per-step indicator is 1 at a timestep when the action taken matches; a per-episode
//! indicator is 1 for an episode in which a matching action was taken at least once. The
//! series are stored run-length encoded ([`IndicatorSeries`]).

use crate::run::env::{Environment, Model};
use crate::run::policy::max_value;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One indicator of a suite's experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IndicatorSpec {
    /// Name, unique in the experiment (figures select it with `indicator: NAME`).
    pub name: String,
    /// The event.
    pub kind: IndicatorKind,
    /// `action_taken`: the state, by name (declared MDPs) or index.
    #[serde(default)]
    pub state: Option<Ref>,
    /// `action_taken`: the action, by name (declared MDPs) or index.
    #[serde(default)]
    pub action: Option<Ref>,
    /// Record per `step` (default; against timesteps) or per `episode` (against episodes).
    #[serde(default)]
    pub per: Per,
}

/// The event an indicator records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum IndicatorKind {
    /// The given action taken in the given state.
    ActionTaken,
    /// An optimal action taken (optimal under the exact model, by Q-value iteration with
    /// the algorithm's discount; ties within 1e-9 all count).
    OptimalAction,
}

/// Per step or per episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Per {
    #[default]
    Step,
    Episode,
}

/// A state or an action, by index or by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Ref {
    Index(usize),
    Name(String),
}

impl std::fmt::Display for Ref {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ref::Index(i) => write!(f, "{i}"),
            Ref::Name(n) => write!(f, "`{n}`"),
        }
    }
}

/// One repetition's series of an indicator, run-length encoded: alternating run lengths
/// of 0s and 1s, starting with 0s (the first run may be empty).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IndicatorSeries {
    pub runs: Vec<u64>,
}

impl IndicatorSeries {
    #[inline]
    fn push(&mut self, bit: bool) {
        if self.runs.is_empty() && bit {
            self.runs.push(0);
        }
        // runs alternate 0s, 1s, 0s, ...: the last run holds 1s when the count is even
        let last_is_one = !self.runs.is_empty() && self.runs.len().is_multiple_of(2);
        match self.runs.last_mut() {
            Some(n) if last_is_one == bit => *n += 1,
            _ => self.runs.push(1),
        }
    }

    /// The number of recorded values.
    pub fn len(&self) -> u64 {
        self.runs.iter().sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Write the values (0 or 1) into `out`, which must have `len()` entries.
    pub fn decode_into(&self, out: &mut [f64]) {
        let mut t = 0usize;
        for (k, &n) in self.runs.iter().enumerate() {
            let n = n as usize;
            out[t..t + n].fill((k % 2) as f64);
            t += n;
        }
    }
}

/// An indicator compiled for one environment.
#[derive(Clone, Debug)]
pub struct Compiled {
    mask: Vec<bool>,
    per_episode: bool,
    in_episode: bool,
    series: IndicatorSeries,
}

impl Compiled {
    #[inline]
    pub(crate) fn observe(&mut self, i: usize) {
        let bit = self.mask[i];
        if self.per_episode {
            self.in_episode |= bit;
        } else {
            self.series.push(bit);
        }
    }

    pub(crate) fn end_episode(&mut self) {
        if self.per_episode {
            self.series.push(self.in_episode);
            self.in_episode = false;
        }
    }

    pub(crate) fn finish(self) -> IndicatorSeries {
        self.series
    }
}

fn resolve(r: &Ref, names: &[String], n: usize, what: &str) -> Result<usize, String> {
    match r {
        Ref::Index(i) if *i < n => Ok(*i),
        Ref::Index(i) => Err(format!("{what} {i} does not exist (there are {n})")),
        Ref::Name(s) => names.iter().position(|x| x == s).ok_or_else(|| {
            if names.is_empty() {
                format!("{what} `{s}`: this environment has no named {what}s; use an index")
            } else {
                format!("no {what} `{s}`; expected one of {}", names.join(", "))
            }
        }),
    }
}

/// The optimal actions of every state under the exact model: a mask over the dense table.
/// In-place Q-value iteration from zero until the largest change is below 1e-10 (at most
/// 10 000 sweeps); actions within 1e-9 of the maximum count as optimal.
pub fn optimal_mask(model: &Model, gamma: f64) -> Vec<bool> {
    let (ns, na) = (model.n_states(), model.n_actions());
    let mut q = vec![0.0; ns * na];
    for _ in 0..10_000 {
        let mut delta: f64 = 0.0;
        for s in 0..ns {
            for a in 0..model.actions(s) {
                let new: f64 = model
                    .outcomes(s, a)
                    .iter()
                    .map(|t| {
                        let k = model.actions(t.next);
                        t.prob * (t.reward + gamma * max_value(&q[t.next * na..t.next * na + k]))
                    })
                    .sum();
                delta = delta.max((new - q[s * na + a]).abs());
                q[s * na + a] = new;
            }
        }
        if delta < 1e-10 {
            break;
        }
    }
    let mut mask = vec![false; ns * na];
    for s in 0..ns {
        let r = &q[s * na..s * na + model.actions(s)];
        let m = max_value(r);
        for (a, &v) in r.iter().enumerate() {
            mask[s * na + a] = v >= m - 1e-9;
        }
    }
    mask
}

/// Compile the indicators for `env`; `gamma` is the learner's discount. An error names
/// the index of the indicator and its field.
pub fn compile<E: Environment>(
    specs: &[IndicatorSpec],
    env: &E,
    gamma: f64,
) -> Result<Vec<Compiled>, (usize, String, String)> {
    let (ns, na) = (env.n_states(), env.n_actions());
    let names = env.names();
    let mut out = Vec::with_capacity(specs.len());
    let mut optimal: Option<Vec<bool>> = None;
    for (k, spec) in specs.iter().enumerate() {
        let mask = match spec.kind {
            IndicatorKind::OptimalAction => {
                if spec.state.is_some() || spec.action.is_some() {
                    return Err((
                        k,
                        "state".into(),
                        "an `optimal_action` indicator takes no state or action".into(),
                    ));
                }
                optimal
                    .get_or_insert_with(|| optimal_mask(&env.model(), gamma))
                    .clone()
            }
            IndicatorKind::ActionTaken => {
                let (Some(sr), Some(ar)) = (&spec.state, &spec.action) else {
                    return Err((
                        k,
                        "state".into(),
                        "an `action_taken` indicator needs a `state` and an `action`".into(),
                    ));
                };
                let s =
                    resolve(sr, &names.states, ns, "state").map_err(|m| (k, "state".into(), m))?;
                let empty = Vec::new();
                let anames = names.actions.get(s).unwrap_or(&empty);
                let a = resolve(ar, anames, env.actions(s), "action")
                    .map_err(|m| (k, "action".into(), format!("{m} (in state {sr})")))?;
                let mut mask = vec![false; ns * na];
                mask[s * na + a] = true;
                mask
            }
        };
        out.push(Compiled {
            mask,
            per_episode: spec.per == Per::Episode,
            in_episode: false,
            series: IndicatorSeries::default(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_round_trip() {
        let bits = [true, true, false, true, false, false, false, true];
        let mut s = IndicatorSeries::default();
        for &b in &bits {
            s.push(b);
        }
        assert_eq!(s.runs, vec![0, 2, 1, 1, 3, 1]);
        let mut out = vec![0.0; s.len() as usize];
        s.decode_into(&mut out);
        let want: Vec<f64> = bits.iter().map(|&b| b as u8 as f64).collect();
        assert_eq!(out, want);
        let mut z = IndicatorSeries::default();
        z.push(false);
        z.push(false);
        assert_eq!(z.runs, vec![2]);
    }
}
