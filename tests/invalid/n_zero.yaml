# expect: experiments[0].grid.algorithm.n[0]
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
    algorithm: {kind: n_step_q_learning}
    policy: {kind: greedy}
    grid:
      algorithm.n: [0, 3]  #!
