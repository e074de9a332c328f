//! The `dracostem` command-line tool over the Rust API: `info`, `synth`, `mesh`,
//! `quality`, `enhance`. Std-only argument parsing; `--json` prints one JSON object on stdout
//! (serde_json).

mod args;
mod demo;
mod info;
mod json;
mod mesh;
mod progress;
mod quality;
mod stem;
mod synth;

use std::process::ExitCode;

const USAGE: &str = "\
dracostem — DRACO-STEM meshes of plant tissue from segmented 3D cell-label images

usage:
  dracostem info IMAGE|--demo [--json] [--background N] [--barycenters FILE.xyz]
  dracostem synth [--seed N] [--preset default|hard] [knobs...] -o OUT.tif
  dracostem mesh IMAGE|--demo -o OUT.ply [--method draco-stem|draco|voronoi|layers[-stem]]
                 [--triangulation star|cdt] [--edge-length L] [--stem-iterations N]
                 [--seed N] [--json] [--report DIR] [--ascii]
  dracostem enhance MESH.ply IMAGE -o OUT.ply [--edge-length L] [--json] [--report DIR]
  dracostem quality MESH.ply [MESH.ply...] IMAGE [--json] [--report DIR]
  dracostem help [COMMAND]      (or dracostem COMMAND --help)
  dracostem --version

IMAGE: .inr, .inr.gz or .tif/.tiff label image (recognised by content).
";

/// The commands with their option lists, in the order of the usage text.
const COMMANDS: [(&str, &[args::OptSpec]); 5] = [
    ("info", info::SPECS),
    ("synth", synth::SPECS),
    ("mesh", mesh::SPECS),
    ("quality", quality::SPECS),
    ("enhance", stem::SPECS),
];

/// The usage text followed by the options of every command.
fn full_usage() -> String {
    let mut text = USAGE.to_string();
    for (name, specs) in COMMANDS {
        text.push_str(&format!("\noptions of `dracostem {name}`:\n"));
        text.push_str(&args::help_lines(specs));
        if name == "mesh" || name == "enhance" {
            text.push_str(&args::help_lines(stem::STEM_SPECS));
        }
    }
    text
}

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

impl From<String> for CliError {
    fn from(message: String) -> Self {
        CliError::usage(message)
    }
}

/// Result of a command.
pub type CliResult = Result<(), CliError>;

fn help(command: Option<&str>) -> CliResult {
    match command {
        None => print!("{}", full_usage()),
        Some("info") => print!("{}", info::help()),
        Some("synth") => print!("{}", synth::help()),
        Some("mesh") => print!("{}", mesh::help()),
        Some("quality") => print!("{}", quality::help()),
        Some("enhance") => print!("{}", stem::help()),
        Some(other) => return Err(CliError::usage(format!("unknown command `{other}`"))),
    }
    Ok(())
}

fn run(argv: &[String]) -> CliResult {
    let Some(command) = argv.first() else {
        return Err(CliError::usage("no command given (try `dracostem help`)"));
    };
    let rest = &argv[1..];
    let wants_help = rest.iter().any(|a| a == "--help" || a == "-h");
    if wants_help && COMMANDS.iter().any(|(name, _)| name == command) {
        return help(Some(command));
    }
    match command.as_str() {
        "info" => info::run(rest),
        "synth" => synth::run(rest),
        "mesh" => mesh::run(rest),
        "quality" => quality::run(rest),
        "enhance" => stem::run(rest),
        "help" | "--help" | "-h" => help(rest.first().map(String::as_str)),
        "--version" | "-V" | "version" => {
            println!("dracostem {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        other => Err(CliError::usage(format!(
            "unknown command `{other}` (try `dracostem help`)"
        ))),
    }
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    match run(&argv) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dracostem: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
