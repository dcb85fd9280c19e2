# expect: experiments[0].episodes: an episode budget needs `max_episode_length` too
name: broken
seed: 1
environments:
  windy: {kind: windy_gridworld}
experiments:
  - id: a
    environment: windy
    algorithm: {kind: q_learning}
    policy: {kind: greedy}
    episodes: 100  #!
