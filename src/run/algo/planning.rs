//! What the planning learners share (Sutton & Barto 2018, chapter 8; `docs/src/planning.md`):
//! the learned deterministic model of Dyna-Q and Dyna-Q+ (§8.2, §8.3), and the measure of
//! "updates until the greedy policy is optimal" (Example 8.4).
//!
//! Every table is allocated once per repetition, sized `states x actions`; nothing is
//! allocated per step.

use crate::run::env::Environment;

/// The learned model: for every `(s, a)` tried, the last outcome observed (next state,
/// reward, terminal), as the book's tabular Dyna-Q keeps it; in a stochastic environment it
/// is therefore the last sample, not a distribution. `observed` lists the pairs in the
/// order they were first modelled, for the uniform choice of a previously observed pair.
pub(crate) struct LearnedModel {
    pub next: Vec<u32>,
    pub reward: Vec<f64>,
    pub terminal: Vec<bool>,
    /// Whether the pair has an entry.
    pub known: Vec<bool>,
    /// The real time step at which the pair was last tried (Dyna-Q+'s `tau` is the time
    /// since); 0 for a pair modelled without being tried.
    pub last_tried: Vec<u64>,
    /// The modelled pairs `s * n_actions + a`, first-modelled order.
    pub observed: Vec<u32>,
    /// Whether the state has been visited (Dyna-Q+ with untried actions).
    pub visited: Vec<bool>,
}

impl LearnedModel {
    /// An empty model for `n_states x n_actions` pairs (allocated once per repetition).
    pub fn new(n_states: usize, n_actions: usize) -> Self {
        let n = n_states * n_actions;
        LearnedModel {
            next: vec![0; n],
            reward: vec![0.0; n],
            terminal: vec![false; n],
            known: vec![false; n],
            last_tried: vec![0; n],
            observed: Vec::with_capacity(n),
            visited: vec![false; n_states],
        }
    }

    /// Record the outcome of trying pair `i` at real time step `t` (its last outcome
    /// replaces any earlier one).
    #[inline(always)]
    pub fn record(&mut self, i: usize, next: usize, reward: f64, terminal: bool, t: u64) {
        if !self.known[i] {
            self.known[i] = true;
            self.observed.push(i as u32);
        }
        self.next[i] = next as u32;
        self.reward[i] = reward;
        self.terminal[i] = terminal;
        self.last_tried[i] = t;
    }

    /// The target of a planning update of pair `j` at real time `now`: the modelled
    /// reward, plus Dyna-Q+'s bonus `kappa * sqrt(tau)` (`tau = now - last_tried[j]`)
    /// when `kappa` is given, plus `gamma * max_a Q(S', a)` unless `S'` is terminal.
    #[inline(always)]
    pub fn target<E: Environment>(
        &self,
        j: usize,
        q: &[f64],
        env: &E,
        gamma: f64,
        kappa: Option<f64>,
        now: u64,
    ) -> f64 {
        let na = env.n_actions();
        let mut r = self.reward[j];
        if let Some(k) = kappa {
            r += k * (now.saturating_sub(self.last_tried[j]) as f64).sqrt();
        }
        if self.terminal[j] {
            r
        } else {
            r + gamma * max_q(q, env, self.next[j] as usize, na)
        }
    }

    /// Dyna-Q+'s treatment of untried actions (the book's footnote to §8.3): on the
    /// first visit of `s`, every action `0 .. actions` not yet modelled is modelled as
    /// leading back to `s` with reward 0, tried at time 0, in action order.
    #[inline(always)]
    pub fn visit_state(&mut self, s: usize, actions: usize, n_actions: usize) {
        if self.visited[s] {
            return;
        }
        self.visited[s] = true;
        for a in 0..actions {
            let i = s * n_actions + a;
            if !self.known[i] {
                self.record(i, s, 0.0, false, 0);
            }
        }
    }
}

/// Measures updates until the greedy path from the start first has the shortest length
/// to a terminal state (times `tolerance`, rounded down), on the exact model of a
/// deterministic environment (Example 8.4). The greedy action is the first maximal
/// Q-value (lowest action index); the path is followed on the environment's exact
/// transitions. Undefined (never reached) for a stochastic environment, several starts,
/// or no terminal state reachable from the start.
pub(crate) struct OptimalTracker {
    /// `next[s * n_actions + a]` of the exact model (deterministic).
    next: Vec<u32>,
    terminal: Vec<bool>,
    actions: Vec<u32>,
    start: usize,
    n_actions: usize,
    /// The longest greedy path accepted as optimal; `None`: not measurable.
    accept: Option<usize>,
    /// The updates counted when the path was first optimal.
    pub reached: Option<u64>,
    /// The states of the last greedy path followed, and whether a Q-value of one of them
    /// changed since: the path depends only on the greedy actions of its own states, so
    /// it is followed again only then (an exact shortcut, not a sampling of the checks).
    path: Vec<u32>,
    on_path: Vec<bool>,
    dirty: bool,
}

