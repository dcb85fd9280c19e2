//! Evaluation of a greedy policy (uniform over each state's greedy actions) from the start
//! state, for Q-value iteration's outputs:
//!
//! * [`exact`], from the model: the expected (undiscounted) return `R` and episode length
//!   `L`, solving `x = b + P_pi x` on the non-terminal states reachable from the start
//!   (dense Gaussian elimination with partial pivoting up to 1500 such states, Gauss-Seidel
//!   iteration to a relative change below 1e-13 beyond); `R / L` is the average reward per
//!   step. `None` when some reachable state cannot reach a terminal state under the policy.
//! * [`rollouts`], greedy episodes in the environment (each cut after a length cap): the
//!   ratio estimator `sum R_i / sum L_i` with a 95% delta-method confidence interval,
//!   `mean +- 1.96 * sqrt(s^2 / n) / mean(L)`, where `s^2` is the sample variance of
//!   `R_i - mean * L_i` over the `n` episodes (zero width when `n = 1` or the environment
//!   is deterministic). Random numbers: one `below(|greedy(s)|)` per step for the action
//!   (also when there is one greedy action), then the environment's own.
//! * [`learned`], a learner's final Q-table made greedy (uniform over the actions of
//!   exactly maximal value, as the learners break ties) and evaluated by [`exact`] from
//!   each start state, weighted by the start distribution.

use crate::run::env::{Environment, Model};
use crate::run::outcome::RolloutEstimate;
use crate::run::rng::RunRng;

/// Expected undiscounted return and episode length from `start` under the policy that is
/// uniform over `greedy[s]`; `None` when a terminal state is not reached with probability 1.
pub fn exact(model: &Model, greedy: &[Vec<usize>], start: usize) -> Option<(f64, f64)> {
    let ns = model.n_states();
    if model.is_terminal(start) {
        return Some((0.0, 0.0));
    }
    let succ = |s: usize| {
        greedy[s]
            .iter()
            .flat_map(move |&a| model.outcomes(s, a).iter().filter(|t| t.prob > 0.0))
    };
    // the non-terminal states reachable from the start, numbered 0..m
    let mut index = vec![usize::MAX; ns];
    let mut states = vec![start];
    index[start] = 0;
    let mut i = 0;
    while i < states.len() {
        for t in succ(states[i]) {
            if !model.is_terminal(t.next) && index[t.next] == usize::MAX {
                index[t.next] = states.len();
                states.push(t.next);
            }
        }
        i += 1;
    }
    let m = states.len();
    // every one of them must reach a terminal state: backward search from the exits
    let mut exits = vec![false; m];
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); m];
    for (j, &s) in states.iter().enumerate() {
        for t in succ(s) {
            if model.is_terminal(t.next) {
                exits[j] = true;
            } else {
                preds[index[t.next]].push(j);
            }
        }
    }
    let mut stack: Vec<usize> = (0..m).filter(|&j| exits[j]).collect();
    let mut reaches = exits.clone();
    while let Some(j) = stack.pop() {
        for &k in &preds[j] {
            if !reaches[k] {
                reaches[k] = true;
                stack.push(k);
            }
        }
    }
    if reaches.iter().any(|r| !r) {
        return None;
    }
    // x = b + P x  for  x = (return, length), b = (expected reward, 1)
    let mut p_rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m];
    let mut b = vec![(0.0, 1.0); m];
    for (j, &s) in states.iter().enumerate() {
        let w = 1.0 / greedy[s].len() as f64;
        for t in succ(s) {
            b[j].0 += w * t.prob * t.reward;
            if !model.is_terminal(t.next) {
                p_rows[j].push((index[t.next], w * t.prob));
            }
        }
    }
    let x = if m <= 1500 {
        gauss(&p_rows, &b)
    } else {
        iterate(&p_rows, &b)
    };
    Some(x[0])
}

/// The most states of an environment whose learners' final tables are evaluated (once
/// per repetition; a dense solve of at most this many states takes a few milliseconds).
pub const MAX_LEARNED_STATES: usize = 1000;

/// The greedy actions of every state of `q` (`q[s * n_actions + a]`): all actions of
/// exactly maximal value among the state's own; `None` if a value is not finite or the
/// table does not fit the model.
pub fn greedy_sets(model: &Model, q: &[f64]) -> Option<Vec<Vec<usize>>> {
    let na = model.n_actions();
    if q.len() != model.n_states() * na || q.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Some(
        (0..model.n_states())
            .map(|s| {
                let row = &q[s * na..s * na + model.actions(s).max(1)];
                let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (0..row.len()).filter(|&a| row[a] == m).collect()
            })
            .collect(),
    )
}

/// The expected return and episode length of the greedy policy of `q` from the start
/// distribution `starts`; `None` when the table does not fit or a terminal state is not
/// reached with probability 1 from some start.
pub fn learned(model: &Model, q: &[f64], starts: &[(usize, f64)]) -> Option<(f64, f64)> {
    let greedy = greedy_sets(model, q)?;
    exact_over(model, &greedy, starts)
}

/// As [`exact`], from the start distribution `starts` (the expectation over it).
pub fn exact_over(
    model: &Model,
    greedy: &[Vec<usize>],
    starts: &[(usize, f64)],
) -> Option<(f64, f64)> {
    let (mut r, mut l) = (0.0, 0.0);
    for &(s, p) in starts {
        if p > 0.0 {
            let (rs, ls) = exact(model, greedy, s)?;
            r += p * rs;
            l += p * ls;
        }
    }
    Some((r, l))
}

