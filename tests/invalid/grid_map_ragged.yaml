# expect: environments.maze.rows
# expect: row 1
name: broken
seed: 1
environments:
  maze:
    kind: grid_map
    rows: ['S..', '..', '..G']  #!
experiments:
  - id: a
    environment: maze
    algorithm: {kind: q_value_iteration}
