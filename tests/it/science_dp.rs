//! Q-value iteration: a hand-solved MDP, Sutton & Barto's windy gridworld facts, and the
//! exact optimum against the greedy rollouts on the course's stochastic environment.

use rlsuite::run::algo::value_iteration::{self, SnapshotPreset, Snapshots, ValueIterationParams};
use rlsuite::run::algo::{AlgorithmSpec, Budget};
use rlsuite::run::env::windy::{Goal, Moves, WindColumn, WindyGridworld, WindyParams};
use rlsuite::run::env::{EnvSpec, Environment, Layout, Model, Step, Transition};
use rlsuite::run::outcome::Outcome;
use rlsuite::run::rng::RunRng;

/// Two states: 0 (start) and 1 (terminal). Action 0: to the terminal with reward 1.
/// Action 1: w.p. 1/2 stay in 0 with reward 0.5, w.p. 1/2 to the terminal with reward 2.
///
/// With gamma = 0.9: `Q(0,0) = 1`, `Q(0,1) = 0.5 (0.5 + 0.9 V) + 0.5 * 2 = 1.25 + 0.45 V`,
/// so action 1 is optimal and `V = 1.25 / 0.55 = 25/11`. Undiscounted under that policy:
/// return `R = 0.5 (0.5 + R) + 1` gives `R = 2.5`; length `L = 1 + 0.5 L` gives `L = 2`;
/// average reward per step `1.25`.
struct TwoState;

