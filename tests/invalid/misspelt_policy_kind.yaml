# expect: unknown kind `epsilon_gredy` (did you mean `epsilon_greedy`?)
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
    policy: {kind: epsilon_gredy, epsilon: 0.1}  #!
