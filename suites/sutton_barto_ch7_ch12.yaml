# yaml-language-server: $schema=schema.json
#
# Sutton & Barto (2nd edition): prediction on the random walks (Example 6.2, Figure 6.2,
# Figure 7.2, Figures 12.3, 12.6 and 12.8) and eligibility traces for control.
name: sutton_barto_ch7_ch12
title: "Sutton & Barto, chapters 6, 7 and 12: prediction and eligibility traces"
description: |
  Prediction experiments estimate the state values of the random walk's own policy (50%
  left, 50% right) and are scored by the RMS error of the estimates against the true
  values, solved exactly from the model, over the non-terminal states, unweighted,
  after every episode (see docs/src/prediction.md). Lower is better: rankings put the lowest
  error first.
seed: 712

environments:
  walk5:
    # Example 6.2: states A..E, start at C, +1 on the right end, 0 on the left
    kind: random_walk
    states: 5
  walk19:
    # Example 7.1: 19 states, -1 on the left end, +1 on the right
    kind: random_walk
    states: 19
    left_reward: -1
  windy:
    kind: windy_gridworld

defaults:
  repetitions: 100
  max_episode_length: 1000

report:
  smoothing: { method: none }
  points: 200

experiments:
  - id: example_6_2
    title: "Example 6.2: TD(0) against constant-alpha Monte Carlo on the 5-state walk"
    description: |
      Values start at 0.5; 100 episodes, 100 repetitions. The book's right panel: TD
      ends below MC for each of the book's step sizes.
    environment: walk5
    algorithm: { kind: td0, alpha: 0.1, initial_value: 0.5 }
    episodes: 100
    grid:
      - { algorithm.kind: [td0], algorithm.alpha: [0.05, 0.1, 0.15] }
      - { algorithm.kind: [mc_prediction], algorithm.alpha: [0.01, 0.02, 0.03, 0.04] }
    figures:
      - title: "RMS error against episodes, averaged over states (Example 6.2, right)"
        metric: rms_error

  - id: figure_6_2
    title: "Figure 6.2: batch TD(0) against batch Monte Carlo"
    description: |
      After each episode, every episode seen so far is presented again until the values
      converge (alpha 0.001). Batch TD converges to the certainty-equivalence estimate
      and stays below batch MC.
    environment: walk5
    algorithm: { kind: td0, alpha: 0.001, initial_value: 0.5, batch: true }
    episodes: 100
    repetitions: 50
    grid:
      algorithm.kind: [td0, mc_prediction]
    figures:
      - title: "Batch training: RMS error against episodes (Figure 6.2)"
        metric: rms_error

  - id: figure_7_2
    title: "Figure 7.2: n-step TD on the 19-state walk"
    description: |
      The RMS error averaged over the first 10 episodes, against alpha, one line per n.
      Intermediate n learn fastest. 50 repetitions (the book: 100) here and in the
      chapter-12 sweeps keep the suite within the default limit of 20 000 runs.
    environment: walk19
    algorithm: { kind: n_step_td, n: 1, alpha: 0.1 }
    episodes: 10
    repetitions: 50
    rms_episodes: [1, 10]
    grid:
      algorithm.n: [1, 2, 4, 8, 16, 32, 64, 128, 256, 512]
      algorithm.alpha: [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    figures:
      - title: "Average RMS error over the first 10 episodes (Figure 7.2)"
        sensitivity: algorithm.alpha
        log_scale: false

  # Figures 12.3, 12.6 and 12.8: the same sweep for three algorithms, alpha's range
  # depending on lambda (one grid mapping per range; the union is swept).
  - id: figure_12_3
    title: "Figure 12.3: the offline lambda-return algorithm on the 19-state walk"
    environment: walk19
    algorithm: { kind: offline_lambda_return, lambda: 0, alpha: 0.1 }
    episodes: 10
    repetitions: 50
    rms_episodes: [1, 10]
    grid: &lambda_grid
      - { algorithm.lambda: [0, 0.4], algorithm.alpha: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0] }
      - { algorithm.lambda: [0.8], algorithm.alpha: [0.09, 0.18, 0.27, 0.36, 0.45, 0.54, 0.63, 0.72, 0.81, 0.9] }
      - { algorithm.lambda: [0.9], algorithm.alpha: [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5] }
      - { algorithm.lambda: [0.95], algorithm.alpha: [0.03, 0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24, 0.27, 0.3] }
      - { algorithm.lambda: [0.975], algorithm.alpha: [0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14, 0.16, 0.18, 0.2] }
      - { algorithm.lambda: [0.99], algorithm.alpha: [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1] }
      - { algorithm.lambda: [1], algorithm.alpha: [0.004, 0.008, 0.012, 0.016, 0.02, 0.024, 0.028, 0.032, 0.036, 0.04] }
    figures:
      - title: "Offline lambda-return: average RMS error over the first 10 episodes (Figure 12.3)"
        sensitivity: algorithm.alpha
        log_scale: false

  - id: figure_12_6
    title: "Figure 12.6: TD(lambda) with accumulating traces on the 19-state walk"
    environment: walk19
    algorithm: { kind: td_lambda, lambda: 0, alpha: 0.1 }
    episodes: 10
    repetitions: 50
    rms_episodes: [1, 10]
    grid: *lambda_grid
    figures:
      - title: "TD(lambda): average RMS error over the first 10 episodes (Figure 12.6)"
        sensitivity: algorithm.alpha
        log_scale: false

  - id: figure_12_8
    title: "Figure 12.8: true online TD(lambda) on the 19-state walk"
    environment: walk19
    algorithm: { kind: true_online_td_lambda, lambda: 0, alpha: 0.1 }
    episodes: 10
    repetitions: 50
    rms_episodes: [1, 10]
    grid: *lambda_grid
    figures:
      - title: "True online TD(lambda): average RMS error over the first 10 episodes (Figure 12.8)"
        sensitivity: algorithm.alpha
        log_scale: false

  - id: windy_traces
    title: "Eligibility traces for control on the course's windy gridworld"
    description: |
      Sarsa(lambda) with accumulating, replacing and dutch traces and Watkins's
      Q(lambda), lambda 0.9, beside n-step Q-learning (n = 5) and SARSA; epsilon-greedy
      (0.1), alpha 0.25, 20 000 steps, 20 repetitions.
    environment: windy
    policy: { kind: epsilon_greedy, epsilon: 0.1 }
    timesteps: 20000
    max_episode_length: null
    repetitions: 20
    smoothing: { method: savitzky_golay, window: 2001, order: 1 }
    algorithm: { kind: sarsa_lambda, learning_rate: 0.25, gamma: 1.0, lambda: 0.9 }
    grid:
      - { algorithm.kind: [sarsa_lambda], algorithm.trace: [accumulating, replacing, dutch] }
      - { algorithm.kind: [q_lambda] }
      - { algorithm.kind: [n_step_q_learning], algorithm.n: [5] }
      - { algorithm.kind: [sarsa] }

