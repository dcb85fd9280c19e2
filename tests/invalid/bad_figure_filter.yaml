# expect: experiments[0].figures[0].filter.algorithm.learnin_rate: unknown parameter `algorithm.learnin_rate` (did you mean `algorithm.learning_rate`?)
# expect: experiments[0].figures[1].filter.algorithm.learning_rate: no configuration has `algorithm.learning_rate` = 0.3; its values are 0.1, 0.2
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
    grid: {algorithm.learning_rate: [0.1, 0.2]}
    figures:
      - filter: {algorithm.learnin_rate: 0.1}  #!
      - filter: {algorithm.learning_rate: 0.3}
