//! CPU time per step of Q-learning with epsilon-greedy 0.05 on each environment, 50 000
//! steps per repetition, episodes capped at 200: the runs of `benches/steps.rs`'s
//! `environments` group, timed by the thread's CPU time instead of the wall clock, so a
//! shared machine's other work moves the numbers less (`docs/src/gymnasium.md#speed`).
//! Beside it, the environment alone: the same number of steps and resets of the
//! environment built once, with actions drawn beforehand uniformly at random (what the
//! environment costs without the learner, its table building, its Q-table and its
//! records).
//!
//! `cargo bench --profile dev --bench cpu_steps -- [REPETITIONS] [FILTER]` (default 30
//! repetitions, every environment); prints the minimum and the median per environment.
//! Pin it to a core for steadier numbers: after a first `cargo bench`,
//! `taskset -c 1 target/debug/deps/cpu_steps-* 40`.
use rlsuite::run::algo::q_learning::QLearningParams;
use rlsuite::run::algo::{AlgorithmSpec, Budget};
use rlsuite::run::env::{EnvSpec, EnvVisitor, Environment};
use rlsuite::run::policy::PolicySpec;
use rlsuite::run::policy::epsilon_greedy::EpsilonGreedyParams;
use rlsuite::run::rng::RunRng;
use std::hint::black_box;

fn cpu_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec for the call to fill.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

fn main() {
    // `cargo bench` passes `--bench`; the rest are ours.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let reps: usize = args
        .first()
        .map_or(30, |a| a.parse().expect("REPETITIONS is a number"))
        .max(1);
    let filter = args.get(1).cloned().unwrap_or_default();
    let spec = |v: serde_json::Value| -> EnvSpec { serde_json::from_value(v).unwrap() };
    use serde_json::json;
    let envs = [
        (
            "windy_gridworld",
            spec(json!({ "kind": "windy_gridworld" })),
        ),
        (
            "grid_map_cliff",
            spec(json!({ "kind": "grid_map", "rows": [
            "............", "............", "............", "SCCCCCCCCCCG"], "goal_reward": -1 })),
        ),
        (
            "grid_map_lake_slippery",
            spec(
                json!({ "kind": "grid_map", "rows": ["S...", ".C.C", "...C", "C..G"],
            "slip_probability": 1.0, "slip_mode": "uniform_of_three" }),
            ),
        ),
        ("frozen_lake_4x4", spec(json!({ "kind": "frozen_lake" }))),
        (
            "frozen_lake_8x8",
            spec(json!({ "kind": "frozen_lake", "map_name": "8x8" })),
        ),
        ("cliff_walking", spec(json!({ "kind": "cliff_walking" }))),
        ("taxi", spec(json!({ "kind": "taxi" }))),
        (
            "taxi_rainy",
            spec(json!({ "kind": "taxi", "is_rainy": true })),
        ),
        ("blackjack", spec(json!({ "kind": "blackjack" }))),
        // Grids whose episodes are as short as Blackjack's (1.5 steps): what a grid
        // costs per step when a reset comes every step or two.
        (
            "grid_map_one_step",
            spec(json!({ "kind": "grid_map", "rows": ["SG"], "goal_reward": 1 })),
        ),
        (
            "grid_map_two_steps",
            spec(json!({ "kind": "grid_map", "rows": ["S.G"], "goal_reward": 1 })),
        ),
        // A table environment whose short episodes end at random, as Blackjack's do
        // (a slip off `S` falls in the hole or reaches the goal): the cost of episode
        // ends no branch predictor can foresee, without Blackjack's draws at a reset.
        (
            "frozen_lake_random_ends",
            spec(json!({ "kind": "frozen_lake", "desc": ["HSG"] })),
        ),
        (
            "random_mdp",
            spec(
                json!({ "kind": "random_mdp", "n_states": 50, "n_actions": 4, "branching": 3, "terminal_states": 5 }),
            ),
        ),
    ];
    let algo = AlgorithmSpec::QLearning(QLearningParams {
        learning_rate: (0.25).into(),
        gamma: 0.99,
    });
    let policy = PolicySpec::EpsilonGreedy(EpsilonGreedyParams { epsilon: 0.05 });
    let steps = 50_000u64;
    let budget = Budget {
        timesteps: Some(steps),
        episodes: None,
        max_episode_length: Some(200),
    };
    for (name, env) in &envs {
        if !name.contains(filter.as_str()) {
            continue;
        }
        let mut t: Vec<u64> = (0..reps)
            .map(|seed| {
                let mut rng = RunRng::seed_from_u64(seed as u64 + 1);
                let c = cpu_ns();
                black_box(algo.run(env, Some(&policy), &budget, &mut rng));
                cpu_ns() - c
            })
            .collect();
        t.sort();
        let per = |x: u64| x as f64 / steps as f64;
        let episodes = {
            let mut rng = RunRng::seed_from_u64(1);
            match algo.run(env, Some(&policy), &budget, &mut rng) {
                rlsuite::run::outcome::Outcome::Learning(o) => o.episodes.len(),
                _ => 0,
            }
        };
        let (alone, alone_episodes) = env.visit(Alone { reps, steps });
        println!(
            "{name} min {:.1} median {:.1} ns/step (cpu), {:.2} steps per episode; \
             environment alone min {:.1} median {:.1}, {:.2} steps per episode",
            per(t[0]),
            per(t[reps / 2]),
            steps as f64 / episodes.max(1) as f64,
            per(alone[0]),
            per(alone[reps / 2]),
            steps as f64 / alone_episodes.max(1) as f64
        );
    }
}

/// The environment alone: `steps` steps with actions drawn beforehand, a reset at a
/// terminal state or at 200 steps; the sorted CPU times of `reps` repetitions and the
/// episodes of one.
struct Alone {
    reps: usize,
    steps: u64,
}

impl EnvVisitor for Alone {
    type Output = (Vec<u64>, u64);
    fn visit<E: Environment>(self, env: &E) -> (Vec<u64>, u64) {
        let mut draw = RunRng::seed_from_u64(99);
        let actions: Vec<u32> = (0..self.steps).map(|_| draw.next_u64() as u32).collect();
        let mut episodes = 0;
        let mut t: Vec<u64> = (0..self.reps)
            .map(|seed| {
                let mut rng = RunRng::seed_from_u64(seed as u64 + 1);
                let c = cpu_ns();
                let (mut s, mut len, mut sum) = (env.reset(&mut rng), 0u32, 0.0);
                episodes = 0;
                for &x in &actions {
                    let st = env.step(s, x as usize % env.actions(s), &mut rng);
                    sum += st.reward;
                    len += 1;
                    if st.terminal || len >= 200 {
                        (s, len, episodes) = (env.reset(&mut rng), 0, episodes + 1);
                    } else {
                        s = st.next;
                    }
                }
                black_box(sum);
                cpu_ns() - c
            })
            .collect();
        t.sort();
        (t, episodes)
    }
}
