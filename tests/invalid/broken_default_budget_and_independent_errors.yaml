# expect: defaults.timesteps: expected
# expect: experiments[0].grid.policy.epsilon[0]: must be a probability in [0, 1], found 2
# expect: experiments[1].grid.algorithm.learning_rate[0]: must be in (0, 1], found 0
# absent: no budget
# errors: 3
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.5}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: many #!
  repetitions: 2
experiments:
  - id: learn
    grid:
      policy.epsilon: [2, 0.1]
  - id: other
    grid:
      algorithm.learning_rate: [0, 0.5]
