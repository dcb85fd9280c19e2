# expect: experiments[0].grid
# expect: expected a list, found the number 0.1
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
      algorithm.learning_rate: 0.1  #!
