# expect: YAML syntax error
# expect: the key on this line is likely indented wrongly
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
     algorithm: {kind: q_learning} #!
    policy: {kind: greedy}
