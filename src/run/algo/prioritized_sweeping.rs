//! Prioritized sweeping for a deterministic environment, Sutton & Barto (2018) §8.4 (the
//! box "Prioritized sweeping for a deterministic environment"). After every real step
//! `S, A -> R, S'`:
//!
//! `Model(S,A) <- R, S'`; `P <- |R + gamma * max_a Q(S',a) - Q(S,A)|`; if `P > theta`,
//! insert `S, A` into the queue with priority `P`; then up to `planning_steps` times, while
//! the queue is not empty: pop the first pair `S, A`, update
//! `Q(S,A) <- Q(S,A) + alpha * ( R + gamma * max_a Q(S',a) - Q(S,A) )` on its model, and
//! for every pair `S-, A-` the model predicts to lead to `S`, insert it with priority
//! `|R- + gamma * max_a Q(S,a) - Q(S-,A-)|` when that exceeds `theta` (targets into a
//! terminal state are `R` alone).
//!
//! Choices the book leaves open, fixed here: a pair already queued keeps the larger of its
//! two priorities; among equal priorities the lower pair index `s * n_actions + a` comes
//! first; the predecessors of a state are visited most recently linked first (a pair is
//! linked to its modelled next state when first tried, and relinked when its outcome
//! changes). The model keeps the last outcome of each pair, as Dyna-Q's. The real step
//! itself does not update Q: every update is a planning update, counted as such.
//! Random numbers: only the policy's and the environment's (the queue is deterministic).
//! The queue (an indexed binary heap), the priorities and the predecessor lists are
//! allocated once per repetition.

use crate::run::algo::planning::{LearnedModel, OptimalTracker, max_q, tolerance_problems};
use crate::run::algo::step_size::{LearningRate, StepSize};
use crate::run::algo::{Budget, row_of};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, PlanningRecord, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of prioritized_sweeping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PrioritizedSweepingParams {
    /// Step size alpha: a number in (0, 1], `sample_average`, or a schedule
    /// `{ initial, power }` (every update is a planning update).
    #[serde(default)]
    pub learning_rate: LearningRate,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// The most queue pops (updates) after every real step (the book's `n`).
    #[serde(default)]
    pub planning_steps: u32,
    /// Priority threshold theta: a pair is queued when its priority exceeds it (at least 0).
    #[serde(default = "default_theta")]
    pub theta: f64,
    /// The greedy path counts as optimal when at most this factor times the shortest
    /// path's length (at least 1), for the updates-until-optimal metric.
    #[serde(default = "crate::run::algo::dyna_q::default_tolerance")]
    pub optimal_tolerance: f64,
}

fn default_theta() -> f64 {
    1e-4
}

impl PrioritizedSweepingParams {
    /// Semantic problems: `(path relative to the spec, message)`.
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        self.learning_rate.problems(out);
        if !(0.0..=1.0).contains(&self.gamma) {
            out.push((
                "gamma".into(),
                format!("must be in [0, 1], found {}", self.gamma),
            ));
        }
        if !(self.theta.is_finite() && self.theta >= 0.0) {
            out.push((
                "theta".into(),
                format!(
                    "must be a finite number of at least 0, found {}",
                    self.theta
                ),
            ));
        }
        tolerance_problems(self.optimal_tolerance, out);
    }
}

const NONE: u32 = u32::MAX;

/// A max-priority queue of pairs: an indexed binary heap (higher priority first, then the
/// lower pair index), each pair at most once.
pub(crate) struct PairQueue {
    heap: Vec<u32>,
    pos: Vec<u32>,
    prio: Vec<f64>,
}

impl PairQueue {
    pub fn new(pairs: usize) -> Self {
        PairQueue {
            heap: Vec::with_capacity(pairs),
            pos: vec![NONE; pairs],
            prio: vec![0.0; pairs],
        }
    }

    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Whether the pair at heap slot `i` comes before the one at `j`.
    #[inline(always)]
    fn before(&self, i: usize, j: usize) -> bool {
        let (a, b) = (self.heap[i], self.heap[j]);
        let (pa, pb) = (self.prio[a as usize], self.prio[b as usize]);
        pa > pb || (pa == pb && a < b)
    }

    #[inline(always)]
    fn swap(&mut self, i: usize, j: usize) {
        self.heap.swap(i, j);
        self.pos[self.heap[i] as usize] = i as u32;
        self.pos[self.heap[j] as usize] = j as u32;
    }

    fn up(&mut self, mut i: usize) {
        while i > 0 {
            let parent = (i - 1) / 2;
            if !self.before(i, parent) {
                break;
            }
            self.swap(i, parent);
            i = parent;
        }
    }

    fn down(&mut self, mut i: usize) {
        loop {
            let (l, r) = (2 * i + 1, 2 * i + 2);
            let mut first = i;
            if l < self.heap.len() && self.before(l, first) {
                first = l;
            }
            if r < self.heap.len() && self.before(r, first) {
                first = r;
            }
            if first == i {
                return;
            }
            self.swap(i, first);
            i = first;
        }
    }

    /// Queue pair `i` with priority `p` (a queued pair keeps the larger priority).
    pub fn insert(&mut self, i: usize, p: f64) {
        match self.pos[i] {
            NONE => {
                self.prio[i] = p;
                self.pos[i] = self.heap.len() as u32;
                self.heap.push(i as u32);
                self.up(self.heap.len() - 1);
            }
            at if p > self.prio[i] => {
                self.prio[i] = p;
                self.up(at as usize);
            }
            _ => {}
        }
    }

