# expect: experiments[0].repetitions: an adaptive experiment's repetitions are decided by its tests
# expect: experiments[0].adaptive.max: expected at most 100000 repetitions, found 100001
# errors: 2
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.5}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 500
experiments:
  - id: a
    repetitions: 4
    adaptive: {min: 2, max: 100001, batch: 1}
    grid: {policy.epsilon: [0.1, 0.2]}
