# expect: defaults.algorithm.lerning_rate: unknown key `lerning_rate` (did you mean `learning_rate`?)
# expect: experiments[0].grid.policy.epsilon[1]: must be a probability in [0, 1], found 1.5
# expect: experiments[1].policy.epsilon: must be a probability in [0, 1], found -0.5
# absent: no algorithm
# absent: no budget
# absent: behaviour policy
# errors: 3
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, lerning_rate: 0.5} #!
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 1000
  repetitions: 2
experiments:
  - id: learn
    grid:
      policy.epsilon: [0.01, 1.5, 0.2]
  - id: other
    policy: {kind: epsilon_greedy, epsilon: -0.5}
