//! The exact model agrees with sampled `step()` outcomes, for every state and action.

use rlsuite::run::env::grid_map::{GridMap, GridMapParams, SlipMode};
use rlsuite::run::env::windy::{Goal, Moves, WindColumn, WindyGridworld, WindyParams};
use rlsuite::run::env::{EnvSpec, Environment};
use rlsuite::run::rng::RunRng;
use std::collections::HashMap;

/// For every non-terminal `(s, a)`: sample `n` steps and compare the frequency of every
/// outcome `(next, reward)` with `p(next|s,a)`.
///
/// Tolerance: a count of an outcome with probability `p` is Binomial(n, p), standard
/// deviation `sqrt(n p (1-p))`; we allow 5 of them (plus 1 for discreteness). A single
/// comparison fails by chance with probability about 6e-7, so over the few thousand
/// comparisons of a test the chance of a spurious failure is below 0.3% (and the seeds
/// are fixed, so a passing test stays passing). Rewards are compared exactly: an outcome
/// with a `(next, reward)` the model does not list fails the test, as does a model
/// outcome that is never sampled while its expected count exceeds 5 sd.
fn check_model_against_steps<E: Environment>(env: &E, n: u64, seed: u64) -> usize {
    let model = env.model();
    assert_eq!(model.n_states(), env.n_states());
    assert_eq!(model.n_actions(), env.n_actions());
    let mut rng = RunRng::seed_from_u64(seed);
    let mut compared = 0;
    for s in 0..env.n_states() {
        assert_eq!(model.is_terminal(s), env.is_terminal(s));
        if env.is_terminal(s) {
            for a in 0..env.n_actions() {
                let o = model.outcomes(s, a);
                assert_eq!(o.len(), 1);
                assert_eq!((o[0].next, o[0].prob, o[0].reward), (s, 1.0, 0.0));
            }
            continue;
        }
        for a in 0..env.n_actions() {
            let outcomes = model.outcomes(s, a);
            let total: f64 = outcomes.iter().map(|t| t.prob).sum();
            assert!((total - 1.0).abs() < 1e-12, "({s},{a}) sums to {total}");
            let mut counts: HashMap<(usize, u64), u64> = HashMap::new();
            for _ in 0..n {
                let st = env.step(s, a, &mut rng);
                assert_eq!(st.terminal, env.is_terminal(st.next));
                *counts.entry((st.next, st.reward.to_bits())).or_default() += 1;
            }
            for (&(next, rbits), _) in counts.iter() {
                assert!(
                    outcomes
                        .iter()
                        .any(|t| t.next == next && t.reward.to_bits() == rbits),
                    "({s},{a}): step() gave next {next} reward {} which the model lacks: {outcomes:?}",
                    f64::from_bits(rbits)
                );
            }
            for t in outcomes {
                let c = counts
                    .get(&(t.next, t.reward.to_bits()))
                    .copied()
                    .unwrap_or(0) as f64;
                let expected = n as f64 * t.prob;
                let sd = (n as f64 * t.prob * (1.0 - t.prob)).sqrt();
                assert!(
                    (c - expected).abs() <= 5.0 * sd + 1.0,
                    "({s},{a}) -> {}: sampled {c}, expected {expected} (sd {sd})",
                    t.next
                );
                compared += 1;
            }
        }
    }
    compared
}

#[test]
fn course_windy_gridworld_model_matches_steps() {
    let env = WindyGridworld::new(&WindyParams::default());
    assert!(check_model_against_steps(&env, 4000, 1) > 400);
}

#[test]
fn course_model_gives_the_goal_reward_on_calm_steps_into_the_goal() {
    // the course's starter-code bug: the no-wind transition into the goal had reward -1
    let env = WindyGridworld::new(&WindyParams::default());
    let model = env.model();
    let goal = 7 * 7 + 3;
    let mut into_goal = 0;
    for s in 0..70 {
        for a in 0..4 {
            for t in model.outcomes(s, a) {
                if t.next == goal && s != goal {
                    assert_eq!(t.reward, 35.0, "({s},{a})");
                    into_goal += 1;
                }
            }
        }
    }
    // calm: (7,2) up, (7,4) down, (6,3) right, (8,3) left; windy (column 7 blows 2, so
    // the move must end in (7,1)): (7,0) up, (6,1) right, (8,1) left, (7,2) down
    assert_eq!(into_goal, 8);
}