impl OptimalTracker {
    /// Build from the environment's exact model (once per repetition). `tolerance` is at
    /// least 1 (checked by the learners' parameter problems).
    pub fn new<E: Environment>(env: &E, tolerance: f64) -> Self {
        let model = env.model();
        let (ns, na) = (env.n_states(), env.n_actions());
        let mut next = vec![0u32; ns * na];
        let mut deterministic = true;
        for s in 0..ns {
            for a in 0..env.actions(s) {
                match model.outcomes(s, a) {
                    [t] => next[s * na + a] = t.next as u32,
                    _ => deterministic = false,
                }
            }
        }
        let terminal: Vec<bool> = (0..ns).map(|s| model.is_terminal(s)).collect();
        let actions: Vec<u32> = (0..ns).map(|s| env.actions(s) as u32).collect();
        let starts = env.starts();
        let start = starts.first().map_or(0, |s| s.0);
        let shortest = (deterministic && starts.len() == 1)
            .then(|| shortest_path(&next, &terminal, &actions, na, start))
            .flatten();
        let accept = shortest.map(|l| ((l as f64) * tolerance).floor().max(l as f64) as usize);
        OptimalTracker {
            next,
            terminal,
            actions,
            start,
            n_actions: na,
            path: Vec::with_capacity(accept.map_or(0, |a| a + 1)),
            on_path: vec![false; if accept.is_some() { ns } else { 0 }],
            dirty: true,
            accept,
            reached: None,
        }
    }

    /// Whether there is still something to measure (the cheap test before [`Self::check`]).
    #[inline(always)]
    pub fn pending(&self) -> bool {
        self.reached.is_none() && self.accept.is_some()
    }

    /// Note that a Q-value of state `s` changed (cheap: the path is followed again only
    /// when one of its own states changed).
    #[inline(always)]
    pub fn touched(&mut self, s: usize) {
        if let Some(on) = self.on_path.get(s) {
            self.dirty |= *on;
        }
    }

    /// Follow the greedy path of `q` from the start for at most the accepted length
    /// (unless no state of the last path has changed); when it reaches a terminal state,
    /// record `updates`.
    pub fn check(&mut self, q: &[f64], updates: u64) {
        let Some(accept) = self.accept else { return };
        if !self.dirty {
            return;
        }
        self.dirty = false;
        for &s in &self.path {
            self.on_path[s as usize] = false;
        }
        self.path.clear();
        let na = self.n_actions;
        let mut s = self.start;
        for _ in 0..accept {
            self.path.push(s as u32);
            self.on_path[s] = true;
            let row = &q[s * na..s * na + self.actions[s] as usize];
            let mut best = 0;
            for (a, &v) in row.iter().enumerate() {
                if v > row[best] {
                    best = a;
                }
            }
            s = self.next[s * na + best] as usize;
            if self.terminal[s] {
                self.reached = Some(updates);
                return;
            }
        }
    }
}

/// The fewest steps from `start` to a terminal state (breadth-first search), if any.
fn shortest_path(
    next: &[u32],
    terminal: &[bool],
    actions: &[u32],
    na: usize,
    start: usize,
) -> Option<usize> {
    if terminal[start] {
        return Some(0);
    }
    let mut dist = vec![u32::MAX; terminal.len()];
    let mut queue = std::collections::VecDeque::from([start]);
    dist[start] = 0;
    while let Some(s) = queue.pop_front() {
        for a in 0..actions[s] as usize {
            let n = next[s * na + a] as usize;
            if dist[n] == u32::MAX {
                dist[n] = dist[s] + 1;
                if terminal[n] {
                    return Some(dist[n] as usize);
                }
                queue.push_back(n);
            }
        }
    }
    None
}

/// `max_a Q(s, a)` over the actions of `s`.
#[inline(always)]
pub(crate) fn max_q<E: Environment>(q: &[f64], env: &E, s: usize, na: usize) -> f64 {
    crate::run::policy::max_value(super::row_of(q, env, s, na))
}

