# expect: experiments[0].algorithm.gamma
# expect: 1.5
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
    algorithm: {kind: sarsa, gamma: 1.5}
    policy: {kind: greedy}
