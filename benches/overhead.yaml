# The overhead benchmark (benches/pipeline.rs): one Q-learning configuration, 1000
# repetitions x 50 000 steps, the same learner, policy and episode cap as the
# `steps/q_learning/epsilon_greedy` benchmark of benches/steps.rs.
name: overhead
title: "Overhead: Q-learning, 1000 repetitions x 50 000 steps"
seed: 1
environments:
  windy:
    kind: windy_gridworld
defaults:
  environment: windy
  algorithm: { kind: q_learning, learning_rate: 0.25, gamma: 1.0 }
  policy: { kind: epsilon_greedy, epsilon: 0.05 }
  timesteps: 50000
  max_episode_length: 1000
  repetitions: 1000
report:
  smoothing: { method: savitzky_golay, window: 1001, order: 1 }
  points: 400
experiments:
  - id: q
    title: "Q-learning"
