# expect: experiments[0].episodes: set either `timesteps` or `episodes`, not both: this sets `episodes`, and `timesteps` comes from `defaults.timesteps`; unset the inherited one here with `timesteps: null`
# errors: 1
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.25, gamma: 1.0}
  policy: {kind: epsilon_greedy, epsilon: 0.05}
  timesteps: 1000
experiments:
  - id: episodic
    episodes: 100 #!
    max_episode_length: 500
