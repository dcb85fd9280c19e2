# expect: environments.windy.wind_probability: expected a finite number, found NaN
name: broken
seed: 1
environments:
  windy:
    kind: windy_gridworld
    wind_probability: .nan  #!
experiments:
  - {id: a, environment: windy, algorithm: {kind: q_value_iteration}}
