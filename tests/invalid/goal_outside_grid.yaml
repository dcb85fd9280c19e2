# expect: environments.windy.goals[1].at
name: broken
seed: 1
environments:
  windy:
    kind: windy_gridworld
    goals:
      - {at: [7, 3], reward: 35}
      - {at: [7, 9], reward: 10}  #!
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_value_iteration}
