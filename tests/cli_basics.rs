//! The `dracostem` binary: version, help, usage errors and failures with readable
//! messages and distinct exit codes.

mod cli_common;

use cli_common::{run, run_ok, temp_dir};

#[test]
fn version_and_help() {
    assert_eq!(
        run_ok(&["--version"]).trim(),
        format!("dracostem {}", env!("CARGO_PKG_VERSION"))
    );
    let help = run_ok(&["help"]);
    for command in ["info", "synth", "mesh", "quality"] {
        assert!(help.contains(&format!("dracostem {command}")), "{help}");
    }
    assert!(run_ok(&["help", "info"]).contains("--json"));
}

#[test]
fn help_lists_every_option_of_every_command() {
    let options: [(&str, &[&str]); 4] = [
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
                "--background",
                "--ascii",
                "--json",
                "--report",
            ],
        ),
        ("quality", &["--json", "--background", "--report"]),
    ];
    let full = run_ok(&["--help"]);
    for (command, names) in options {
        let section = &full[full
            .find(&format!("options of `dracostem {command}`"))
            .unwrap_or_else(|| panic!("no {command} section in\n{full}"))..];
        let own = [run_ok(&["help", command]), run_ok(&[command, "--help"])];
        assert_eq!(own[0], own[1]);
        assert_eq!(run_ok(&[command, "-h"]), own[0]);
        for name in names {
            let listed = |text: &str| text.lines().any(|l| l.trim_start().starts_with(name));
            assert!(listed(section), "{command} {name} in dracostem --help");
            assert!(listed(&own[0]), "{command} {name} in its help");
        }
    }
}

#[test]
fn usage_errors_exit_2_with_a_message() {
    for args in [
        &[][..],
        &["frobnicate"][..],
        &["info"][..],
        &["info", "a.inr", "--no-such-flag"][..],
        &["synth"][..],
        &["info", "a.inr", "--background", "x"][..],
    ] {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("dracostem: "), "{args:?}: {err}");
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
