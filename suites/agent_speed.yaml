# yaml-language-server: $schema=schema.json
#
# The agent protocol's cost: the native agent (src/bin/native_agent.rs, built by
# `cargo build`) and the example Python Q-learning agent on the course's environment.
# Measure with one thread and one agent process each:
#   cargo run -- run suites/agent_speed.yaml --threads 1 --fresh --set experiments[0].repetitions=10
# (the summary line on stderr gives the steps per second).
name: agent_speed
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 50000
  repetitions: 10
experiments:
  - id: native
    algorithm:
      kind: external
      command: [../target/debug/native_agent]
      params: { epsilon: 0.05, learning_rate: 0.25 }
  - id: python
    algorithm:
      kind: external
      command: [python3, ../agents/q_learning.py]
      params: { epsilon: 0.05, learning_rate: 0.25 }
      files: [../python/rlsuite_agent.py]
