# expect: environments.windy.kind: unknown kind `windy_grid` (did you mean `windy_gridworld`?)
name: broken
seed: 1
environments:
  windy:
    kind: windy_grid  #!
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_value_iteration}
