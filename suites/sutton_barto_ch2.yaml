# yaml-language-server: $schema=schema.json
#
# Sutton & Barto (2nd edition), chapter 2: the 10-armed testbed (Figure 2.2).
name: sutton_barto_ch2
title: "Sutton & Barto, chapter 2: the 10-armed testbed"
description: |
  Figure 2.2: epsilon-greedy action-value methods with sample-average estimates on the
  10-armed testbed. Each of the 2000 repetitions is its own bandit problem, drawn from
  the environment's seed and the repetition index: the arms' means from N(0, 1), rewards
  N(mean, 1). Action values start at 0 and ties are broken uniformly. The greedy method
  (epsilon 0) gets stuck with a suboptimal arm and takes the optimal action only about
  a third of the time; epsilon 0.1 explores more and finds the optimal arm sooner,
  epsilon 0.01 more slowly but eventually does better.
seed: 2

environments:
  testbed:
    kind: bandit
    arms: 10
    mean_of_means: 0.0
    sd_of_means: 1.0
    reward_sd: 1.0
    seed: 2022
    per_repetition: true

defaults:
  environment: testbed
  # a bandit episode is one step: the target is the reward, and `sample_average` makes
  # each estimate the mean of the arm's rewards so far (alpha = 1 / N(a))
  algorithm: { kind: q_learning, learning_rate: sample_average, gamma: 1.0 }
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  timesteps: 1000
  repetitions: 2000

report:
  smoothing: { method: none }
  points: 200

experiments:
  - id: testbed
    title: "Figure 2.2: epsilon-greedy on the 10-armed testbed"
    description: |
      Average reward and the fraction of problems in which the optimal arm is pulled,
      at each of the first 1000 steps, over the 2000 problems.
    grid:
      policy.epsilon: [0.0, 0.01, 0.1]
    indicators:
      - { name: optimal_action, kind: optimal_action }
    figures:
      - title: "Average reward (Figure 2.2, top)"
        metric: reward
      - title: "% Optimal action (Figure 2.2, bottom)"
        metric: indicator
        indicator: optimal_action

  - id: testbed_adaptive
    title: "Figure 2.2's comparison with repetitions decided by the evidence"
    description: |
      The same three methods, but instead of a fixed 2000 problems each, 50 at first and
      50 more at a time while a pair is undecided, at most 2000. Every configuration runs
      on the same problems (repetition r is problem r), so each pair is compared with the
      paired t-test on the average reward over all 1000 steps; the error rate over every
      pair and look is at most 5%.
    adaptive: { min: 50, max: 2000, batch: 50, alpha: 0.05, metric: auc_mean }
    grid:
      policy.epsilon: [0.0, 0.01, 0.1]

checks:
  - name: "epsilon 0.1 collects more reward than the greedy method"
    experiment: testbed
    config: { policy.epsilon: 0.1 }
    metric: auc_mean
    beats: { policy.epsilon: 0.0 }
  - name: "epsilon 0.01 collects more reward than the greedy method over the last 100 steps"
    experiment: testbed
    config: { policy.epsilon: 0.01 }
    metric: final_mean
    beats: { policy.epsilon: 0.0 }
