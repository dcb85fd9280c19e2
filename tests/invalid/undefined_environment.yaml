# expect: experiments[0].environment: unknown environment `windi` (did you mean `windy`?)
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
    environment: windi  #!
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
