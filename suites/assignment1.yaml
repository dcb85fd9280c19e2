# yaml-language-server: $schema=schema.json
#
# Assignment 1: tabular RL on the Stochastic Windy Gridworld, end to end.
# Run it with `cargo run -- run suites/assignment1.yaml`; the report goes to
# reports/assignment1/. Edit a number and rerun: only what changed is recomputed.
name: assignment1
title: "Assignment 1: tabular RL on the Stochastic Windy Gridworld"
description: |
  The four experiments of the course assignment on the course's Stochastic Windy
  Gridworld (10 x 7, start (0, 3), goal (7, 3) worth +35, -1 per other step, wind
  `0 0 0 1 1 1 2 2 1 0` of the arrival column blowing with probability 0.8):
  dynamic programming, exploration, on-policy versus off-policy learning, and the
  depth of the target. Learning curves are the reward per timestep averaged over
  repetitions and smoothed with a Savitzky-Golay filter of order 1; bands are 95%
  confidence intervals across repetitions, and the dashed line is the optimal
  policy's average reward per timestep from dynamic programming.
seed: 20240201

environments:
  windy:
    kind: windy_gridworld   # the course's defaults; every number is a parameter

defaults:
  environment: windy
  algorithm: { kind: q_learning, learning_rate: 0.25, gamma: 1.0 }
  policy: { kind: epsilon_greedy, epsilon: 0.05 }
  timesteps: 50000
  repetitions: 50

report:
  smoothing: { method: savitzky_golay, window: 1001, order: 1 }
  final_fraction: 0.1
  points: 400

experiments:
  - id: dynamic_programming
    title: "1. Dynamic programming: Q-value iteration"
    description: |
      Full sweeps of `Q(s,a) <- sum_s' p(s'|s,a) (r(s,a,s') + gamma max_a' Q(s',a'))`
      over the exact model until the largest change in a sweep is below 0.001.
      The Q-table is shown at the first, a middle and the final sweep.
    algorithm: { kind: q_value_iteration, threshold: 0.001, gamma: 1.0 }

  - id: exploration
    title: "2. Exploration: epsilon-greedy versus softmax"
    description: |
      Q-learning (alpha 0.25) with epsilon-greedy exploration (epsilon 0.01, 0.05,
      0.2) and softmax exploration (tau 0.01, 0.1, 1.0), with 2 and with 50
      repetitions: the 2-repetition panel shows how noisy a single run is.
    grid:
      - policy.kind: [epsilon_greedy]
        policy.epsilon: [0.01, 0.05, 0.2]
        repetitions: [2, 50]
      - policy.kind: [softmax]
        policy.tau: [0.01, 0.1, 1.0]
        repetitions: [2, 50]
    figures:
      - title: "Exploration: Q-learning with epsilon-greedy and softmax"
        facet: repetitions
      - title: "Sensitivity to epsilon (epsilon-greedy)"
        sensitivity: policy.epsilon
      - title: "Sensitivity to tau (softmax)"
        sensitivity: policy.tau

  - id: on_off_policy
    title: "3. On-policy versus off-policy: SARSA and Q-learning"
    description: |
      Q-learning (off-policy) and SARSA (on-policy) with epsilon-greedy exploration
      (epsilon 0.05) at three learning rates.
    grid:
      algorithm.kind: [q_learning, sarsa]
      algorithm.learning_rate: [0.05, 0.2, 0.4]
    # Tune, then evaluate: the best of the six by its final mean, rerun on 100 fresh
    # repetitions (new seeds), so its reported value is free of the selection's optimism.
    evaluate: { select_by: final_mean, repetitions: 100 }
    figures:
      - title: "Q-learning versus SARSA"
        facet: algorithm.learning_rate
      - title: "Sensitivity to the learning rate"
        sensitivity: algorithm.learning_rate
      - title: "Greedy policies learned at learning rate 0.2"
        learned_policy: true
        filter: { algorithm.learning_rate: 0.2 }

  - id: depth
    title: "4. Depth of the target: n-step Q-learning and Monte Carlo"
    description: |
      n-step Q-learning (n = 1, 3, 5, 10, 20, 100) and Monte Carlo (no bootstrap)
      with episode-wise updates, alpha 0.25 and epsilon-greedy exploration
      (epsilon 0.05), for maximum episode lengths T = 100, 500, 1000, 2000, 5000.
    grid:
      - algorithm.kind: [n_step_q_learning]
        algorithm.n: [1, 3, 5, 10, 20, 100]
        max_episode_length: [100, 500, 1000, 2000, 5000]
      - algorithm.kind: [monte_carlo]
        max_episode_length: [100, 500, 1000, 2000, 5000]
    figures:
      - title: "Depth of the target, one panel per maximum episode length T"
        facet: max_episode_length
      - title: "n-step Q-learning versus Monte Carlo at T = 1000"
        filter: { max_episode_length: 1000 }
      - title: "Sensitivity to the depth n, one line per maximum episode length T"
        sensitivity: algorithm.n
      - title: "Sensitivity to the maximum episode length T"
        sensitivity: max_episode_length

# Grading checks: evaluated after the run, shown in the report; a failing one makes
# `rlsuite run` exit 1.
checks:
  - name: "Q-value iteration converges in fewer than 100 sweeps"
    experiment: dynamic_programming
    metric: sweeps
    below: 100
  - name: "The greedy rollouts' average reward per step agrees with the exact optimum"
    experiment: dynamic_programming
    rollouts_agree: true
  - name: "Q-learning with epsilon 0.05 ends above 0.3 reward per step (95% CI's lower end, 50 repetitions)"
    experiment: exploration
    config: { policy.kind: epsilon_greedy, policy.epsilon: 0.05, repetitions: 50 }
    metric: final_ci95_low
    above: 0.3
  - name: "Q-learning with softmax tau 1.0 stays below the DP optimum"
    experiment: exploration
    config: { policy.kind: softmax, policy.tau: 1.0, repetitions: 50 }
    metric: gap_to_optimum
    above: 0
  - name: "SARSA with alpha 0.4 beats alpha 0.05 over the whole budget (p < 0.05)"
    experiment: on_off_policy
    config: { algorithm.kind: sarsa, algorithm.learning_rate: 0.4 }
    metric: auc_mean
    beats: { algorithm.kind: sarsa, algorithm.learning_rate: 0.05 }
    significance: 0.05
  - name: "The on/off-policy configuration selected by tuning ends above 0.5 reward per step on its fresh repetitions (95% CI's lower end)"
    experiment: on_off_policy
    stage: evaluation
    metric: final_ci95_low
    above: 0.5
  - name: "1-step targets beat Monte Carlo at T = 1000 (p < 0.05)"
    experiment: depth
    config: { algorithm.kind: n_step_q_learning, algorithm.n: 1, max_episode_length: 1000 }
    metric: auc_mean
    beats: { algorithm.kind: monte_carlo, max_episode_length: 1000 }
    significance: 0.05
