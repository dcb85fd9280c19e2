# expect: experiments[0].policy: Q-value iteration takes no policy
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
    policy: {kind: greedy}  #!
