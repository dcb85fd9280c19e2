# yaml-language-server: $schema=../../suites/schema.json
#
# Repetitions decided by the evidence on the 10-armed testbed (tests/it/adaptive.rs):
# three epsilon-greedy methods on shared problems (paired), 20 repetitions at first,
# 20 more at a time while a pair is undecided, at most 400.
name: adaptive
seed: 5
environments:
  testbed:
    kind: bandit
    arms: 10
    seed: 77
    per_repetition: true
defaults:
  environment: testbed
  algorithm: { kind: q_learning, learning_rate: sample_average, gamma: 1.0 }
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  timesteps: 500
report:
  smoothing: { method: none }
  points: 50
experiments:
  - id: testbed
    adaptive: { min: 20, max: 400, batch: 20, alpha: 0.05, metric: auc_mean }
    grid:
      policy.epsilon: [0.0, 0.01, 0.1]
