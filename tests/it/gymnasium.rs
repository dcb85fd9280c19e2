//! Conformance of rlsuite's Gymnasium toy-text environments with Gymnasium itself, from
//! the fixtures `tests/fixtures/gymnasium.json` (made by `make_gymnasium_fixtures.py`
//! with the Gymnasium version recorded in them):
//!
//! * the exact model equals `env.unwrapped.P` at every non-terminal state and action
//!   (probabilities summed over duplicate outcomes in Gymnasium's order, zero-probability
//!   outcomes dropped, exact floats); a transition Gymnasium marks `terminated` is exactly
//!   one into a state rlsuite calls terminal; the start distributions are equal;
//! * Gymnasium's recorded episodes: every transition is in the model's support, truncation
//!   at rlsuite's default episode cap, and the outcome counts per `(s, a)` agree with the
//!   model (a pooled chi-square test); rlsuite's sampler replaying the same action
//!   sequences gives counts that agree with P (the same test);
//! * value iteration on FrozenLake 4x4 slippery (gamma 0.99) gives numpy's optimal
//!   values and greedy policy.
//!
//! The chi-square test pools every `(s, a)` observed at least 20 times with at least two
//! outcomes, `X = sum (O - E)^2 / E` on `df = sum (k - 1)` degrees of freedom, and rejects
//! at level 1e-4 (the Wilson-Hilferty quantile, z = 3.719).

use rlsuite::run::algo::value_iteration::{self, ValueIterationParams};
use rlsuite::run::env::{EnvSpec, Model};
use rlsuite::run::rng::RunRng;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::sync::OnceLock;

fn fixtures() -> &'static Value {
    static F: OnceLock<Value> = OnceLock::new();
    F.get_or_init(|| {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/gymnasium.json"),
        )
        .expect("tests/fixtures/gymnasium.json");
        serde_json::from_str(&text).expect("fixture JSON")
    })
}

fn variants() -> &'static [Value] {
    fixtures()["variants"].as_array().unwrap()
}

fn variant(name: &str) -> &'static Value {
    variants().iter().find(|v| v["name"] == name).unwrap()
}

/// rlsuite's environment for a fixture variant: the Gymnasium id picks the kind, the
/// keyword arguments are the parameters (the same names).
fn spec(v: &Value) -> EnvSpec {
    let mut p = v["kwargs"].as_object().unwrap().clone();
    let kind = match v["id"].as_str().unwrap() {
        "FrozenLake-v1" | "FrozenLake8x8-v1" => "frozen_lake",
        "CliffWalking-v1" => "cliff_walking",
        "CliffWalkingSlippery-v1" => {
            p.insert("is_slippery".into(), json!(true));
            "cliff_walking"
        }
        "Taxi-v4" => "taxi",
        id => panic!("no rlsuite environment for {id}"),
    };
    p.insert("kind".into(), json!(kind));
    let spec: EnvSpec = serde_json::from_value(Value::Object(p)).unwrap();
    assert!(spec.problems().is_empty(), "{:?}", spec.problems());
    spec
}

/// `(probability, next, reward, terminated)` of `P[s][a]`.
fn p_row(v: &Value, s: usize, a: usize) -> Vec<(f64, usize, f64, bool)> {
    v["P"][s][a]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t[0].as_f64().unwrap(),
                t[1].as_u64().unwrap() as usize,
                t[2].as_f64().unwrap(),
                t[3].as_bool().unwrap(),
            )
        })
        .collect()
}

/// P's outcomes merged as the model merges them: `(next, probability, reward)` by first
/// appearance of `(next, reward)`, probabilities added in Gymnasium's order, zeros dropped.
fn merged(row: &[(f64, usize, f64, bool)]) -> Vec<(usize, f64, f64)> {
    let mut out: Vec<(usize, f64, f64)> = Vec::new();
    for &(p, n, r, _) in row {
        if p == 0.0 {
            continue;
        }
        match out
            .iter_mut()
            .find(|m| m.0 == n && m.2.to_bits() == r.to_bits())
        {
            Some(m) => m.1 += p,
            None => out.push((n, p, r)),
        }
    }
    out
}

#[test]
fn fixtures_record_their_versions() {
    let f = fixtures();
    assert_eq!(f["gymnasium"], "1.4.0");
    assert!(
        f["command"]
            .as_str()
            .unwrap()
            .contains("make_gymnasium_fixtures.py")
    );
    assert_eq!(variants().len(), 8);
}

