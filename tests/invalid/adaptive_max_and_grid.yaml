# expect: experiments[0].adaptive.max: expected `max` at least `min` (10), found 5
# expect: experiments[0].grid: an adaptive experiment's repetitions are decided by its tests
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
    adaptive: {min: 10, max: 5, batch: 5}
    grid: {policy.epsilon: [0.1, 0.2], repetitions: [3, 4]}
