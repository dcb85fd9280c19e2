# expect: checks[0].experiment: unknown experiment `dp2` (did you mean `dp`?)
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
experiments:
  - id: dp
    algorithm: {kind: q_value_iteration}
checks:
  - {name: converges, experiment: dp2, metric: sweeps, below: 100}  #!
