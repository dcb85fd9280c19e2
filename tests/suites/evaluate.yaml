# yaml-language-server: $schema=../../suites/schema.json
#
# Tune, then evaluate (tests/evaluate.rs): three learning rates selected by their final
# mean on 4 tuning repetitions, the best rerun on 6 fresh ones; an episode budget
# selected by return; a single configuration evaluated on fresh seeds.
name: evaluate
seed: 5
environments:
  windy: { kind: windy_gridworld }
  corridor:
    kind: grid_map
    rows: ["....", "SCCG"]
    step_reward: -1
    goal_reward: 10
    cliff_reward: -20
defaults:
  environment: windy
  algorithm: { kind: q_learning, learning_rate: 0.25, gamma: 1.0 }
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  timesteps: 3000
  repetitions: 4
report:
  smoothing: { method: savitzky_golay, window: 101, order: 1 }
  points: 20
experiments:
  - id: tune
    title: "Learning rate, tuned then evaluated"
    grid:
      algorithm.learning_rate: [0.05, 0.2, 0.5]
      repetitions: [2, 4]
    evaluate: { select_by: final_mean, repetitions: 6 }
  - id: episodic
    title: "Return per episode, tuned then evaluated"
    environment: corridor
    timesteps: null
    episodes: 40
    max_episode_length: 50
    smoothing: { method: moving_average, window: 5 }
    grid:
      algorithm.kind: [q_learning, sarsa]
    evaluate: { select_by: return_final_mean, repetitions: 5 }
  - id: single
    title: "One configuration on fresh seeds"
    evaluate: { select_by: auc_mean, repetitions: 3 }
