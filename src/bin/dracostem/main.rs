//! The `dracostem` command-line tool over the Rust API: `info`, `synth`, `mesh`,
//! `enhance`, `quality` and `completions`. The command line is parsed by clap (`args.rs`);
//! `--json` prints one JSON object on stdout (serde_json). Exit status: 0 on success,
//! 1 for a failed run, 2 for a usage error.

mod args;
mod demo;
mod info;
mod json;
mod mesh;
mod progress;
mod quality;
mod stem;
mod synth;

use args::{Cli, Command};
use clap::{CommandFactory, Parser};
use std::process::ExitCode;

/// A failure of a command: a message and the process exit code.
pub struct CliError {
    /// What went wrong.
    pub message: String,
    /// 1 for a failed run, 2 for a usage error.
    pub code: u8,
}

impl CliError {
    /// A usage error (exit code 2).
    pub fn usage(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            code: 2,
        }
    }
}

impl From<dracostem::Error> for CliError {
    fn from(e: dracostem::Error) -> Self {
        CliError {
            message: e.message,
            code: 1,
        }
    }
}

/// Result of a command.
pub type CliResult = Result<(), CliError>;

fn run(command: Command) -> CliResult {
    match command {
        Command::Info(a) => info::run(&a),
        Command::Synth(a) => synth::run(&a),
        Command::Mesh(a) => mesh::run(&a),
        Command::Enhance(a) => stem::run(&a),
        Command::Quality(a) => quality::run(&a),
        Command::Completions(a) => {
            let mut command = Cli::command();
            let name = command.get_name().to_string();
            clap_complete::generate(a.shell, &mut command, name, &mut std::io::stdout());
            Ok(())
        }
        Command::Version => {
            println!("dracostem {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    // Help and version go to stdout with status 0, usage errors to stderr with status 2.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dracostem: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
