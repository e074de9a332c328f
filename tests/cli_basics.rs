//! The `dracostem` binary: version, help, completions, usage errors (clap's, status 2) and
//! failures (status 1) with messages naming what went wrong.

mod cli_common;

use cli_common::{run, run_ok, temp_dir};

/// The subcommands, in the order of the help.
const COMMANDS: [&str; 6] = ["info", "synth", "mesh", "enhance", "quality", "completions"];

/// Whether `text` has a line (indentation aside) that starts with `word`.
fn listed(text: &str, word: &str) -> bool {
    text.lines().any(|l| l.trim_start().starts_with(word))
}

#[test]
fn version_and_help() {
    let version = format!("dracostem {}", env!("CARGO_PKG_VERSION"));
    for flag in ["--version", "-V", "version"] {
        assert_eq!(run_ok(&[flag]).trim(), version, "{flag}");
    }
    let help = run_ok(&["help"]);
    assert_eq!(run_ok(&["--help"]), help);
    assert!(help.contains("Usage: dracostem <COMMAND>"), "{help}");
    for command in COMMANDS {
        assert!(listed(&help, command), "{command} in\n{help}");
    }
    assert!(run_ok(&["help", "info"]).contains("--json"));
}

#[test]
fn help_lists_every_option_of_every_command() {
    const STEM: [&str; 5] = [
        "--edge-length",
        "--triangles-per-cell",
        "--stem-iterations",
        "--allow-crossings",
        "--no-attach",
    ];
    let options: [(&str, &[&str]); 5] = [
        (
            "info",
            &["--demo", "--json", "--background", "--barycenters"],
        ),
        (
            "synth",
            &[
                "-o",
                "--seed",
                "--preset",
                "--shape",
                "--voxel-size",
                "--cell-size",
                "--weight-spread",
                "--anisotropy",
                "--warp",
                "--base-z",
            ],
        ),
        (
            "mesh",
            &[
                "-o",
                "--demo",
                "--method",
                "--triangulation",
                "--seed",
                "--no-untangle",
                "--background",
                "--ascii",
                "--json",
                "--report",
            ],
        ),
        (
            "enhance",
            &[
                "-o",
                "--background",
                "--ascii",
                "--json",
                "--report",
                "--repair",
            ],
        ),
        ("quality", &["--json", "--background", "--report"]),
    ];
    for (command, names) in options {
        let long = run_ok(&["help", command]);
        assert_eq!(run_ok(&[command, "--help"]), long, "{command}");
        let short = run_ok(&[command, "-h"]);
        let stem = if matches!(command, "mesh" | "enhance") {
            &STEM[..]
        } else {
            &[]
        };
        for name in names.iter().chain(stem) {
            assert!(
                listed(&long, name),
                "{command} {name} in its --help:\n{long}"
            );
            assert!(listed(&short, name), "{command} {name} in its -h:\n{short}");
        }
    }
}

#[test]
fn usage_errors_exit_2_naming_the_problem() {
    let cases: [(&[&str], &[&str]); 9] = [
        (&[], &["Usage: dracostem <COMMAND>"]),
        (&["frobnicate"], &["frobnicate"]),
        (&["help", "frobnicate"], &["frobnicate"]),
        (&["info"], &["<IMAGE|--demo>"]),
        (&["info", "a.inr", "--demo"], &["--demo"]),
        (&["info", "a.inr", "--no-such-flag"], &["--no-such-flag"]),
        (&["synth"], &["--output <FILE>"]),
        (
            &["info", "a.inr", "--background", "x"],
            &["--background", "'x'"],
        ),
        (&["completions", "tcsh"], &["tcsh"]),
    ];
    for (args, names) in cases {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        for name in names {
            assert!(err.contains(name), "{args:?}: {name} in {err}");
        }
    }
    // A usage error found after parsing (the output's extension) has the same status.
    let dir = temp_dir("synth-ext");
    let out = run(&["synth", "-o", dir.join("x.stl").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("dracostem: ") && err.contains("x.stl"),
        "{err}"
    );
    assert!(!dir.join("x.stl").exists());
}

#[test]
fn completion_scripts_name_the_subcommands() {
    let bash = run_ok(&["completions", "bash"]);
    assert!(bash.contains("complete -F _dracostem"), "{bash}");
    // The words completed after `dracostem`, and a case per subcommand.
    let top = bash
        .lines()
        .find(|l| l.trim_start().starts_with("opts=\"-h -V --help --version "))
        .unwrap_or_else(|| panic!("no top-level word list in\n{bash}"));
    for command in COMMANDS {
        assert!(
            top.split(['"', ' ']).any(|w| w == command),
            "{command} in {top}"
        );
        assert!(bash.contains(&format!("dracostem,{command})")), "{command}");
    }
    assert!(bash.contains("--triangulation") && bash.contains("draco-stem"));
    for shell in ["zsh", "fish", "elvish", "powershell"] {
        let script = run_ok(&["completions", shell]);
        for command in COMMANDS {
            assert!(script.contains(command), "{command} in the {shell} script");
        }
    }
}

#[test]
fn missing_and_bad_images_exit_1_naming_the_file() {
    let dir = temp_dir("bad");
    let missing = dir.join("missing.inr");
    let out = run(&["info", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.inr"));
    let text = dir.join("text.tif");
    std::fs::write(&text, "not an image").unwrap();
    let out = run(&["info", text.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "no partial JSON on failure");
    assert!(String::from_utf8_lossy(&out.stderr).contains("text.tif"));
}
