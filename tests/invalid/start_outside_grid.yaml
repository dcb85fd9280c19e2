# expect: environments.windy.start
# expect: [12, 3]
name: broken
seed: 1
environments:
  windy:
    kind: windy_gridworld
    start: [12, 3]  #!
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_value_iteration}
