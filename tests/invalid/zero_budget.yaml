# expect: experiments[0].timesteps: expected a budget of at least 1, found 0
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
    timesteps: 0  #!
    policy: {kind: greedy}
