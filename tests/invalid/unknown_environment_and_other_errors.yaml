# expect: experiments[0].environment: unknown environment `windyy`
# expect: experiments[0].algorithm.learning_rate: must be in (0, 1], found 2.5
# absent: selects
# errors: 2
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  policy: {kind: epsilon_greedy, epsilon: 0.05}
  timesteps: 1000
experiments:
  - id: learn
    environment: windyy #!
    algorithm: {kind: q_learning, learning_rate: 2.5}
checks:
  - name: learns
    experiment: learn
    metric: final_mean
    above: -10
