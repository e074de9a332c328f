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
