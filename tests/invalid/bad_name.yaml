# expect: name: expected letters, digits
name: my suite  #!
seed: 1
environments: {windy: {kind: windy_gridworld}}
experiments:
  - {id: a, environment: windy, algorithm: {kind: q_value_iteration}}
