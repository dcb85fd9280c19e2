# expect: experiments[0].algorithm.lerning_rate: unknown key `lerning_rate` (did you mean `learning_rate`?)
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
    algorithm: {kind: q_learning, lerning_rate: 0.1}  #!
    policy: {kind: greedy}
