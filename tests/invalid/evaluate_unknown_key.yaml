# expect: experiments[0].evaluate.repetitons: unknown key `repetitons` (did you mean `repetitions`?)
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 1000
  repetitions: 2
experiments:
  - id: a
    grid:
      algorithm.learning_rate: [0.1, 0.2]
    evaluate: {select_by: final_mean, repetitons: 10} #!
