# yaml-language-server: $schema=schema.json
#
# Assignment 1's on/off-policy experiment with agents written in Python: the example
# Q-learning and SARSA agents of agents/ (swap in your own file). Run it with
# `cargo run -- run suites/assignment1_external.yaml`.
name: assignment1_external
title: "Assignment 1 with your own agents: on-policy versus off-policy"
description: |
  The course's Stochastic Windy Gridworld with agents that are Python programs
  speaking rlsuite's agent protocol (docs/src/agent-protocol.md): each agent chooses its
  own actions (epsilon-greedy, epsilon 0.05); rlsuite owns the environment, the
  budget, the seeds and the metrics, exactly as for the built-in learners.
seed: 20240201

environments:
  windy:
    kind: windy_gridworld

defaults:
  environment: windy
  timesteps: 50000
  repetitions: 50

report:
  smoothing: { method: savitzky_golay, window: 1001, order: 1 }
  final_fraction: 0.1
  points: 400

experiments:
  - id: dynamic_programming
    title: "The optimum your agents are measured against"
    description: |
      Q-value iteration on the same environment: its greedy policy's exact average
      reward per timestep is the DP optimum of the gap columns and the learned-policy
      table.
    algorithm: { kind: q_value_iteration, gamma: 1.0, threshold: 0.001 }

  - id: on_off_policy
    title: "On-policy versus off-policy: your SARSA and Q-learning agents"
    description: |
      The example agents agents/q_learning.py (off-policy) and agents/sarsa.py
      (on-policy), epsilon-greedy with epsilon 0.05, at three learning rates.
    algorithm:
      kind: external
      command: [python3, ../agents/q_learning.py]
      params: { epsilon: 0.05, learning_rate: 0.25, gamma: 1.0 }
    grid:
      algorithm.command:
        - [python3, ../agents/q_learning.py]
        - [python3, ../agents/sarsa.py]
      algorithm.params.learning_rate: [0.05, 0.2, 0.4]
    figures:
      - title: "Q-learning versus SARSA (Python agents)"
        facet: algorithm.params.learning_rate
      - title: "Greedy policies your agents learned at learning rate 0.2"
        learned_policy: true
        filter: { algorithm.params.learning_rate: 0.2 }

checks:
  - name: "every agent learns to reach the goal at learning rate 0.2"
    experiment: on_off_policy
    config: { algorithm.params.learning_rate: 0.2 }
    metric: final_mean
    above: 0.0
  - name: "every agent's greedy policy reaches the goal in at least 80% of repetitions at learning rate 0.2"
    experiment: on_off_policy
    config: { algorithm.params.learning_rate: 0.2 }
    metric: greedy_terminating
    above: 0.8