#[test]
fn stochastic_wind_model_matches_steps() {
    let env = WindyGridworld::new(&WindyParams {
        stochastic_wind: true,
        ..WindyParams::default()
    });
    check_model_against_steps(&env, 4000, 2);
    // a calm column keeps its single outcome; a windy one spreads over three strengths
    let m = env.model();
    assert_eq!(m.outcomes(3, 0).len(), 1); // (0,3) up -> (0,4), column 0 calm
    let o = m.outcomes(3 * 7 + 2, 0); // (3,2) up -> (3,3); wind 1 +-1: y 3, 4, 5
    let nexts: Vec<(usize, f64)> = o.iter().map(|t| (t.next, t.prob)).collect();
    assert_eq!(o.len(), 3, "{nexts:?}");
    let p = |next: usize| o.iter().find(|t| t.next == next).unwrap().prob;
    assert!((p(3 * 7 + 3) - (0.2 + 0.8 / 3.0)).abs() < 1e-12);
    assert!((p(3 * 7 + 4) - 0.8 / 3.0).abs() < 1e-12);
    assert!((p(3 * 7 + 5) - 0.8 / 3.0).abs() < 1e-12);
}

#[test]
fn king_moves_departure_wind_and_several_goals_match_steps() {
    for moves in [Moves::King, Moves::KingWithStay] {
        let env = WindyGridworld::new(&WindyParams {
            moves,
            wind_column: WindColumn::Departure,
            stochastic_wind: true,
            wind_probability: 0.6,
            goals: vec![
                Goal {
                    at: [7, 3],
                    reward: 35.0,
                },
                Goal {
                    at: [9, 0],
                    reward: 5.0,
                },
            ],
            ..WindyParams::default()
        });
        assert_eq!(env.n_actions(), moves.n_actions());
        check_model_against_steps(&env, 3000, 3);
    }
}

#[test]
fn departure_column_wind_uses_the_column_left() {
    let env = WindyGridworld::new(&WindyParams {
        wind_column: WindColumn::Departure,
        wind_probability: 1.0,
        ..WindyParams::default()
    });
    let mut rng = RunRng::seed_from_u64(0);
    // from (5,3) (wind 1) moving right into (6,3) (wind 2): departure wind 1 -> (6,4)
    assert_eq!(env.step(5 * 7 + 3, 1, &mut rng).next, 6 * 7 + 4);
    let arrival = WindyGridworld::new(&WindyParams {
        wind_probability: 1.0,
        ..WindyParams::default()
    });
    assert_eq!(arrival.step(5 * 7 + 3, 1, &mut rng).next, 6 * 7 + 5);
    // clipping at the top: (6,6) up stays at y = 6
    assert_eq!(arrival.step(6 * 7 + 6, 0, &mut rng).next, 6 * 7 + 6);
}

fn slippery(mode: SlipMode) -> GridMap {
    GridMap::new(&GridMapParams {
        rows: vec!["S..#".into(), ".#.C".into(), "...1".into(), "C..G".into()],
        goal_reward: 1.0,
        goal_rewards: vec![5.0],
        step_reward: -1.0,
        cliff_reward: -100.0,
        slip_probability: 0.4,
        slip_mode: mode,
        changes: Vec::new(),
        scale: 1,
    })
}

#[test]
fn slippery_map_model_matches_steps() {
    check_model_against_steps(&slippery(SlipMode::Perpendicular), 4000, 4);
    check_model_against_steps(&slippery(SlipMode::UniformOfThree), 4000, 5);
}

#[test]
fn gymnasium_scheme_gives_one_third_each() {
    let mut p = GridMapParams {
        rows: vec!["...".into(), ".S.".into(), "..G".into()],
        goal_reward: 1.0,
        goal_rewards: vec![],
        step_reward: 0.0,
        cliff_reward: -1.0,
        changes: Vec::new(),
        scale: 1,
        slip_probability: 1.0,
        slip_mode: SlipMode::UniformOfThree,
    };
    let env = GridMap::new(&p);
    let m = env.model();
    let centre = 3 + 1; // x = 1, y = 1, height 3
    let o = m.outcomes(centre, 0); // up: up, right or left
    assert_eq!(o.len(), 3);
    for t in o {
        assert!((t.prob - 1.0 / 3.0).abs() < 1e-12);
    }
    p.slip_mode = SlipMode::Perpendicular;
    let m = GridMap::new(&p).model();
    let o = m.outcomes(centre, 0); // up always slips: right or left, 1/2 each
    assert_eq!(o.len(), 2);
    assert!(
        o.iter()
            .all(|t| (t.prob - 0.5).abs() < 1e-12 && t.next != centre + 1)
    );
}

