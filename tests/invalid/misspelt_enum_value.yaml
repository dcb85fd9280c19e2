# expect: environments.windy.moves: unknown value `kings` (did you mean `king`?); expected one of standard, king, king_with_stay
name: broken
seed: 1
environments:
  windy:
    kind: windy_gridworld
    moves: kings  #!
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_value_iteration}
