//! The exact, sparse model of a tabular environment: every `(state, action)`'s outcomes
//! ([`Transition`]: next state, probability, reward), terminal states absorbing. Dynamic
//! programming, exact evaluation and the model-vs-sampling checks read it.

/// One possible outcome of `(s, a)` in the model: `p(next | s, a)` and `r(s, a, next)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    pub next: usize,
    pub prob: f64,
    pub reward: f64,
}

/// The exact, sparse model of a tabular environment.
///
/// Terminal states are absorbing: every action returns to the state with reward 0, so
/// dynamic programming needs no special case.
#[derive(Clone, Debug)]
pub struct Model {
    n_states: usize,
    n_actions: usize,
    /// Actions available in each state (`0 .. actions[s]`), or empty when every state has
    /// all `n_actions`.
    actions: Vec<usize>,
    /// `offsets[s * n_actions + a] .. offsets[s * n_actions + a + 1]` indexes `transitions`
    /// (an empty range for an action a state does not have).
    offsets: Vec<usize>,
    transitions: Vec<Transition>,
    terminal: Vec<bool>,
}

impl Model {
    /// Build a model from a function listing the outcomes of each `(s, a)`.
    ///
    /// Outcomes with the same next state and reward are merged; probabilities of each
    /// `(s, a)` must sum to one (checked in debug builds).
    pub fn from_fn(
        n_states: usize,
        n_actions: usize,
        terminal: Vec<bool>,
        outcomes: impl FnMut(usize, usize, &mut Vec<Transition>),
    ) -> Self {
        Self::with_actions(n_states, n_actions, Vec::new(), terminal, outcomes)
    }

    /// As [`Model::from_fn`] for states with their own numbers of actions: state `s` has
    /// actions `0 .. actions[s]` (each at least 1, at most `n_actions`), or all
    /// `n_actions` when `actions` is empty. A terminal state's actions return to it.
    #[allow(clippy::needless_range_loop)]
    pub fn with_actions(
        n_states: usize,
        n_actions: usize,
        actions: Vec<usize>,
        terminal: Vec<bool>,
        mut outcomes: impl FnMut(usize, usize, &mut Vec<Transition>),
    ) -> Self {
        let mut offsets = Vec::with_capacity(n_states * n_actions + 1);
        let mut transitions = Vec::new();
        let mut buf = Vec::new();
        offsets.push(0);
        for s in 0..n_states {
            let available = actions.get(s).copied().unwrap_or(n_actions);
            for a in 0..n_actions {
                buf.clear();
                if a >= available {
                    offsets.push(transitions.len());
                    continue;
                }
                if terminal[s] {
                    buf.push(Transition {
                        next: s,
                        prob: 1.0,
                        reward: 0.0,
                    });
                } else {
                    outcomes(s, a, &mut buf);
                }
                let start = transitions.len();
                for t in buf.drain(..) {
                    if t.prob == 0.0 {
                        continue;
                    }
                    if let Some(m) = transitions[start..].iter_mut().find(|m: &&mut Transition| {
                        m.next == t.next && m.reward.to_bits() == t.reward.to_bits()
                    }) {
                        m.prob += t.prob;
                    } else {
                        transitions.push(t);
                    }
                }
                debug_assert!(
                    (transitions[start..].iter().map(|t| t.prob).sum::<f64>() - 1.0).abs() < 1e-9,
                    "probabilities of ({s}, {a}) do not sum to 1"
                );
                offsets.push(transitions.len());
            }
        }
        Model {
            n_states,
            n_actions,
            actions,
            offsets,
            transitions,
            terminal,
        }
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// The most actions of any state (the width of the dense tables).
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The number of actions available in `s`: actions `0 .. actions(s)`.
    #[inline]
    pub fn actions(&self, s: usize) -> usize {
        self.actions.get(s).copied().unwrap_or(self.n_actions)
    }

    /// The outcomes of taking `a` in `s`.
    #[inline]
    pub fn outcomes(&self, s: usize, a: usize) -> &[Transition] {
        let i = s * self.n_actions + a;
        &self.transitions[self.offsets[i]..self.offsets[i + 1]]
    }

    pub fn is_terminal(&self, s: usize) -> bool {
        self.terminal[s]
    }
}
