# expect: report.smoothing.window: expected an odd window, found 100
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
report:
  smoothing: {method: savitzky_golay, window: 100, order: 1}  #!
experiments:
  - id: a
    algorithm: {kind: q_value_iteration}
