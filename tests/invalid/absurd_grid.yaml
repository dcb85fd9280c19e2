# expect: --allow-large
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
experiments:
  - id: a
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
    repetitions: 2000
    grid:
      algorithm.learning_rate: [0.1, 0.2, 0.3, 0.4, 0.5]
      algorithm.gamma: [0.9, 0.95, 0.99, 1.0]
      policy.kind: [greedy]
