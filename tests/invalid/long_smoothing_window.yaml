# expect: experiments[0].smoothing.window: the smoothing window (2001) is longer than the experiment's budget of 1000 timesteps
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
    smoothing: {window: 2001}  #!
