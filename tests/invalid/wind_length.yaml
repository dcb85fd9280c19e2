# expect: environments.windy.wind
# expect: 3
name: broken
seed: 1
environments:
  windy:
    kind: windy_gridworld
    wind: [0, 1, 2]  #!
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_value_iteration}
