# expect: experiments[0].grid[1].policy.epsilon[0]: unknown key `epsilon`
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
    grid:
      - policy.kind: [epsilon_greedy]
        policy.epsilon: [0.1]
      - policy.kind: [softmax]
        policy.epsilon: [0.1]  #!