impl Environment for TwoState {
    fn n_states(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn reset(&self, _: &mut RunRng) -> usize {
        0
    }
    fn step(&self, _s: usize, a: usize, rng: &mut RunRng) -> Step {
        let done = Step {
            next: 1,
            reward: if a == 0 { 1.0 } else { 2.0 },
            terminal: true,
        };
        if a == 1 && rng.bernoulli(0.5) {
            Step {
                next: 0,
                reward: 0.5,
                terminal: false,
            }
        } else {
            done
        }
    }
    fn is_terminal(&self, s: usize) -> bool {
        s == 1
    }
    fn model(&self) -> Model {
        Model::from_fn(2, 2, vec![false, true], |_s, a, out| {
            if a == 0 {
                out.push(Transition {
                    next: 1,
                    prob: 1.0,
                    reward: 1.0,
                });
            } else {
                out.push(Transition {
                    next: 0,
                    prob: 0.5,
                    reward: 0.5,
                });
                out.push(Transition {
                    next: 1,
                    prob: 0.5,
                    reward: 2.0,
                });
            }
        })
    }
    fn layout(&self) -> Option<Layout> {
        Some(Layout {
            width: 2,
            height: 1,
            cells: vec![(0, 0), (1, 0)],
            start: (0, 0),
            goals: vec![((1, 0), 0.0)],
            walls: vec![],
            cliffs: vec![],
            holes: false,
            wind: vec![],
            actions: vec![(1, 0), (1, 0)],
        })
    }
}

#[test]
fn two_state_mdp_solved_by_hand() {
    let p = ValueIterationParams {
        gamma: 0.9,
        threshold: 1e-12,
        ..ValueIterationParams::default()
    };
    let out = value_iteration::run(&p, &TwoState, &mut RunRng::seed_from_u64(1));
    assert!(out.converged);
    let v = 25.0 / 11.0;
    assert!((out.q[0] - 1.0).abs() < 1e-9);
    assert!((out.q[1] - v).abs() < 1e-9, "{}", out.q[1]);
    assert!((out.v_start - v).abs() < 1e-9);
    assert_eq!(out.q[2..], [0.0, 0.0]); // terminal absorbing, value 0
    assert_eq!(out.greedy[0], vec![1]);
    assert!((out.expected_return.unwrap() - 2.5).abs() < 1e-12);
    assert!((out.expected_length.unwrap() - 2.0).abs() < 1e-12);
    assert!((out.avg_reward_per_step.unwrap() - 1.25).abs() < 1e-12);
    let r = &out.rollouts;
    assert_eq!(r.episodes, 1000);
    assert!(r.ci_low < 1.25 && 1.25 < r.ci_high, "{r:?}");
    assert!(r.ci_high - r.ci_low < 0.2, "{r:?}");
}

#[test]
fn synchronous_and_in_place_sweeps_agree_on_the_fixed_point() {
    let mut p = ValueIterationParams {
        gamma: 0.9,
        threshold: 1e-12,
        ..ValueIterationParams::default()
    };
    let a = value_iteration::run(&p, &TwoState, &mut RunRng::seed_from_u64(1));
    p.in_place = false;
    let b = value_iteration::run(&p, &TwoState, &mut RunRng::seed_from_u64(1));
    for (x, y) in a.q.iter().zip(&b.q) {
        assert!((x - y).abs() < 1e-9);
    }
}

/// Sutton & Barto, Example 6.5: departure-column wind that always blows, -1 per step
/// (including the step into the goal, so the return of an episode is minus its length).
fn book(moves: Moves) -> WindyParams {
    WindyParams {
        wind_probability: 1.0,
        wind_column: WindColumn::Departure,
        moves,
        goals: vec![Goal {
            at: [7, 3],
            reward: -1.0,
        }],
        ..WindyParams::default()
    }
}

/// Follow the greedy policy (first maximal action) from the start; the episode length.
fn greedy_episode_length(env: &WindyGridworld, greedy: &[Vec<usize>]) -> usize {
    let mut rng = RunRng::seed_from_u64(0);
    let mut s = env.reset(&mut rng);
    for t in 1..=1000 {
        let st = env.step(s, greedy[s][0], &mut rng);
        if st.terminal {
            return t;
        }
        s = st.next;
    }
    panic!("the greedy policy does not reach the goal")
}

#[test]
fn book_windy_gridworld_optimal_episode_is_15_steps_and_7_with_kings_moves() {
    for (moves, steps) in [(Moves::Standard, 15), (Moves::King, 7)] {
        let env = WindyGridworld::new(&book(moves));
        let out = value_iteration::run(
            &ValueIterationParams::default(),
            &env,
            &mut RunRng::seed_from_u64(2),
        );
        assert!(out.converged);
        assert_eq!(out.v_start, -(steps as f64), "{moves:?}");
        assert_eq!(out.expected_length, Some(steps as f64));
        assert_eq!(out.expected_return, Some(-(steps as f64)));
        assert_eq!(out.avg_reward_per_step, Some(-1.0));
        assert_eq!(greedy_episode_length(&env, &out.greedy), steps);
        // deterministic: every rollout has exactly that length
        assert_eq!(out.rollouts.steps, out.rollouts.episodes * steps as u64);
    }
    // the stay action does not help: still 7
    let env = WindyGridworld::new(&book(Moves::KingWithStay));
    let out = value_iteration::run(
        &ValueIterationParams::default(),
        &env,
        &mut RunRng::seed_from_u64(2),
    );
    assert_eq!(out.v_start, -7.0);
}

#[test]
fn course_environment_exact_optimum_lies_in_the_rollouts_ci() {
    let spec = EnvSpec::WindyGridworld(WindyParams::default());
    let algo = AlgorithmSpec::QValueIteration(ValueIterationParams {
        rollout_episodes: 4000,
        ..ValueIterationParams::default()
    });
    assert!(algo.problems().is_empty());
    let Outcome::Dp(out) = algo.run(
        &spec,
        None,
        &Budget::timesteps(0),
        &mut RunRng::seed_from_u64(3),
    ) else {
        panic!("expected a DP outcome")
    };
    assert!(out.converged && out.final_delta < 0.001);
    assert_eq!(out.q_start.len(), 4);
    assert_eq!(
        out.v_start,
        out.q_start.iter().cloned().fold(f64::MIN, f64::max)
    );
    let exact = out.avg_reward_per_step.unwrap();
    let r = &out.rollouts;
    assert!(
        r.ci_low <= exact && exact <= r.ci_high,
        "exact {exact}, rollouts {r:?}"
    );
    assert!(r.ci_high - r.ci_low < 0.1, "{r:?}");
    // gamma = 1: V*(start) is the expected return of the greedy policy (up to the threshold)
    let ret = out.expected_return.unwrap();
    assert!(
        (out.v_start - ret).abs() < 0.05,
        "v {} return {ret}",
        out.v_start
    );
    // the optimum beats the learners' typical 0.5 per step
    assert!(exact > 0.5, "{exact}");
    println!(
        "course optimum: V*(3) = {}, Q*(3,.) = {:?}, sweeps {}, avg {exact}, E[len] {:?}, rollouts {r:?}",
        out.v_start, out.q_start, out.sweeps, out.expected_length
    );
}

#[test]
fn snapshots_first_middle_last_and_explicit_lists() {
    let env = WindyGridworld::new(&WindyParams::default());
    let out = value_iteration::run(
        &ValueIterationParams::default(),
        &env,
        &mut RunRng::seed_from_u64(4),
    );
    let k = out.sweeps;
    assert!(k >= 3);
    let sweeps: Vec<u32> = out.snapshots.iter().map(|s| s.sweep).collect();
    assert_eq!(sweeps, vec![1, k.div_ceil(2), k]);
    assert_eq!(out.snapshots[2].q, out.q);
    let p = ValueIterationParams {
        snapshots: Snapshots::Sweeps(vec![0, 2, k, k + 5]),
        ..ValueIterationParams::default()
    };
    let out2 = value_iteration::run(&p, &env, &mut RunRng::seed_from_u64(4));
    let sweeps: Vec<u32> = out2.snapshots.iter().map(|s| s.sweep).collect();
    assert_eq!(sweeps, vec![0, 2, k]);
    assert!(out2.snapshots[0].q.iter().all(|&v| v == 0.0));
    assert_eq!(out2.snapshots[2].q, out.q);
    // the middle snapshot of run 1 is sweep ceil(k/2); an explicit list reproduces it
    let mid = k.div_ceil(2);
    let p3 = ValueIterationParams {
        snapshots: Snapshots::Sweeps(vec![mid]),
        ..ValueIterationParams::default()
    };
    let out3 = value_iteration::run(&p3, &env, &mut RunRng::seed_from_u64(4));
    assert_eq!(out3.snapshots[0].q, out.snapshots[1].q);
    let none = ValueIterationParams {
        snapshots: Snapshots::Preset(SnapshotPreset::None),
        ..ValueIterationParams::default()
    };
    assert!(
        value_iteration::run(&none, &env, &mut RunRng::seed_from_u64(4))
            .snapshots
            .is_empty()
    );
}

#[test]
fn unreachable_goal_gives_no_exact_average() {
    // gamma 0: away from the goal every action is worth -1, so the greedy policy is the
    // uniform walk there, which still reaches the goal with probability 1.
    let env = WindyGridworld::new(&WindyParams::default());
    let p = ValueIterationParams {
        gamma: 0.0,
        ..ValueIterationParams::default()
    };
    let out = value_iteration::run(&p, &env, &mut RunRng::seed_from_u64(5));
    assert!(out.avg_reward_per_step.is_some());
    // steps cost nothing and the goal is worth -5: the greedy policy avoids the goal
    // forever, so the expected length is infinite and there is no exact average
    let avoid = WindyGridworld::new(&WindyParams {
        step_reward: 0.0,
        goals: vec![Goal {
            at: [7, 3],
            reward: -5.0,
        }],
        ..WindyParams::default()
    });
    let out = value_iteration::run(
        &ValueIterationParams::default(),
        &avoid,
        &mut RunRng::seed_from_u64(5),
    );
    assert_eq!(out.avg_reward_per_step, None);
    assert_eq!(out.expected_length, None);
}

#[test]
fn value_iteration_problems() {
    let bad = AlgorithmSpec::QValueIteration(ValueIterationParams {
        threshold: 0.0,
        gamma: 1.5,
        max_sweeps: 0,
        rollout_episodes: 0,
        ..ValueIterationParams::default()
    });
    let paths: Vec<String> = bad.problems().into_iter().map(|p| p.0).collect();
    for p in ["threshold", "gamma", "max_sweeps", "rollout_episodes"] {
        assert!(paths.iter().any(|x| x == p), "{paths:?}");
    }
    let spec: AlgorithmSpec = serde_yaml::from_str("kind: q_value_iteration").unwrap();
    assert_eq!(
        spec,
        AlgorithmSpec::QValueIteration(ValueIterationParams::default())
    );
    let spec: AlgorithmSpec =
        serde_yaml::from_str("kind: q_value_iteration\nsnapshots: [1, 5]").unwrap();
    let AlgorithmSpec::QValueIteration(p) = spec else {
        panic!()
    };
    assert_eq!(p.snapshots, Snapshots::Sweeps(vec![1, 5]));
}

#[test]
fn cliff_walking_optimum_and_slippery_consistency_through_specs() {
    // Cliff Walking with -1 per step (and for entering the goal): the optimal path runs
    // along the cliff's edge, 13 steps, return -13
    let spec: EnvSpec = serde_yaml::from_str(
        "kind: grid_map\nrows: ['............', '............', '............', 'SCCCCCCCCCCG']\ngoal_reward: -1\n",
    )
    .unwrap();
    assert!(spec.problems().is_empty());
    let algo: AlgorithmSpec =
        serde_yaml::from_str("kind: q_value_iteration\nsnapshots: last").unwrap();
    let Outcome::Dp(out) = algo.run(
        &spec,
        None,
        &Budget::timesteps(0),
        &mut RunRng::seed_from_u64(6),
    ) else {
        panic!()
    };
    assert_eq!(out.v_start, -13.0);
    assert_eq!(out.expected_length, Some(13.0));
    assert_eq!(out.snapshots.len(), 1);
    assert_eq!(out.snapshots[0].sweep, out.sweeps);
    // a slippery version: the exact optimum still lies in the rollouts' CI
    let spec: EnvSpec = serde_yaml::from_str(
        "kind: grid_map\nrows: ['S...', '.#C.', '...G']\ngoal_reward: 10\nslip_probability: 0.3\n",
    )
    .unwrap();
    let algo = AlgorithmSpec::QValueIteration(ValueIterationParams {
        gamma: 0.95,
        threshold: 1e-9,
        rollout_episodes: 5000,
        ..ValueIterationParams::default()
    });
    let Outcome::Dp(out) = algo.run(
        &spec,
        None,
        &Budget::timesteps(0),
        &mut RunRng::seed_from_u64(7),
    ) else {
        panic!()
    };
    let exact = out.avg_reward_per_step.unwrap();
    let r = &out.rollouts;
    assert!(
        r.ci_low <= exact && exact <= r.ci_high,
        "exact {exact}, rollouts {r:?}"
    );
    assert!(r.ci_high > r.ci_low);
}

#[test]
fn parameter_docs_reach_the_json_schema() {
    let schema = serde_json::to_string(&schemars::schema_for!(AlgorithmSpec)).unwrap();
    assert!(schema.contains("Stop when the largest absolute change of a sweep is below this"));
    assert!(schema.contains("first_middle_last"));
    assert!(schema.contains("Depth n >= 1 of the target"));
    let schema = serde_json::to_string(&schemars::schema_for!(EnvSpec)).unwrap();
    assert!(schema.contains("uniform_of_three") && schema.contains("king_with_stay"));
}

#[test]
fn the_learned_policy_evaluator_gives_the_optimum_for_the_optimal_table() {
    // The evaluator of learners' final tables, fed the DP's own optimal table, must give
    // the DP's exact optimum: on the book's deterministic windy gridworld (15 steps of -1)
    // and on the course's stochastic one.
    use rlsuite::run::algo::greedy_eval;
    let book_env = WindyGridworld::new(&book(Moves::Standard));
    let course_env = WindyGridworld::new(&WindyParams::default());
    for env in [&book_env, &course_env] {
        let out = value_iteration::run(
            &ValueIterationParams::default(),
            env,
            &mut RunRng::seed_from_u64(2),
        );
        let (r, l) = greedy_eval::learned(&env.model(), &out.q, &env.starts()).unwrap();
        let (er, el) = (out.expected_return.unwrap(), out.expected_length.unwrap());
        assert!((r - er).abs() <= 1e-9 * er.abs().max(1.0), "{r} vs {er}");
        assert!((l - el).abs() <= 1e-9 * el, "{l} vs {el}");
    }
    // An all-zero table (every action tied everywhere) is the uniform random policy,
    // which reaches the goal with probability 1 but takes far longer than 15 steps.
    let zero = vec![0.0; book_env.n_states() * book_env.n_actions()];
    let (_, l) = greedy_eval::learned(&book_env.model(), &zero, &book_env.starts()).unwrap();
    assert!(l > 15.0 * 5.0, "uniform random policy: {l} steps");
}