checks:
  - name: "Example 6.2: TD(0) with alpha 0.05 ends below MC with alpha 0.01"
    experiment: example_6_2
    config: { algorithm.kind: td0, algorithm.alpha: 0.05 }
    metric: rms_error_final
    beats: { algorithm.kind: mc_prediction, algorithm.alpha: 0.01 }
  - name: "Example 6.2: TD(0) with alpha 0.05 ends below MC with alpha 0.04"
    experiment: example_6_2
    config: { algorithm.kind: td0, algorithm.alpha: 0.05 }
    metric: rms_error_final
    beats: { algorithm.kind: mc_prediction, algorithm.alpha: 0.04 }
  - name: "Figure 6.2: batch TD(0) has a lower RMS error than batch MC (p < 0.01)"
    experiment: figure_6_2
    config: { algorithm.kind: td0 }
    metric: rms_error_mean
    beats: { algorithm.kind: mc_prediction }
    significance: 0.01
  - name: "Figure 7.2: n = 4 at its best alpha (0.4) beats n = 1 at its best (0.8), p < 0.01"
    experiment: figure_7_2
    config: { algorithm.n: 4, algorithm.alpha: 0.4 }
    metric: rms_error_mean
    beats: { algorithm.n: 1, algorithm.alpha: 0.8 }
    significance: 0.01
