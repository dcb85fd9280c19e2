# expect: unknown key `experimentz` (did you mean `experiments`?)
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
experimentz:  #!
  - id: a
