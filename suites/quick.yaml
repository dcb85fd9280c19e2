# yaml-language-server: $schema=schema.json
#
# The assignment's four experiments with few repetitions and a shorter budget: done in
# seconds, for trying edits before running suites/assignment1.yaml.
name: quick
title: "Assignment 1, quick version"
description: |
  The experiments of `suites/assignment1.yaml` with 5 repetitions (2 and 5 in the
  exploration experiment), 20 000 timesteps and a shorter smoothing window. Numbers are
  noisier than the full suite's; use it to try an edit, then run the full suite.
seed: 20240201

environments:
  windy:
    kind: windy_gridworld

defaults:
  environment: windy
  algorithm: { kind: q_learning, learning_rate: 0.25, gamma: 1.0 }
  policy: { kind: epsilon_greedy, epsilon: 0.05 }
  timesteps: 20000
  repetitions: 5

report:
  smoothing: { method: savitzky_golay, window: 501, order: 1 }
  points: 200

experiments:
  - id: dynamic_programming
    title: "1. Dynamic programming: Q-value iteration"
    algorithm: { kind: q_value_iteration, threshold: 0.001, gamma: 1.0 }

  - id: exploration
    title: "2. Exploration: epsilon-greedy versus softmax"
    grid:
      - policy.kind: [epsilon_greedy]
        policy.epsilon: [0.01, 0.05, 0.2]
        repetitions: [2, 5]
      - policy.kind: [softmax]
        policy.tau: [0.01, 0.1, 1.0]
        repetitions: [2, 5]
    figures:
      - facet: repetitions

  - id: on_off_policy
    title: "3. On-policy versus off-policy: SARSA and Q-learning"
    grid:
      algorithm.kind: [q_learning, sarsa]
      algorithm.learning_rate: [0.05, 0.2, 0.4]
    evaluate: { select_by: final_mean, repetitions: 10 }
    figures:
      - facet: algorithm.learning_rate

  - id: depth
    title: "4. Depth of the target: n-step Q-learning and Monte Carlo"
    grid:
      - algorithm.kind: [n_step_q_learning]
        algorithm.n: [1, 3, 5, 10, 20, 100]
        max_episode_length: [100, 500, 1000, 2000, 5000]
      - algorithm.kind: [monte_carlo]
        max_episode_length: [100, 500, 1000, 2000, 5000]
    figures:
      - facet: max_episode_length
      - title: "n-step Q-learning versus Monte Carlo at T = 1000"
        filter: { max_episode_length: 1000 }

checks:
  - name: "Q-value iteration converges in fewer than 100 sweeps"
    experiment: dynamic_programming
    metric: sweeps
    below: 100
