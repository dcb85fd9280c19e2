# expect: missing required key `seed`
name: broken
environments: {}
experiments: []
