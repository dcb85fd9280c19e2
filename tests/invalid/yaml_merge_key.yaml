# expect: YAML merge keys (`<<`) are not supported
name: broken
seed: 1
base: &base {kind: windy_gridworld}
environments:
  windy:
    <<: *base
experiments:
  - {id: a, environment: windy, algorithm: {kind: q_value_iteration}}
