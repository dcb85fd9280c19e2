# expect: experiments[0].algorithm.lerning_rate: unknown key `lerning_rate` (did you mean `learning_rate`?)
# expect: experiments[0].grid[0].policy.epsilon[1]: must be a probability in [0, 1], found 1.5
# expect: experiments[1].timestep: unknown key `timestep` (did you mean `timesteps`?)
# absent: no budget
# errors: 3
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  policy: {kind: epsilon_greedy, epsilon: 0.05}
experiments:
  - id: learn
    timesteps: 1000
    algorithm: {kind: q_learning, lerning_rate: 0.1} #!
    grid:
      - policy.kind: [epsilon_greedy]
        policy.epsilon: [0.01, 1.5]
  - id: other
    algorithm: {kind: sarsa}
    timestep: 1000
