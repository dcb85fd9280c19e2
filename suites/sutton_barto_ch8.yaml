# yaml-language-server: $schema=schema.json
#
# Sutton & Barto (2nd edition), chapter 8: planning and learning with tabular methods.
name: sutton_barto_ch8
title: "Sutton & Barto, chapter 8: planning with a learned model"
description: |
  Dyna-Q, Dyna-Q+ and prioritized sweeping (docs/src/planning.md). Every maze gives
  reward 1 on entering the goal and 0 on every other step, with gamma 0.95; the learners
  start from Q = 0 and explore epsilon-greedily (epsilon 0.1, ties broken at random).
  Planning updates are counted apart from the environment steps of the budget.
seed: 8

environments:
  dyna_maze:
    # Figure 8.2 (and Example 8.4 at scale 1): 6 x 9, the shortest path takes 14 steps
    kind: grid_map
    rows:
      - ".......#G"
      - "..#....#."
      - "S.#....#."
      - "..#......"
      - ".....#..."
      - "........."
    step_reward: 0
    goal_reward: 1
  blocking_maze:
    # Figure 8.4: the opening on the right closes after 1000 steps, one opens on the left
    kind: grid_map
    rows:
      - "........G"
      - "........."
      - "........."
      - "########."
      - "........."
      - "...S....."
    changes:
      - at_step: 1000
        rows:
          - "........G"
          - "........."
          - "........."
          - ".########"
          - "........."
          - "...S....."
    step_reward: 0
    goal_reward: 1
  shortcut_maze:
    # Figure 8.5: after 3000 steps a shortcut opens on the right; the left way stays
    kind: grid_map
    rows:
      - "........G"
      - "........."
      - "........."
      - ".########"
      - "........."
      - "...S....."
    changes:
      - at_step: 3000
        rows:
          - "........G"
          - "........."
          - "........."
          - ".#######."
          - "........."
          - "...S....."
    step_reward: 0
    goal_reward: 1

defaults:
  algorithm: { kind: dyna_q, learning_rate: 0.1, gamma: 0.95, planning_steps: 0 }
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  repetitions: 30

report:
  smoothing: { method: none }
  points: 200

experiments:
  - id: dyna_maze
    title: "Figure 8.2: Dyna-Q on the Dyna maze, n = 0, 5, 50 planning steps"
    description: |
      Steps per episode over 50 episodes (alpha 0.1, gamma 0.95, epsilon 0.1, 30
      repetitions as in the book). Without planning each episode extends the learned
      path by about one step back from the goal; with 50 planning steps per real step
      the path is learned within about three episodes.
    environment: dyna_maze
    episodes: 50
    max_episode_length: 100000
    grid:
      algorithm.planning_steps: [0, 5, 50]
    figures:
      - title: "Steps per episode (Figure 8.2)"
        metric: episode_length

  - id: blocking_maze
    title: "Figure 8.4: the blocking maze, Dyna-Q against Dyna-Q+"
    description: |
      The short way on the right is blocked after 1000 of 3000 steps and a longer way
      opens on the left (alpha 1, n = 10, kappa 0.0001 for Dyna-Q+, 20 repetitions).
      Both learners stall after the change; Dyna-Q+ finds the new way sooner. The
      DP line and the learned policies are those of the final map.
    environment: blocking_maze
    timesteps: 3000
    repetitions: 20
    algorithm: { kind: dyna_q, learning_rate: 1.0, gamma: 0.95, planning_steps: 10 }
    grid:
      - { algorithm.kind: [dyna_q] }
      - { algorithm.kind: [dyna_q_plus], algorithm.kappa: [0.0001] }
    figures:
      - title: "Cumulative reward (Figure 8.4)"
        metric: cumulative_reward

  - id: shortcut_maze
    title: "Figure 8.5: the shortcut maze, Dyna-Q against Dyna-Q+"
    description: |
      A shorter way opens on the right after 3000 of 6000 steps (alpha 1, n = 50,
      kappa 0.001 for Dyna-Q+, 10 repetitions). Dyna-Q, whose model says the right
      side is a wall, keeps the long way; Dyna-Q+'s bonus makes it try the old wall again
      and it finds the shortcut.
    environment: shortcut_maze
    timesteps: 6000
    repetitions: 10
    algorithm: { kind: dyna_q, learning_rate: 1.0, gamma: 0.95, planning_steps: 50 }
    grid:
      - { algorithm.kind: [dyna_q] }
      - { algorithm.kind: [dyna_q_plus], algorithm.kappa: [0.001] }
    figures:
      - title: "Cumulative reward (Figure 8.5)"
        metric: cumulative_reward

  - id: sweeping
    title: "Example 8.4: prioritized sweeping against Dyna-Q on larger mazes"
    description: |
      The Dyna maze drawn with every cell as a k x k block (k = 1 .. 4: 54 to 864
      states). Updates (planning and real) until the greedy path from the start is at
      most 1.2 times the shortest (alpha 0.5, n = 5, theta 0.0001, 5 repetitions);
      the budget of real steps is large enough for every repetition to get there.
    environment: dyna_maze
    timesteps: 150000
    repetitions: 10
    algorithm: { kind: dyna_q, learning_rate: 0.5, gamma: 0.95, planning_steps: 5, optimal_tolerance: 1.2 }
    grid:
      environment.scale: [1, 2, 3, 4, 5]
      algorithm.kind: [dyna_q, prioritized_sweeping]

checks:
  - name: "Figure 8.2: with 50 planning steps an episode takes fewer than 60 steps on average over the 50"
    experiment: dyna_maze
    config: { algorithm.planning_steps: 50 }
    metric: episode_length_mean
    below: 60
  - name: "Figure 8.2: without planning an episode takes more than 80 steps on average over the 50"
    experiment: dyna_maze
    config: { algorithm.planning_steps: 0 }
    metric: episode_length_mean
    above: 80
  - name: "Example 8.4, scale 4: prioritized sweeping needs fewer updates until optimal than Dyna-Q"
    experiment: sweeping
    config: { environment.scale: 4, algorithm.kind: prioritized_sweeping }
    metric: updates_to_optimal_mean
    beats: { environment.scale: 4, algorithm.kind: dyna_q }
