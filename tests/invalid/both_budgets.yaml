# expect: set either `timesteps` or `episodes`, not both
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
    timesteps: 100
    episodes: 100
    max_episode_length: 100