#[test]
fn exact_models_equal_gymnasium_p_and_starts() {
    for v in variants() {
        let name = v["name"].as_str().unwrap();
        let spec = spec(v);
        let (model, starts) = spec.model_and_starts();
        let (ns, na) = (
            v["n_states"].as_u64().unwrap() as usize,
            v["n_actions"].as_u64().unwrap() as usize,
        );
        assert_eq!((model.n_states(), model.n_actions()), (ns, na), "{name}");
        let mut compared = 0;
        for s in 0..ns {
            for a in 0..na {
                let row = p_row(v, s, a);
                for &(p, n, _, term) in &row {
                    if p > 0.0 && !model.is_terminal(s) {
                        assert_eq!(
                            term,
                            model.is_terminal(n),
                            "{name}: P[{s}][{a}] -> {n} terminated={term}"
                        );
                    }
                }
                if model.is_terminal(s) {
                    continue;
                }
                let want = merged(&row);
                let got: Vec<(usize, f64, f64)> = model
                    .outcomes(s, a)
                    .iter()
                    .map(|t| (t.next, t.prob, t.reward))
                    .collect();
                let bits = |v: &[(usize, f64, f64)]| {
                    v.iter()
                        .map(|&(n, p, r)| (n, p.to_bits(), r.to_bits()))
                        .collect::<Vec<_>>()
                };
                assert_eq!(
                    bits(&got),
                    bits(&want),
                    "{name}: P[{s}][{a}]: {got:?} vs {want:?}"
                );
                compared += 1;
            }
        }
        assert!(compared >= ns * na / 2, "{name}: compared {compared}");
        let want: Vec<(usize, u64)> = v["start"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| {
                (
                    e[0].as_u64().unwrap() as usize,
                    e[1].as_f64().unwrap().to_bits(),
                )
            })
            .collect();
        let got: Vec<(usize, u64)> = starts.iter().map(|&(s, p)| (s, p.to_bits())).collect();
        assert_eq!(got, want, "{name}: start distribution");
        assert_eq!(
            spec.default_max_episode_length(),
            v["max_episode_steps"].as_u64(),
            "{name}: the default episode cap is Gymnasium's time limit"
        );
    }
}

/// Outcome counts per `(s, a)`: `(next, reward bits) -> count`.
type Counts = BTreeMap<(usize, usize), BTreeMap<(usize, u64), u64>>;

/// The pooled chi-square statistic and degrees of freedom of `counts` against the
/// probabilities `expect(s, a) -> [(next, reward, probability)]`.
fn chi_square(
    counts: &Counts,
    expect: impl Fn(usize, usize) -> Vec<(usize, f64, f64)>,
) -> (f64, f64) {
    let (mut x, mut df) = (0.0, 0.0);
    for (&(s, a), outs) in counts {
        let n: u64 = outs.values().sum();
        let e = expect(s, a);
        for &(next, r) in outs.keys() {
            assert!(
                e.iter().any(|&(m, rr, _)| m == next && rr.to_bits() == r),
                "({s}, {a}) -> {next} with reward {} has probability 0",
                f64::from_bits(r)
            );
        }
        if n < 20 || e.len() < 2 {
            continue;
        }
        for &(next, r, p) in &e {
            let o = outs.get(&(next, r.to_bits())).copied().unwrap_or(0) as f64;
            let ex = p * n as f64;
            x += (o - ex) * (o - ex) / ex;
        }
        df += (e.len() - 1) as f64;
    }
    (x, df)
}

/// The upper 1e-4 quantile of chi-square with `df` degrees of freedom (Wilson-Hilferty).
fn critical(df: f64) -> f64 {
    let z = 3.719;
    let h = 2.0 / (9.0 * df);
    df * (1.0 - h + z * h.sqrt()).powi(3)
}

fn model_row(m: &Model, s: usize, a: usize) -> Vec<(usize, f64, f64)> {
    m.outcomes(s, a)
        .iter()
        .map(|t| (t.next, t.reward, t.prob))
        .collect()
}

fn p_expect(v: &Value, s: usize, a: usize) -> Vec<(usize, f64, f64)> {
    merged(&p_row(v, s, a))
        .into_iter()
        .map(|(n, p, r)| (n, r, p))
        .collect()
}