#[test]
fn env_specs_parse_with_course_defaults() {
    let spec: EnvSpec = serde_yaml::from_str("kind: windy_gridworld").unwrap();
    assert_eq!(spec, EnvSpec::WindyGridworld(WindyParams::default()));
    assert!(spec.problems().is_empty());
    let l = spec.layout().unwrap();
    assert_eq!((l.width, l.height, l.start), (10, 7, (0, 3)));
    assert_eq!(l.goals, vec![((7, 3), 35.0)]);
    assert_eq!(l.wind, vec![0, 0, 0, 1, 1, 1, 2, 2, 1, 0]);
    assert_eq!(l.cells[52], (7, 3));
    let spec: EnvSpec =
        serde_yaml::from_str("kind: grid_map\nrows: ['S.x', '..G']\nslip_probability: 2\n")
            .unwrap();
    let probs = spec.problems();
    assert!(
        probs
            .iter()
            .any(|(p, m)| p == "rows[0]" && m.contains("'x'")),
        "{probs:?}"
    );
    assert!(probs.iter().any(|(p, _)| p == "slip_probability"));
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    /// Every sampled step is an outcome the model lists, with the same reward, and the
    /// model's probabilities sum to one (support check only: frequencies are checked above).
    fn support_agrees<E: Environment>(env: &E, seed: u64) -> Result<(), TestCaseError> {
        let model = env.model();
        let mut rng = RunRng::seed_from_u64(seed);
        for s in 0..env.n_states() {
            for a in 0..env.n_actions() {
                let o = model.outcomes(s, a);
                let total: f64 = o.iter().map(|t| t.prob).sum();
                prop_assert!((total - 1.0).abs() < 1e-12);
                prop_assert!(o.iter().all(|t| t.next < env.n_states() && t.prob > 0.0));
                if env.is_terminal(s) {
                    continue;
                }
                for _ in 0..50 {
                    let st = env.step(s, a, &mut rng);
                    prop_assert!(
                        o.iter().any(|t| t.next == st.next && t.reward == st.reward),
                        "({}, {}) gave {:?}, model {:?}",
                        s,
                        a,
                        st,
                        o
                    );
                    prop_assert_eq!(st.terminal, env.is_terminal(st.next));
                }
            }
        }
        Ok(())
    }

    fn windy_params() -> impl Strategy<Value = WindyParams> {
        (1usize..6, 1usize..6).prop_flat_map(|(w, h)| {
            (
                Just((w, h)),
                proptest::collection::vec(-2i32..4, w),
                (0..w, 0..h, 0..w, 0..h),
                0.0f64..=1.0,
                any::<bool>(),
                any::<bool>(),
                0usize..3,
            )
                .prop_map(|((w, h), wind, (sx, sy, gx, gy), p, stoch, dep, m)| {
                    WindyParams {
                        width: w,
                        height: h,
                        start: [sx, sy],
                        goals: vec![Goal {
                            at: [gx, gy],
                            reward: 7.0,
                        }],
                        wind,
                        wind_probability: p,
                        wind_column: if dep {
                            WindColumn::Departure
                        } else {
                            WindColumn::Arrival
                        },
                        stochastic_wind: stoch,
                        moves: [Moves::Standard, Moves::King, Moves::KingWithStay][m],
                        step_reward: -1.0,
                    }
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn random_windy_gridworlds_agree_with_their_models(p in windy_params(), seed in any::<u64>()) {
            prop_assume!(p.start != p.goals[0].at);
            prop_assert!(p.problems().is_empty(), "{:?}", p.problems());
            support_agrees(&WindyGridworld::new(&p), seed)?;
        }

        #[test]
        fn random_grid_maps_agree_with_their_models(
            cells in proptest::collection::vec(prop_oneof![Just('.'), Just('#'), Just('C'), Just('G')], 12),
            start in 0usize..12,
            slip in 0.0f64..=1.0,
            uniform in any::<bool>(),
            seed in any::<u64>(),
        ) {
            let mut cells = cells;
            cells[start] = 'S';
            prop_assume!(cells.contains(&'G'));
            let rows: Vec<String> = cells.chunks(4).map(|r| r.iter().collect()).collect();
            let p = GridMapParams {
                rows,
                goal_reward: 3.0,
                goal_rewards: vec![],
                changes: Vec::new(),
                scale: 1,
                step_reward: -1.0,
                cliff_reward: -10.0,
                slip_probability: slip,
                slip_mode: if uniform { SlipMode::UniformOfThree } else { SlipMode::Perpendicular },
            };
            prop_assert!(p.problems().is_empty(), "{:?}", p.problems());
            support_agrees(&GridMap::new(&p), seed)?;
        }
    }
}
