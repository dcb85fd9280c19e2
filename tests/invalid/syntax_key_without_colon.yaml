# expect: a key needs a `:` after it
name: broken
seed: 1
environments #!

  windy: {kind: windy_gridworld}