#[test]
fn gymnasium_episodes_agree_with_the_model() {
    let mut tested = 0;
    for v in variants() {
        let name = v["name"].as_str().unwrap();
        let spec = spec(v);
        let (model, _) = spec.model_and_starts();
        let cap = v["max_episode_steps"].as_u64();
        let seqs = v["sequences"].as_array().unwrap();
        let mut counts = Counts::new();
        for e in v["episodes"].as_array().unwrap() {
            let seq = seqs[e[0].as_u64().unwrap() as usize].as_array().unwrap();
            let obs: Vec<usize> = e[2]
                .as_array()
                .unwrap()
                .iter()
                .map(|o| o.as_u64().unwrap() as usize)
                .collect();
            let rewards: Vec<f64> = e[3]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r.as_f64().unwrap())
                .collect();
            let (terminated, truncated) = (e[4].as_bool().unwrap(), e[5].as_bool().unwrap());
            for t in 0..rewards.len() {
                let (s, a) = (obs[t], seq[t].as_u64().unwrap() as usize);
                *counts
                    .entry((s, a))
                    .or_default()
                    .entry((obs[t + 1], rewards[t].to_bits()))
                    .or_default() += 1;
                assert_eq!(
                    model.is_terminal(obs[t + 1]),
                    terminated && t + 1 == rewards.len(),
                    "{name}"
                );
            }
            assert_eq!(
                truncated,
                !terminated && Some(rewards.len() as u64) == cap,
                "{name}: truncation"
            );
        }
        let (x, df) = chi_square(&counts, |s, a| model_row(&model, s, a));
        if df > 0.0 {
            assert!(
                x < critical(df),
                "{name}: chi-square {x} on {df} df, critical {}",
                critical(df)
            );
            tested += 1;
        }
    }
    assert!(tested >= 4, "the stochastic variants were tested");
}

/// rlsuite's sampler replays each recorded action sequence from its own reset, ten times
/// per recorded episode, within the default episode cap; the counts agree with P.
#[test]
fn rlsuite_sampling_agrees_with_gymnasium_p() {
    struct Replay<'a>(&'a Value);
    impl rlsuite::run::env::EnvVisitor for Replay<'_> {
        type Output = (Counts, BTreeMap<usize, u64>, u64);
        fn visit<E: rlsuite::run::env::Environment>(self, env: &E) -> Self::Output {
            let v = self.0;
            let seqs = v["sequences"].as_array().unwrap();
            let cap = v["max_episode_steps"].as_u64().unwrap_or(u64::MAX);
            let (mut counts, mut starts, mut n) = (Counts::new(), BTreeMap::new(), 0);
            for (k, e) in v["episodes"].as_array().unwrap().iter().enumerate() {
                let seq = seqs[e[0].as_u64().unwrap() as usize].as_array().unwrap();
                for r in 0..10u64 {
                    let mut rng = RunRng::seed_from_u64(k as u64 * 10 + r);
                    let mut s = env.reset(&mut rng);
                    *starts.entry(s).or_default() += 1;
                    n += 1;
                    for (t, a) in seq.iter().enumerate() {
                        if t as u64 >= cap {
                            break;
                        }
                        let a = a.as_u64().unwrap() as usize;
                        let st = env.step(s, a, &mut rng);
                        *counts
                            .entry((s, a))
                            .or_default()
                            .entry((st.next, st.reward.to_bits()))
                            .or_default() += 1;
                        if st.terminal {
                            break;
                        }
                        s = st.next;
                    }
                }
            }
            (counts, starts, n)
        }
    }
    for v in variants() {
        let name = v["name"].as_str().unwrap();
        let (counts, starts, n) = spec(v).visit(Replay(v));
        let (x, df) = chi_square(&counts, |s, a| p_expect(v, s, a));
        assert!(
            x < critical(df.max(1.0)),
            "{name}: chi-square {x} on {df} df"
        );
        // The start states: chi-square against Gymnasium's start distribution.
        let start: Vec<(usize, f64)> = v["start"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| (e[0].as_u64().unwrap() as usize, e[1].as_f64().unwrap()))
            .collect();
        assert!(
            starts.keys().all(|s| start.iter().any(|&(t, _)| t == *s)),
            "{name}"
        );
        if start.len() > 1 {
            let x: f64 = start
                .iter()
                .map(|&(s, p)| {
                    let o = starts.get(&s).copied().unwrap_or(0) as f64;
                    let e = p * n as f64;
                    (o - e) * (o - e) / e
                })
                .sum();
            let df = (start.len() - 1) as f64;
            assert!(x < critical(df), "{name}: starts chi-square {x} on {df} df");
        }
    }
}

