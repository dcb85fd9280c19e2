# expect: defaults.algorithm.learning_rate
# expect: -0.1
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
  algorithm: {kind: q_learning, learning_rate: -0.1}  #!
experiments:
  - id: a
    policy: {kind: greedy}
