# expect: unknown environment `windyy` (did you mean `windy`?)
# absent: selects
# absent: no environment
# errors: 1
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windyy #!
  algorithm: {kind: q_learning, learning_rate: 0.25, gamma: 1.0}
  policy: {kind: epsilon_greedy, epsilon: 0.05}
  timesteps: 1000
  repetitions: 2
experiments:
  - id: dynamic_programming
    algorithm: {kind: q_value_iteration, threshold: 0.001}
  - id: learn
    grid:
      policy.epsilon: [0.05, 0.1]
checks:
  - name: Q-value iteration converges
    experiment: dynamic_programming
    metric: sweeps
    below: 100
  - name: more exploration is better
    experiment: learn
    config: {policy.epsilon: 0.1}
    metric: final_mean
    beats: {policy.epsilon: 0.05}
