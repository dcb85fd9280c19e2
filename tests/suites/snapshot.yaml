# yaml-language-server: $schema=../../suites/schema.json
#
# A small, fast suite whose reports and results are snapshot-tested (tests/suite_snapshot.rs).
name: snapshot
title: "Snapshot suite"
description: |
  A 3 x 5 corridor with a cliff, solved by Q-value iteration and learned by Q-learning
  and SARSA with two learning rates. Small enough to run in well under a second.
seed: 11

environments:
  corridor:
    kind: grid_map
    rows:
      - "....."
      - "....."
      - "SCCCG"
    step_reward: -1
    goal_reward: 10
    cliff_reward: -20

defaults:
  environment: corridor
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  timesteps: 2000
  repetitions: 4

report:
  smoothing: { method: savitzky_golay, window: 101, order: 1 }
  points: 20

experiments:
  - id: dp
    title: "Dynamic programming"
    algorithm: { kind: q_value_iteration, gamma: 0.95, snapshots: last }

  - id: td
    title: "Q-learning and SARSA"
    description: "Two learners, two learning rates."
    algorithm: { kind: q_learning, gamma: 0.95 }
    grid:
      algorithm.kind: [q_learning, sarsa]
      algorithm.learning_rate: [0.1, 0.5]
    figures:
      - facet: algorithm.learning_rate

checks:
  - name: "Q-value iteration converges"
    experiment: dp
    metric: sweeps
    below: 100
  - name: "SARSA with alpha 0.5 beats alpha 0.1 (fails: 2000 steps are too few)"
    experiment: td
    config: { algorithm.kind: sarsa, algorithm.learning_rate: 0.5 }
    metric: auc_mean
    beats: { algorithm.kind: sarsa, algorithm.learning_rate: 0.1 }