/// Solve `(I - P) x = b` (two right-hand sides) by Gaussian elimination, partial pivoting.
fn gauss(p_rows: &[Vec<(usize, f64)>], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let m = b.len();
    let w = m + 2;
    let mut a = vec![0.0; m * w];
    for j in 0..m {
        a[j * w + j] += 1.0;
        for &(k, p) in &p_rows[j] {
            a[j * w + k] -= p;
        }
        a[j * w + m] = b[j].0;
        a[j * w + m + 1] = b[j].1;
    }
    for c in 0..m {
        let piv = (c..m)
            .max_by(|&i, &j| a[i * w + c].abs().total_cmp(&a[j * w + c].abs()))
            .unwrap();
        if piv != c {
            for k in 0..w {
                a.swap(c * w + k, piv * w + k);
            }
        }
        let d = a[c * w + c];
        for r in c + 1..m {
            let f = a[r * w + c] / d;
            if f != 0.0 {
                for k in c..w {
                    a[r * w + k] -= f * a[c * w + k];
                }
            }
        }
    }
    let mut x = vec![(0.0, 0.0); m];
    for r in (0..m).rev() {
        let (mut s0, mut s1) = (a[r * w + m], a[r * w + m + 1]);
        for k in r + 1..m {
            s0 -= a[r * w + k] * x[k].0;
            s1 -= a[r * w + k] * x[k].1;
        }
        x[r] = (s0 / a[r * w + r], s1 / a[r * w + r]);
    }
    x
}

/// Gauss-Seidel iteration of `x = b + P x` until the largest relative change is below 1e-13.
fn iterate(p_rows: &[Vec<(usize, f64)>], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut x = b.to_vec();
    for _ in 0..10_000_000 {
        let mut change: f64 = 0.0;
        for j in 0..b.len() {
            let (mut r, mut l) = b[j];
            for &(k, p) in &p_rows[j] {
                r += p * x[k].0;
                l += p * x[k].1;
            }
            change = change
                .max((r - x[j].0).abs() / (1.0 + r.abs()))
                .max((l - x[j].1).abs() / (1.0 + l));
            x[j] = (r, l);
        }
        if change < 1e-13 {
            break;
        }
    }
    x
}

/// Greedy episodes in the environment: the ratio estimate of the average reward per step.
/// Each episode starts in `start`, or, when it is `None`, where a reset puts it.
pub fn rollouts<E: Environment>(
    env: &E,
    greedy: &[Vec<usize>],
    start: Option<usize>,
    episodes: u64,
    max_length: u64,
    rng: &mut RunRng,
) -> RolloutEstimate {
    let mut eps: Vec<(f64, f64)> = Vec::with_capacity(episodes.min(1 << 16) as usize);
    for _ in 0..episodes {
        let s0 = start.unwrap_or_else(|| env.reset(rng));
        let (mut s, mut ret, mut len) = (s0, 0.0, 0u64);
        while len < max_length && !env.is_terminal(s) {
            let g = &greedy[s];
            let st = env.step(s, g[rng.below(g.len())], rng);
            ret += st.reward;
            len += 1;
            s = st.next;
        }
        eps.push((ret, len as f64));
    }
    let n = eps.len() as f64;
    let (tot_r, tot_l) = eps.iter().fold((0.0, 0.0), |a, e| (a.0 + e.0, a.1 + e.1));
    let mean = tot_r / tot_l;
    let var = if eps.len() > 1 {
        eps.iter().map(|(r, l)| (r - mean * l).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let half = 1.96 * (var / n).sqrt() / (tot_l / n);
    RolloutEstimate {
        episodes: eps.len() as u64,
        steps: tot_l as u64,
        mean,
        ci_low: mean - half,
        ci_high: mean + half,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Transition;

    /// States 0 and 1 step right to the terminal state 2 (action 0) or stay (action 1),
    /// every step rewarded -1.
    fn chain() -> Model {
        Model::from_fn(3, 2, vec![false, false, true], |s, a, out| {
            out.push(Transition {
                next: if a == 0 { s + 1 } else { s },
                prob: 1.0,
                reward: -1.0,
            })
        })
    }

    #[test]
    fn a_learned_table_is_evaluated_by_hand_solved_values() {
        let m = chain();
        // right preferred everywhere: two steps of -1
        let q = [0.0, -1.0, 0.0, -1.0, 0.0, 0.0];
        assert_eq!(learned(&m, &q, &[(0, 1.0)]), Some((-2.0, 2.0)));
        // a tie in state 1: L1 = 1 + L1 / 2, so L1 = 2 and L0 = 3
        let tie = [0.0, -1.0, 5.0, 5.0, 0.0, 0.0];
        assert_eq!(greedy_sets(&m, &tie).unwrap()[1], vec![0, 1]);
        let (r, l) = learned(&m, &tie, &[(0, 1.0)]).unwrap();
        assert!(
            (r + 3.0).abs() < 1e-12 && (l - 3.0).abs() < 1e-12,
            "{r} {l}"
        );
        // a start distribution weights the starts: (2 + 1) / 2 steps
        assert_eq!(learned(&m, &q, &[(0, 0.5), (1, 0.5)]), Some((-1.5, 1.5)));
        // staying forever never terminates
        let stay = [-1.0, 0.0, -1.0, 0.0, 0.0, 0.0];
        assert_eq!(learned(&m, &stay, &[(0, 1.0)]), None);
        // tables that do not fit, or hold a non-finite value, are not evaluated
        assert_eq!(learned(&m, &q[..4], &[(0, 1.0)]), None);
        let nan = [f64::NAN, -1.0, 0.0, -1.0, 0.0, 0.0];
        assert_eq!(learned(&m, &nan, &[(0, 1.0)]), None);
    }
}
