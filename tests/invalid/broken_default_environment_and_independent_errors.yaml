# expect: defaults.environment: expected a string, found the number 3
# expect: experiments[0].grid.policy.epsilon[1]: must be a probability in [0, 1], found 1.5
# expect: experiments[1].algorithm.gamma: must be in [0, 1], found 2
# absent: no environment
# errors: 3
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: 3 #!
  algorithm: {kind: q_learning, learning_rate: 0.5}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 1000
  repetitions: 2
experiments:
  - id: learn
    grid:
      policy.epsilon: [0.01, 1.5]
  - id: other
    algorithm: {kind: q_learning, learning_rate: 0.5, gamma: 2}
