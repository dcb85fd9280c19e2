# expect: environments.big.width: a 100000 x 100000 grid has 10000000000 states; tabular environments have at most 1000000
name: broken
seed: 1
environments:
  big: {kind: windy_gridworld, width: 100000, height: 100000}  #!
experiments:
  - id: a
    environment: big
    algorithm: {kind: q_value_iteration}
