# expect: experiments[0].adaptive.min: expected at least 2 repetitions before the first test, found 1
# expect: experiments[0].adaptive.alpha: expected an error rate strictly between 0 and 1, found 1.5
# expect: experiments[0].adaptive.batch: expected at least 1 repetition per batch, found 0
# errors: 3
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
    adaptive: {min: 1, max: 10, batch: 0, alpha: 1.5}
    grid: {policy.epsilon: [0.1, 0.2]}