    /// The first pair, removed.
    pub fn pop(&mut self) -> Option<usize> {
        let first = *self.heap.first()? as usize;
        let last = self.heap.len() - 1;
        self.swap(0, last);
        self.heap.pop();
        self.pos[first] = NONE;
        if !self.heap.is_empty() {
            self.down(0);
        }
        Some(first)
    }
}

/// The predecessors of every state: intrusive singly linked lists of pairs.
struct Predecessors {
    head: Vec<u32>,
    next: Vec<u32>,
    /// The state whose list holds the pair (`NONE`: none).
    linked_to: Vec<u32>,
}

impl Predecessors {
    fn new(states: usize, pairs: usize) -> Self {
        Predecessors {
            head: vec![NONE; states],
            next: vec![NONE; pairs],
            linked_to: vec![NONE; pairs],
        }
    }

    /// Link pair `i` into the list of `to` (moving it from another list if needed).
    fn link(&mut self, i: usize, to: usize) {
        let old = self.linked_to[i];
        if old == to as u32 {
            return;
        }
        if old != NONE {
            let (me, after) = (i as u32, self.next[i]);
            if self.head[old as usize] == me {
                self.head[old as usize] = after;
            } else {
                let mut k = self.head[old as usize] as usize;
                while self.next[k] != me {
                    k = self.next[k] as usize;
                }
                self.next[k] = after;
            }
        }
        self.next[i] = self.head[to];
        self.head[to] = i as u32;
        self.linked_to[i] = to as u32;
    }
}

/// One repetition of prioritized sweeping.
pub fn run<E: Environment, P: Policy>(
    p: &PrioritizedSweepingParams,
    env: &E,
    mut policy: P,
    budget: &Budget,
    mut rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (gamma, na, theta) = (p.gamma, env.n_actions(), p.theta);
    let pairs = env.n_states() * na;
    let mut q = vec![0.0; pairs];
    let mut step = StepSize::new(&p.learning_rate, pairs);
    let mut model = LearnedModel::new(env.n_states(), na);
    let mut preds = Predecessors::new(env.n_states(), pairs);
    let mut queue = PairQueue::new(pairs);
    let mut tracker = OptimalTracker::new(env, p.optimal_tolerance);
    let mut planned = 0u64;
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    while !budget.spent(rec.timesteps(), episodes) {
        let t = rec.timesteps();
        let a = policy.select(s, row_of(&q, env, s, na), rng);
        let st = env.step_at(s, a, t, rng);
        rec.step(s, a, st.reward);
        let i = s * na + a;
        model.record(i, st.next, st.reward, st.terminal, t + 1);
        preds.link(i, st.next);
        let pri = (model.target(i, &q, env, gamma, None, 0) - q[i]).abs();
        if pri > theta {
            queue.insert(i, pri);
        }
        for _ in 0..p.planning_steps {
            let Some(j) = queue.pop() else { break };
            let target = model.target(j, &q, env, gamma, None, 0);
            q[j] += step.next(j) * (target - q[j]);
            tracker.touched(j / na);
            planned += 1;
            let to = j / na;
            let v_to = max_q(&q, env, to, na);
            let mut k = preds.head[to];
            while k != NONE {
                let ku = k as usize;
                let r = if model.terminal[ku] {
                    model.reward[ku]
                } else {
                    model.reward[ku] + gamma * v_to
                };
                let pri = (r - q[ku]).abs();
                if pri > theta {
                    queue.insert(ku, pri);
                }
                k = preds.next[ku];
            }
        }
        if tracker.pending() {
            tracker.check(&q, planned);
        }
        len += 1;
        if st.terminal || len >= max_len {
            rec.end_episode(st.terminal);
            (episodes, len) = (episodes + 1, 0);
            s = env.reset(rng);
        } else {
            s = st.next;
        }
    }
    rec.set_planning(PlanningRecord {
        updates: planned,
        updates_to_optimal: tracker.reached,
    });
    rec.finish(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_queue_pops_by_priority_then_pair_index_and_keeps_the_larger_priority() {
        let mut q = PairQueue::new(8);
        q.insert(5, 0.5);
        q.insert(2, 0.25);
        q.insert(7, 0.5);
        q.insert(1, 0.125);
        q.insert(3, 0.5);
        q.insert(1, 0.75); // raised: first now
        q.insert(5, 0.1); // lower: keeps 0.5
        let order: Vec<usize> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(order, vec![1, 3, 5, 7, 2]);
        assert!(q.is_empty());
        // a popped pair can be queued again
        q.insert(3, 0.2);
        assert_eq!(q.pop(), Some(3));
    }

    #[test]
    fn predecessors_move_when_an_outcome_changes() {
        let mut p = Predecessors::new(3, 6);
        p.link(0, 2);
        p.link(4, 2);
        p.link(1, 2);
        let list = |p: &Predecessors, s: usize| {
            let mut out = Vec::new();
            let mut k = p.head[s];
            while k != NONE {
                out.push(k);
                k = p.next[k as usize];
            }
            out
        };
        assert_eq!(list(&p, 2), vec![1, 4, 0]);
        p.link(4, 1);
        assert_eq!((list(&p, 2), list(&p, 1)), (vec![1, 0], vec![4]));
        p.link(4, 1);
        assert_eq!(list(&p, 1), vec![4]);
    }
}
