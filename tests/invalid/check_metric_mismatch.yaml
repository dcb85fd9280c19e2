# expect: checks[0].metric: `sweeps` is a Q-value iteration metric, but `Q-learning, greedy` learns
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
checks:
  - {name: x, experiment: a, metric: sweeps, below: 10}
