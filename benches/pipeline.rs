//! Overhead of the whole pipeline against the learner alone, single-threaded.
//!
//! * `overhead/learner_loop`: the learner's own loop, as `steps/q_learning/epsilon_greedy`
//!   of `benches/steps.rs` (one 50 000-step repetition per iteration).
//! * `overhead/pipeline`: `benches/overhead.yaml` end to end on one thread: load and
//!   expand the suite, learn and record 1000 repetitions x 50 000 steps, encode and write
//!   every cache entry, accumulate curves and summaries in repetition order, assemble the
//!   results and write results.json, curves.csv and the reports (one iteration).
//!
//! Both report throughput in environment steps; their ratio is the pipeline's overhead.
//! Run with `cargo bench --bench pipeline` (about a minute; the machine may be shared).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rlsuite::exec::executor::{self, Progress, RunOptions};
use rlsuite::run::rng::RunRng;
use rlsuite::suite::{self, LoadOptions};
use std::hint::black_box;
use std::time::Duration;

const SUITE: &str = include_str!("overhead.yaml");

fn overhead(c: &mut Criterion) {
    let opts = LoadOptions {
        overrides: Vec::new(),
        allow_large: true,
    };
    let plan = suite::load_plan_from_str("benches/overhead.yaml", SUITE, &opts).unwrap();
    let (runs, steps) = plan.size();
    let config = &plan.experiments[0].configs[0];
    let mut group = c.benchmark_group("overhead");

    group.throughput(Throughput::Elements(steps / runs));
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(3));
    let mut seed = 0;
    group.bench_function("learner_loop", |b| {
        b.iter(|| {
            seed += 1;
            let mut rng = RunRng::seed_from_u64(seed);
            black_box(config.algorithm.run(
                &config.environment,
                config.policy.as_ref(),
                &config.budget,
                &mut rng,
            ))
        })
    });

    group.throughput(Throughput::Elements(steps));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("pipeline", |b| {
        b.iter(|| {
            let dir = tempfile::tempdir().unwrap();
            let plan = suite::load_plan_from_str("benches/overhead.yaml", SUITE, &opts).unwrap();
            let run = RunOptions {
                threads: Some(1),
                cache: Some(dir.path().join(".cache")),
                fresh: false,
                progress: Progress::Quiet,
            };
            let (results, stats) = executor::execute(&plan, &run).unwrap();
            assert_eq!(stats.computed, runs);
            rlsuite::report::write_outputs(&results, dir.path(), None).unwrap();
            black_box(results.experiments.len())
        })
    });
    group.finish();
}

fn config() -> Criterion {
    Criterion::default().warm_up_time(Duration::from_millis(500))
}

criterion_group! {
    name = benches;
    config = config();
    targets = overhead
}
criterion_main!(benches);
