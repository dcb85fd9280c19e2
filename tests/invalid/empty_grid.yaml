# expect: experiments[0].grid: expected at least one mapping of parameter lists, found an empty list
name: broken
seed: 1
environments: {windy: {kind: windy_gridworld}}
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_value_iteration}
    grid: []  #!
