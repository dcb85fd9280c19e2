# expect: checks[0].config.poicy.kind: unknown parameter `poicy.kind` (did you mean `policy.kind`?)
# expect: checks[1].config.algorithm.kind: no configuration has algorithm.kind = expected_sarsa; the experiment has q_learning, sarsa
# expect: checks[2].config.policy.epsilon: expected a number (the experiment has 0.05, 0.1), found the string "0.05"
# expect: checks[3].config: selects 2 configurations of experiment `learn`, expected exactly one; add one of policy.epsilon to tell them apart
# expect: checks[4]: no `config` given: selects 4 configurations
# errors: 5
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.25, gamma: 1.0}
  policy: {kind: epsilon_greedy, epsilon: 0.05}
  timesteps: 1000
  repetitions: 2
experiments:
  - id: learn
    grid:
      algorithm.kind: [q_learning, sarsa]
      policy.epsilon: [0.05, 0.1]
checks:
  - name: misspelt parameter
    experiment: learn
    config: {poicy.kind: epsilon_greedy, algorithm.kind: sarsa} #!
    metric: final_mean
    above: -10
  - name: value not in the grid
    experiment: learn
    config: {algorithm.kind: expected_sarsa, policy.epsilon: 0.05}
    metric: final_mean
    above: -10
  - name: a string for a number
    experiment: learn
    config: {algorithm.kind: sarsa, policy.epsilon: "0.05"}
    metric: final_mean
    above: -10
  - name: too few parameters
    experiment: learn
    config: {algorithm.kind: sarsa}
    metric: final_mean
    above: -10
  - name: no selector
    experiment: learn
    metric: final_mean
    above: -10
