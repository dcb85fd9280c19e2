# expect: defaults.policy.epsilonn: unknown key `epsilonn` (did you mean `epsilon`?)
# expect: experiments[0].grid.algorithm.learning_rate[1]: must be in (0, 1], found 1.5
# expect: experiments[1].timesteps: expected a budget of at least 1, found 0
# absent: behaviour policy
# absent: no policy
# errors: 3
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.5}
  policy: {kind: epsilon_greedy, epsilonn: 0.1} #!
  timesteps: 1000
  repetitions: 2
experiments:
  - id: learn
    grid:
      algorithm.learning_rate: [0.1, 1.5]
  - id: other
    timesteps: 0
