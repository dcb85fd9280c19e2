# yaml-language-server: $schema=schema.json
#
# Gymnasium's toy-text environments (gymnasium 1.4.0) with their own state and action
# numbers: a Q-table learned here is indexed as one learned with Gymnasium, and back
# (docs/src/gymnasium.md). Run with `cargo run --release -- run suites/gymnasium_toy_text.yaml`.
name: gymnasium_toy_text
title: "Gymnasium's toy-text tasks: FrozenLake, CliffWalking, Taxi and Blackjack"
description: |
  Q-learning, SARSA, Expected SARSA and Double Q-learning on Gymnasium's FrozenLake
  (4x4 and 8x8, slippery), CliffWalking and Taxi, and Monte Carlo control on
  Blackjack, against each environment's optimum by dynamic programming on its exact
  model (the dashed line). Episodes are capped at Gymnasium's time limits (100 steps
  on FrozenLake 4x4, 200 on 8x8 and Taxi) unless an experiment sets its own.
  Learning curves are the reward per timestep averaged over repetitions; bands are 95%
  confidence intervals across repetitions.
seed: 1

environments:
  frozen_lake_4x4: { kind: frozen_lake, map_name: "4x4" }
  frozen_lake_8x8: { kind: frozen_lake, map_name: "8x8" }
  cliff_walking: { kind: cliff_walking }
  taxi: { kind: taxi }
  blackjack: { kind: blackjack, sab: true }

defaults:
  algorithm: { kind: q_learning, learning_rate: 0.1, gamma: 0.99 }
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  repetitions: 10

report:
  smoothing: { method: moving_average, window: 101 }
  points: 200

experiments:
  - id: optimum
    title: "The optima by dynamic programming"
    description: |
      Q-value iteration on each exact model (gamma 0.99; 1 on CliffWalking and
      Blackjack). FrozenLake 4x4's optimal start value with gamma 0.99 is 0.542, the
      number Gymnasium tutorials quote.
    algorithm: { kind: q_value_iteration, threshold: 0.000001, gamma: 0.99, max_sweeps: 10000 }
    grid:
      - environment: [frozen_lake_4x4, frozen_lake_8x8, taxi]
      - environment: [cliff_walking, blackjack]
        algorithm.gamma: [1.0]

  - id: frozen_lake_4x4
    title: "FrozenLake 4x4, slippery"
    environment: frozen_lake_4x4
    timesteps: 30000
    grid:
      algorithm.kind: [q_learning, sarsa, expected_sarsa, double_q_learning]
    figures:
      - title: "Reward per timestep, FrozenLake 4x4"
      - title: "Greedy policies learned on FrozenLake 4x4 (holes dark, goal marked)"
        learned_policy: true

  - id: frozen_lake_8x8
    title: "FrozenLake 8x8, slippery"
    environment: frozen_lake_8x8
    timesteps: 100000
    grid:
      algorithm.kind: [q_learning, sarsa, expected_sarsa, double_q_learning]
    figures:
      - title: "Reward per timestep, FrozenLake 8x8"
      - title: "Greedy policies learned on FrozenLake 8x8"
        learned_policy: true

  - id: cliff_walking
    title: "CliffWalking (Sutton & Barto, Example 6.6)"
    description: |
      Gymnasium registers no time limit for CliffWalking; episodes are capped at 1000
      steps here. alpha 0.5, gamma 1, epsilon 0.1, as in the book.
    environment: cliff_walking
    algorithm: { kind: q_learning, learning_rate: 0.5, gamma: 1.0 }
    episodes: 500
    max_episode_length: 1000
    grid:
      algorithm.kind: [q_learning, sarsa, expected_sarsa, double_q_learning]
    figures:
      - title: "Sum of rewards per episode, CliffWalking"
        metric: return
      - title: "Greedy policies learned on CliffWalking (cliff dark)"
        learned_policy: true

  - id: taxi
    title: "Taxi"
    description: |
      300 000 steps: by then every learner's greedy policy delivers the passenger from
      every start, within a few hundredths of the optimal return (the learned-policy
      table); at 100 000 none does yet.
    environment: taxi
    timesteps: 300000
    grid:
      algorithm.kind: [q_learning, sarsa, expected_sarsa, double_q_learning]
    figures:
      - title: "Reward per timestep, Taxi"
      - title: "Greedy policies learned on Taxi, one map per passenger and destination"
        learned_policy: true
        filter: { algorithm.kind: q_learning }

  - id: blackjack
    title: "Blackjack: Monte Carlo control against the exact optimum"
    description: |
      Every-visit Monte Carlo control with epsilon-greedy exploration (epsilon 0.1) and
      sample-average step sizes, gamma 1, under Sutton & Barto's rules (`sab`). Its
      greedy policy is evaluated exactly on the model; the optimum is Figure 5.2's.
    environment: blackjack
    algorithm: { kind: monte_carlo, learning_rate: sample_average, gamma: 1.0 }
    timesteps: 300000
    figures:
      - title: "Reward per timestep, Blackjack"
      - title: "Greedy policy learned on Blackjack (Sutton & Barto, Figure 5.2)"
        learned_policy: true
