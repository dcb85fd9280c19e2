# expect: defaults.timestep: unknown key `timestep` (did you mean `timesteps`?)
# expect: experiments[0].policy.epsilon: must be a probability in [0, 1], found 1.5
# expect: environments.small.wind: needs one entry per column
# expect: checks[0].experiment: unknown experiment `learnn` (did you mean `learn`?)
# absent: no budget
# errors: 4
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
  small: {kind: windy_gridworld, wind: [0, 1]} #!
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.25, gamma: 1.0}
  timestep: 1000
  repetitions: 2
experiments:
  - id: learn
    policy: {kind: epsilon_greedy, epsilon: 1.5}
checks:
  - name: learns
    experiment: learnn
    metric: final_mean
    above: -10
