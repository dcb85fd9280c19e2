//! Planning benchmarks (Sutton & Barto ch. 8; docs/src/planning.md): nanoseconds per
//! planning update of Dyna-Q, Dyna-Q+ and prioritized sweeping on the Dyna maze of
//! Figure 8.2 (54 states) and on it scaled by 4 (864 states), epsilon-greedy (epsilon
//! 0.1). Each iteration runs one repetition of 5 000 real steps; the throughput counted
//! is that repetition's planning updates (measured once beforehand, the repetition being
//! deterministic), so the time per element includes the real steps around them: with
//! n = 50 they are about 2% of the work.
//!
//! Run with `cargo bench --bench planning` (optionally a filter, e.g. `-- dyna_q_plus`).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rlsuite::run::algo::{AlgorithmSpec, Budget};
use rlsuite::run::env::EnvSpec;
use rlsuite::run::outcome::Outcome;
use rlsuite::run::policy::PolicySpec;
use rlsuite::run::rng::RunRng;
use serde_json::json;
use std::hint::black_box;
use std::time::Duration;

const STEPS: u64 = 5_000;

fn maze(scale: u32) -> EnvSpec {
    serde_json::from_value(json!({
        "kind": "grid_map",
        "rows": [".......#G", "..#....#.", "S.#....#.", "..#......", ".....#...", "........."],
        "step_reward": 0, "goal_reward": 1, "scale": scale
    }))
    .unwrap()
}

fn learners() -> Vec<(&'static str, AlgorithmSpec)> {
    let spec = |v| serde_json::from_value(v).unwrap();
    vec![
        (
            "dyna_q/n=50",
            spec(
                json!({"kind": "dyna_q", "learning_rate": 0.1, "gamma": 0.95, "planning_steps": 50}),
            ),
        ),
        (
            "dyna_q_plus/n=50",
            spec(
                json!({"kind": "dyna_q_plus", "learning_rate": 0.1, "gamma": 0.95, "planning_steps": 50, "kappa": 0.001}),
            ),
        ),
        (
            "prioritized_sweeping/n=50",
            spec(
                json!({"kind": "prioritized_sweeping", "learning_rate": 0.5, "gamma": 0.95, "planning_steps": 50, "theta": 0.0001}),
            ),
        ),
    ]
}

fn planning(c: &mut Criterion) {
    let policy: PolicySpec =
        serde_json::from_value(json!({"kind": "epsilon_greedy", "epsilon": 0.1})).unwrap();
    let budget = Budget::timesteps(STEPS);
    let mut group = c.benchmark_group("planning_update");
    for scale in [1, 4] {
        let env = maze(scale);
        for (name, algo) in learners() {
            let updates =
                match algo.run(&env, Some(&policy), &budget, &mut RunRng::seed_from_u64(1)) {
                    Outcome::Learning(o) => o.planning.map_or(0, |p| p.updates),
                    _ => 0,
                };
            group.throughput(Throughput::Elements(updates.max(1)));
            group.bench_function(format!("{name}/scale={scale}"), |b| {
                b.iter(|| {
                    let mut rng = RunRng::seed_from_u64(1);
                    black_box(algo.run(&env, Some(&policy), &budget, &mut rng))
                })
            });
        }
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(20)
}

criterion_group! {
    name = benches;
    config = config();
    targets = planning
}
criterion_main!(benches);
