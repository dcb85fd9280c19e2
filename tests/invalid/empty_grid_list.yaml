# expect: experiments[0].grid.algorithm.learning_rate: expected a non-empty list of values, found an empty list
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
    grid:
      algorithm.learning_rate: []  #!
