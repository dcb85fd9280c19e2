# expect: seed: expected an integer, found the string `one`
name: broken
seed: one  #!
environments:
  windy: {kind: windy_gridworld}
experiments: []