#[test]
fn value_iteration_on_frozen_lake_matches_numpy() {
    let vi = &fixtures()["value_iteration"];
    let spec = spec(variant(vi["variant"].as_str().unwrap()));
    let p = ValueIterationParams {
        gamma: vi["gamma"].as_f64().unwrap(),
        threshold: 1e-13,
        max_sweeps: 100_000,
        ..ValueIterationParams::default()
    };
    let (model, _) = spec.model_and_starts();
    let sol = value_iteration::solve(&model, &p, u32::MAX, |_, _| {});
    assert!(sol.converged);
    let want_q = vi["Q"].as_array().unwrap();
    let want_pi = vi["policy"].as_array().unwrap();
    for s in 0..16 {
        let row = &sol.q[s * 4..s * 4 + 4];
        if model.is_terminal(s) {
            continue;
        }
        for a in 0..4 {
            let w = want_q[s][a].as_f64().unwrap();
            assert!(
                (row[a] - w).abs() < 1e-9,
                "Q({s}, {a}) = {} vs numpy {w}",
                row[a]
            );
        }
        let best = (0..4).fold(0, |b, a| if row[a] > row[b] + 1e-9 { a } else { b });
        assert_eq!(
            best as u64,
            want_pi[s].as_u64().unwrap(),
            "greedy action of {s}"
        );
    }
    let v0 = sol.q[0..4].iter().cloned().fold(f64::MIN, f64::max);
    let want = vi["start_value"].as_f64().unwrap();
    assert!((v0 - want).abs() < 1e-9, "{v0} vs {want}");
    // The value tutorials quote for this problem.
    assert!((v0 - 0.542).abs() < 0.001, "{v0}");
}

// Blackjack: no P in Gymnasium; its seeded episodes under fixed policies against the exact
// model, and the optimal policy against Sutton & Barto's Figure 5.2.

use rlsuite::run::env::blackjack::{self, Blackjack, BlackjackParams};

/// The distribution of the return `[-1, 0, 1, 1.5]` from `s` under `policy` (acyclic:
/// every HIT raises the sum or ends the game).
fn returns(
    m: &Model,
    s: usize,
    policy: &dyn Fn(usize) -> usize,
    memo: &mut BTreeMap<usize, [f64; 4]>,
) -> [f64; 4] {
    if let Some(d) = memo.get(&s) {
        return *d;
    }
    let mut out = [0.0; 4];
    for t in m.outcomes(s, policy(s)) {
        if m.is_terminal(t.next) {
            let k = [-1.0, 0.0, 1.0, 1.5]
                .iter()
                .position(|&r| r == t.reward)
                .unwrap();
            out[k] += t.prob;
        } else {
            let d = returns(m, t.next, policy, memo);
            for k in 0..4 {
                out[k] += t.prob * d[k];
            }
        }
    }
    memo.insert(s, out);
    out
}

