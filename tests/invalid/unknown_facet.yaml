# expect: experiments[0].figures[0].facet: unknown facet parameter `repetition`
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
    grid: {repetitions: [1, 2]}
    figures: [{facet: repetition}]  #!
