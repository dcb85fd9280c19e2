# expect: experiments[0].grid.lerning_rate: unknown parameter `lerning_rate`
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
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
    grid:
      lerning_rate: [0.1]  #!
