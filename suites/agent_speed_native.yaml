# yaml-language-server: $schema=schema.json
#
# The agent protocol's own cost: the native agent (src/native_agent.rs) on the course's
# environment, one worker and one agent process:
#   cargo run --release -- run suites/agent_speed_native.yaml --threads 1 --fresh
# (the summary line on stderr gives the steps per second). The agent ships inside the
# rlsuite binary: `{rlsuite}` is the running rlsuite executable, wherever cargo (debug,
# release, CARGO_TARGET_DIR) or `cargo install` put it, and `native-agent` its command.
# It takes the shared-memory transport;
# `--set 'experiments[0].algorithm.command=["{rlsuite}", native-agent, --pipes]'`
# keeps it on the pipes. suites/agent_speed_python.yaml measures the Python example.
name: agent_speed_native
seed: 1
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 50000
  repetitions: 40
experiments:
  - id: native
    algorithm:
      kind: external
      command: ["{rlsuite}", native-agent]
      params: { epsilon: 0.05, learning_rate: 0.25 }
