# yaml-language-server: $schema=schema.json
#
# Sutton & Barto (2nd edition), chapter 6: the control examples.
name: sutton_barto_ch6
title: "Sutton & Barto, chapter 6: temporal-difference control"
description: |
  The book's chapter 6 control examples. The windy gridworld here has the book's
  dynamics (Example 6.5): the wind of the column the agent *leaves* always blows, and
  every step costs -1 (entering the goal too). Cliff Walking (Example 6.6) is a 4 x 12
  map: stepping into the cliff costs -100 and sends the agent back to the start.
seed: 6

environments:
  windy_book:
    kind: windy_gridworld
    wind_column: departure
    wind_probability: 1.0
    goals: [{ at: [7, 3], reward: -1 }]
  windy_king:
    kind: windy_gridworld
    wind_column: departure
    wind_probability: 1.0
    goals: [{ at: [7, 3], reward: -1 }]
    moves: king
  cliff:
    kind: grid_map
    rows:
      - "............"
      - "............"
      - "............"
      - "SCCCCCCCCCCG"
    step_reward: -1
    goal_reward: -1
    cliff_reward: -100
  maximization_bias:
    # Example 6.7: from A, `right` ends the episode with reward 0; `left` leads to B,
    # whose ten actions all end it with a reward drawn from N(-0.1, 1)
    kind: tabular_mdp
    states:
      - name: A
        actions:
          - { name: right, outcomes: [{ next: end }] }
          - { name: left, outcomes: [{ next: B }] }
      - name: B
        actions:
          - name: left
            copies: 10
            outcomes: [{ next: end, reward: { normal: { mean: -0.1, sd: 1.0 } } }]
      - { name: end, terminal: true }
    start: A

defaults:
  algorithm: { kind: sarsa, learning_rate: 0.5, gamma: 1.0 }
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  repetitions: 20

report:
  smoothing: { method: none }
  points: 200
  statistics: { interval: bootstrap, bootstrap: bca, resamples: 10000 }

experiments:
  - id: windy_optimum
    title: "Example 6.5 and Exercise 6.9: optimal episodes by dynamic programming"
    description: |
      Q-value iteration on the exact models: the optimal episode takes 15 steps with
      the four standard moves and 7 with king's moves.
    algorithm: { kind: q_value_iteration, threshold: 0.0001 }
    grid:
      environment: [windy_book, windy_king]

  - id: windy_sarsa
    title: "Example 6.5: SARSA on the windy gridworld (Figure 6.3)"
    description: |
      SARSA with epsilon-greedy exploration (epsilon 0.1) and alpha 0.5: episodes
      completed against timesteps, as in the book's Figure 6.3; the slope increases as
      the agent learns a faster route. With king's moves (Exercise 6.9) it finds a
      shorter one.
    timesteps: 8000
    grid:
      environment: [windy_book, windy_king]
    figures:
      - title: "Episodes completed against timesteps (Figure 6.3)"
        metric: episodes

  - id: cliff_walking
    title: "Example 6.6: Cliff Walking, SARSA against Q-learning"
    description: |
      SARSA learns the safer path away from the cliff and so collects more reward per
      episode while exploring (epsilon 0.1); Q-learning learns the optimal path along
      the cliff's edge and falls off occasionally. Sum of rewards per episode, averaged
      over repetitions and smoothed over 11 episodes.
    environment: cliff
    episodes: 500
    max_episode_length: 10000
    repetitions: 50
    smoothing: { method: moving_average, window: 11 }
    grid:
      algorithm.kind: [sarsa, q_learning]
    figures:
      - title: "Sum of rewards per episode (Example 6.6)"
        metric: return
      - title: "Performance profile: return per episode over the final 50 episodes"
        performance_profile: true

  - id: maximization_bias
    title: "Example 6.7: maximization bias, Q-learning against Double Q-learning (Figure 6.5)"
    description: |
      Epsilon-greedy (epsilon 0.1), alpha 0.1, gamma 1, 300 episodes. Going left from A
      is worse (expected return -0.1), so an epsilon-greedy agent that knew it would go
      left 5% of the time. Q-learning's maximum over B's noisy estimates is biased
      upwards, so it goes left far more often early on; Double Q-learning is essentially
      unaffected. The book averages 10 000 runs; this suite 2 000 (the band is the 95%
      CI of the fraction).
    environment: maximization_bias
    algorithm: { kind: q_learning, learning_rate: 0.1, gamma: 1.0 }
    episodes: 300
    max_episode_length: 10
    repetitions: 2000
    grid:
      algorithm.kind: [q_learning, double_q_learning]
    indicators:
      - { name: left_from_a, kind: action_taken, state: A, action: left, per: episode }
    figures:
      - title: "% left actions from A (Figure 6.5)"
        metric: indicator
        indicator: left_from_a

checks:
  - name: "Book windy gridworld: the optimal episode takes 15 steps"
    experiment: windy_optimum
    config: { environment.moves: standard }
    metric: v_start
    above: -15.5
  - name: "King's moves: the optimal episode takes 7 steps"
    experiment: windy_optimum
    config: { environment.moves: king }
    metric: v_start
    above: -7.5
  - name: "Cliff Walking: SARSA collects more reward per episode than Q-learning (p < 0.01)"
    experiment: cliff_walking
    config: { algorithm.kind: sarsa }
    metric: return_mean
    beats: { algorithm.kind: q_learning }
    significance: 0.01
  - name: "Cliff Walking: SARSA's final episodes are worth more than -50 (95% CI's lower end)"
    experiment: cliff_walking
    config: { algorithm.kind: sarsa }
    metric: return_final_ci95_low
    above: -50
