//! The native reference agent on its own (`rlsuite::native_agent`; the same agent as
//! `rlsuite native-agent`): tabular Q-learning speaking the agent protocol. Usage in a
//! suite: `algorithm: {kind: external, command: [../target/release/native_agent]}`, or,
//! with no path to know, `command: ["{rlsuite}", native-agent]`.

fn main() {
    rlsuite::native_agent::serve(std::env::args().skip(1).any(|a| a == "--pipes"));
}
