# expect: tabs are not allowed for indentation in YAML; use spaces
# errors: 1
name: broken
seed: 1
environments:
	windy: {kind: windy_gridworld} #!
experiments:
  - id: a
