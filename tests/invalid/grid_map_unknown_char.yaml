# expect: environments.maze.rows
# expect: x
name: broken
seed: 1
environments:
  maze:
    kind: grid_map
    rows: ['S.x', '..G']  #!
experiments:
  - id: a
    environment: maze
    algorithm: {kind: q_value_iteration}
