# expect: experiments[0].grid.policy.epsilon[1]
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
    algorithm: {kind: q_learning}
    policy: {kind: epsilon_greedy, epsilon: 0.1}
    grid:
      policy.epsilon: [0.1, 1.5]  #!
