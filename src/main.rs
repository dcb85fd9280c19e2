//! The `rlsuite` command line: a thin layer over the library. The commands and their
//! `--help` texts are `rlsuite::cli::args`; what each does, `rlsuite::cli::commands`.

use clap::Parser;
use rlsuite::cli::args::Cli;
use rlsuite::cli::commands;
use rlsuite::error::{EXIT_INVALID, EXIT_OK};
use std::process::ExitCode;

fn main() -> ExitCode {
    // Orphans of agent processes come to rlsuite, which kills them (exec::agent::reap).
    rlsuite::exec::agent::reap::become_subreaper();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() {
                EXIT_INVALID
            } else {
                EXIT_OK
            };
            let _ = e.print();
            return ExitCode::from(code as u8);
        }
    };
    let suite_file = cli.command.suite_file().map(str::to_owned);
    match commands::dispatch(cli.command) {
        Ok(code) => ExitCode::from(code as u8),
        Err(e) => {
            eprintln!("{}", commands::render(&e, suite_file.as_deref()));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
