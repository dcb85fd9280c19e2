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
  repetitions: 4

report:
  smoothing: { method: savitzky_golay, window: 101, order: 1 }
  points: 20
  statistics: { interval: bootstrap, bootstrap: bca, resamples: 1000 }

experiments:
  - id: dp
    title: "Dynamic programming"
    algorithm: { kind: q_value_iteration, gamma: 0.95, snapshots: last }

  - id: td
    title: "Q-learning and SARSA"
    description: "Two learners, two learning rates."
    algorithm: { kind: q_learning, gamma: 0.95 }
    timesteps: 2000
    grid:
      algorithm.kind: [q_learning, sarsa]
      algorithm.learning_rate: [0.1, 0.5]
    figures:
      - facet: algorithm.learning_rate
      - sensitivity: algorithm.learning_rate
      - title: "Greedy policies learned at alpha 0.5"
        learned_policy: true
        filter: { algorithm.learning_rate: 0.5 }

  - id: episodic
    title: "Episode budget: return per episode"
    algorithm: { kind: q_learning, gamma: 0.95, learning_rate: 0.5 }
    episodes: 30
    max_episode_length: 50
    grid:
      algorithm.kind: [q_learning, sarsa]
    smoothing: { method: moving_average, window: 5 }
    figures:
      - metric: return
      - title: "Performance profile of the return per episode"
        performance_profile: true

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
  - name: "SARSA collects more reward per episode than Q-learning (fails: Q-learning is ahead here)"
    experiment: episodic
    config: { algorithm.kind: sarsa }
    metric: return_mean
    beats: { algorithm.kind: q_learning }
    significance: 0.05
  - name: "SARSA's mean episode length is below 50 steps"
    experiment: episodic
    config: { algorithm.kind: sarsa }
    metric: episode_length_mean
    below: 50
    significance: 0.05
  - name: "Q-learning's greedy policy at alpha 0.5 earns the DP optimum in every repetition"
    experiment: td
    config: { algorithm.kind: q_learning, algorithm.learning_rate: 0.5 }
    metric: greedy_optimal
    above: 0.99