#[test]
fn blackjack_model_agrees_with_gymnasium_episodes() {
    for case in fixtures()["blackjack"].as_array().unwrap() {
        let params: BlackjackParams = serde_json::from_value(case["kwargs"].clone()).unwrap();
        let env = Blackjack::new(&params);
        let m = rlsuite::run::env::Environment::model(&env);
        let starts = rlsuite::run::env::Environment::starts(&env);
        let stick_at = match case["policy"].as_str().unwrap() {
            "stick_20" => 20,
            "stick_17" => 17,
            p => panic!("{p}"),
        };
        let policy = move |s: usize| usize::from(blackjack::observation(s).0 < stick_at);
        let n = case["episodes"].as_u64().unwrap() as f64;
        // Expected count of each (start state, return) cell.
        let mut memo = BTreeMap::new();
        let mut expected: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for &(s, p) in &starts {
            let d = returns(&m, s, &policy, &mut memo);
            for (k, q) in d.iter().enumerate() {
                if *q > 0.0 {
                    expected.insert((s, k), n * p * q);
                }
            }
        }
        let mut observed: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for c in case["counts"].as_array().unwrap() {
            let (pl, d, a) = (
                c[0].as_u64().unwrap() as usize,
                c[1].as_u64().unwrap() as usize,
                c[2].as_u64().unwrap() as usize,
            );
            let s = if pl == 21 {
                blackjack::NATURAL + d - 1
            } else {
                blackjack::state(pl, d, a)
            };
            let k = [-1.0, 0.0, 1.0, 1.5]
                .iter()
                .position(|&r| r == c[3].as_f64().unwrap())
                .unwrap();
            assert!(
                expected.contains_key(&(s, k)),
                "{case:?}: ({pl}, {d}, {a}) -> return {k} has probability 0"
            );
            *observed.entry((s, k)).or_default() += c[4].as_f64().unwrap();
        }
        // Cells expected at least 5 times on their own, the rest pooled into one.
        let (mut x, mut cells, mut rest_o, mut rest_e) = (0.0, 0usize, 0.0, 0.0);
        for (key, &e) in &expected {
            let o = observed.get(key).copied().unwrap_or(0.0);
            if e >= 5.0 {
                x += (o - e) * (o - e) / e;
                cells += 1;
            } else {
                rest_o += o;
                rest_e += e;
            }
        }
        if rest_e > 0.0 {
            x += (rest_o - rest_e) * (rest_o - rest_e) / rest_e;
            cells += 1;
        }
        let df = (cells - 1) as f64;
        assert!(cells > 100, "{cells}");
        assert!(
            x < critical(df),
            "{:?} {:?}: chi-square {x} on {df} df",
            case["rules"],
            case["policy"]
        );
        // The mean return agrees too (40 000 episodes: standard error below 0.005).
        let mean_model: f64 = expected
            .iter()
            .map(|(&(_, k), &e)| e * [-1.0, 0.0, 1.0, 1.5][k])
            .sum::<f64>()
            / n;
        let mean_gym: f64 = observed
            .iter()
            .map(|(&(_, k), &o)| o * [-1.0, 0.0, 1.0, 1.5][k])
            .sum::<f64>()
            / n;
        assert!(
            (mean_model - mean_gym).abs() < 0.02,
            "{mean_model} vs {mean_gym}"
        );
    }
}

/// Sutton & Barto (2018) Figure 5.2, the optimal policy under their rules (`sab`): with
/// a usable ace stick on 19 or more, and on 18 against a dealer's 2-8; without one
/// stick on 17 or more, on 13-16 against 2-6, on 12 against 4-6; hit otherwise.
#[test]
fn blackjack_optimal_policy_is_sutton_and_barto_figure_5_2() {
    let env = Blackjack::new(&BlackjackParams::default());
    let m = rlsuite::run::env::Environment::model(&env);
    let p = ValueIterationParams {
        gamma: 1.0,
        threshold: 1e-14,
        max_sweeps: 1000,
        ..ValueIterationParams::default()
    };
    let sol = value_iteration::solve(&m, &p, u32::MAX, |_, _| {});
    assert!(sol.converged);
    for d in 1..=10usize {
        for ace in 0..2usize {
            for pl in (if ace == 1 { 12 } else { 11 })..=21usize {
                let s = blackjack::state(pl, d, ace);
                let (stick, hit) = (sol.q[2 * s], sol.q[2 * s + 1]);
                let book_sticks = if ace == 1 {
                    pl >= 19 || (pl == 18 && (2..=8).contains(&d))
                } else {
                    pl >= 17
                        || ((13..=16).contains(&pl) && (2..=6).contains(&d))
                        || (pl == 12 && (4..=6).contains(&d))
                };
                assert!((stick - hit).abs() > 1e-9, "a tie at ({pl}, {d}, {ace})");
                assert_eq!(
                    stick > hit,
                    book_sticks,
                    "({pl}, {d}, {ace}): stick {stick}, hit {hit}"
                );
            }
        }
    }
    // A natural is worth more than any other 21 under these rules (it cannot lose).
    for d in 1..=10 {
        let nat = blackjack::NATURAL + d - 1;
        assert!(sol.q[2 * nat] >= sol.q[2 * blackjack::state(21, d, 1)]);
    }
}
