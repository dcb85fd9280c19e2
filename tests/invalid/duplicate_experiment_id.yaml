# expect: experiments[1].id: duplicate experiment id `a`
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
experiments:
  - id: a
    algorithm: {kind: q_value_iteration}
  - id: a  #!
    algorithm: {kind: q_value_iteration}
