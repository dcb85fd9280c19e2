# yaml-language-server: $schema=schema.json
#
# The example Python Q-learning agent's speed on the course's environment, one worker
# and one agent process:
#   cargo run --release -- run suites/agent_speed_python.yaml --threads 1 --fresh
# (the summary line on stderr gives the steps per second). The helper takes the
# shared-memory transport where rlsuite offers it (x86-64 Linux); run with
# RLSUITE_AGENT_SHM=off in the environment to measure the pipes.
name: agent_speed_python
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 50000
  repetitions: 10
experiments:
  - id: python
    algorithm:
      kind: external
      command: [python3, ../agents/q_learning.py]
      params: { epsilon: 0.05, learning_rate: 0.25 }