/// Problems of the parameters every planning learner shares.
pub(crate) fn tolerance_problems(tolerance: f64, out: &mut Vec<(String, String)>) {
    if !(tolerance.is_finite() && tolerance >= 1.0) {
        out.push((
            "optimal_tolerance".into(),
            format!("must be a number of at least 1, found {tolerance}"),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::grid_map::{GridMap, GridMapParams};

    fn corridor(rows: &[&str]) -> GridMap {
        let p: GridMapParams = serde_json::from_value(serde_json::json!({
            "rows": rows, "goal_reward": 1.0, "step_reward": 0.0
        }))
        .unwrap();
        GridMap::new(&p)
    }

    #[test]
    fn the_tracker_accepts_only_the_shortest_greedy_path() {
        // S . . G in one row: shortest path 3 steps right (action 1)
        let env = corridor(&["S..G"]);
        let mut t = OptimalTracker::new(&env, 1.0);
        assert_eq!(t.accept, Some(3));
        let mut q = vec![0.0; 16];
        t.check(&q, 5); // all ties: action 0 (up) stays put
        assert_eq!(t.reached, None);
        for s in 0..3 {
            q[s * 4 + 1] = 1.0;
        }
        // the last path was state 0 alone: changes elsewhere do not make it look again
        t.touched(2);
        t.check(&q, 6);
        assert_eq!(t.reached, None);
        t.touched(0);
        t.check(&q, 7);
        assert_eq!(t.reached, Some(7));
        assert!(!t.pending());
        // a tolerance of 1.5 accepts 4 steps
        assert_eq!(OptimalTracker::new(&env, 1.5).accept, Some(4));
    }

    #[test]
    fn the_bonus_is_kappa_sqrt_tau_on_a_hand_built_history() {
        // S . G: states 0, 1, 2 (goal); actions up 0, right 1, down 2, left 3
        let env = corridor(&["S.G"]);
        let mut m = LearnedModel::new(3, 4);
        // t = 1: left from 0 (a wall: back to 0, reward 0); t = 2: right to 1;
        // t = 3: right from 1 into the goal (reward 1)
        m.visit_state(0, 4, 4);
        m.record(3, 0, 0.0, false, 1);
        m.record(1, 1, 0.0, false, 2);
        m.visit_state(1, 4, 4);
        m.record(4 + 1, 2, 1.0, true, 3);
        let mut q = vec![0.0; 12];
        q[4 + 1] = 0.5; // Q(1, right)
        q[4 + 2] = 0.25; // Q(1, down)
        let (gamma, kappa) = (0.9, 0.01);
        // Q(0, right) at t = 10: tau = 8, next state 1 with max Q = 0.5
        let want = 0.0 + kappa * 8f64.sqrt() + gamma * 0.5;
        assert_eq!(m.target(1, &q, &env, gamma, Some(kappa), 10), want);
        // Q(0, up), never tried: back to 0 with reward 0, tau = 10 (tried at time 0)
        let want = kappa * 10f64.sqrt() + gamma * 0.0;
        assert_eq!(m.target(0, &q, &env, gamma, Some(kappa), 10), want);
        // Q(1, right) into the goal: no bootstrap, tau = 7
        assert_eq!(
            m.target(5, &q, &env, gamma, Some(kappa), 10),
            1.0 + kappa * 7f64.sqrt()
        );
        // without kappa (Dyna-Q): the model's reward and bootstrap only
        assert_eq!(m.target(1, &q, &env, gamma, None, 10), gamma * 0.5);
        // the pairs a planning step chooses from: state 0's four, then state 1's four,
        // in the order first modelled
        assert_eq!(m.observed, vec![0, 1, 2, 3, 4, 5, 6, 7]);
    }

    #[test]
    fn untried_actions_lead_back_with_reward_zero() {
        let mut m = LearnedModel::new(3, 2);
        m.record(2, 2, -1.0, false, 4); // state 1, action 0
        m.visit_state(1, 2, 2);
        assert_eq!(m.observed, vec![2, 3]);
        assert_eq!((m.next[3], m.reward[3], m.last_tried[3]), (1, 0.0, 0));
        assert_eq!((m.next[2], m.reward[2], m.last_tried[2]), (2, -1.0, 4));
        m.visit_state(1, 2, 2);
        assert_eq!(m.observed.len(), 2);
    }
}
