# expect: environments.b.arms: must be in 1 ..= 100000, found 0
# expect: experiments[0].algorithm.learning_rate.power: must be in (0, 1], found 1.5
name: broken
seed: 1
environments:
  b: {kind: bandit, arms: 0}  #!
defaults:
  environment: b
  timesteps: 1000
experiments:
  - id: a
    algorithm: {kind: q_learning, learning_rate: {power: 1.5}}
    policy: {kind: greedy}
