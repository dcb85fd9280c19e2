# expect: experiments[0].algorithm.kind: unknown kind `q_lerning` (did you mean `q_learning`?)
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
    algorithm: {kind: q_lerning}  #!
    policy: {kind: greedy}
