# expect: environments.maze.rows
# expect: start
name: broken
seed: 1
environments:
  maze:
    kind: grid_map
    rows: ['...', '..G']  #!
experiments:
  - id: a
    environment: maze
    algorithm: {kind: q_value_iteration}
