# expect: experiments[0].smoothing.window: the smoothing window (101) is longer than the experiment's budget of 50 episodes; expected an odd window of at most 49
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 1000
  repetitions: 2
experiments:
  - id: a
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
    timesteps: null
    episodes: 50
    max_episode_length: 100
    smoothing: {window: 101}  #!
