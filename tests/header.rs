//! Checks that `include/dracostem.h` is exactly what cbindgen generates from the sources
//! with `cbindgen.toml` (plus the version macros from Cargo.toml). With
//! `DRACOSTEM_UPDATE_HEADER=1` the test rewrites the header instead of failing.

use std::path::Path;

fn version_macros() -> String {
    let major: u32 = env!("CARGO_PKG_VERSION_MAJOR").parse().unwrap();
    let minor: u32 = env!("CARGO_PKG_VERSION_MINOR").parse().unwrap();
    let patch: u32 = env!("CARGO_PKG_VERSION_PATCH").parse().unwrap();
    format!(
        "/* Version of this header (the loaded library's is dracostem_version()). */\n\
         #define DRACOSTEM_VERSION_MAJOR {major}\n\
         #define DRACOSTEM_VERSION_MINOR {minor}\n\
         #define DRACOSTEM_VERSION_PATCH {patch}\n\
         #define DRACOSTEM_VERSION_STRING \"{major}.{minor}.{patch}\"\n\
         /* major * 10000 + minor * 100 + patch */\n\
         #define DRACOSTEM_VERSION_NUMBER {}",
        major * 10000 + minor * 100 + patch
    )
}

fn generate() -> String {
    let crate_dir = env!("CARGO_MANIFEST_DIR");
    let mut config = cbindgen::Config::from_file(Path::new(crate_dir).join("cbindgen.toml"))
        .expect("cbindgen.toml parses");
    config.after_includes = Some(version_macros());
    let bindings = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut bytes = Vec::new();
    bindings.write(&mut bytes);
    String::from_utf8(bytes).expect("header is UTF-8")
}

#[test]
fn checked_in_header_matches_the_sources() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("include/dracostem.h");
    let generated = generate();
    if std::env::var_os("DRACOSTEM_UPDATE_HEADER").is_some_and(|v| v == "1") {
        std::fs::write(&path, &generated).expect("write include/dracostem.h");
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    if checked_in != generated {
        let first_difference = checked_in
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(checked_in.lines().count().min(generated.lines().count()));
        panic!(
            "include/dracostem.h is out of date (first difference at line {}); \
             regenerate with DRACOSTEM_UPDATE_HEADER=1 cargo test --test header",
            first_difference + 1
        );
    }
}

/// The value of `#define NAME value` in `header`.
fn define<'a>(header: &'a str, name: &str) -> &'a str {
    let prefix = format!("#define {name} ");
    header
        .lines()
        .find_map(|l| l.strip_prefix(prefix.as_str()))
        .unwrap_or_else(|| panic!("no #define {name}"))
}

/// The checked-in header's version macros against the `version = "..."` line of
/// Cargo.toml (read as text, not through the build's environment) and the library's
/// `dracostem_version()`.
#[test]
fn header_version_macros_match_cargo_toml_and_the_library() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
    let version = manifest
        .lines()
        .find_map(|l| l.strip_prefix("version = \""))
        .and_then(|rest| rest.strip_suffix('"'))
        .expect("a version line in Cargo.toml");
    let header = std::fs::read_to_string(dir.join("include/dracostem.h")).unwrap();
    assert_eq!(
        define(&header, "DRACOSTEM_VERSION_STRING"),
        format!("\"{version}\"")
    );
    let parts: Vec<&str> = version.split('.').collect();
    assert_eq!(parts.len(), 3, "{version}");
    for (name, part) in ["MAJOR", "MINOR", "PATCH"].iter().zip(&parts) {
        assert_eq!(define(&header, &format!("DRACOSTEM_VERSION_{name}")), *part);
    }
    let n: Vec<u32> = parts.iter().map(|p| p.parse().unwrap()).collect();
    let number = n[0] * 10000 + n[1] * 100 + n[2];
    assert_eq!(
        define(&header, "DRACOSTEM_VERSION_NUMBER"),
        number.to_string()
    );
    // SAFETY: a static NUL-terminated string.
    let library =
        unsafe { std::ffi::CStr::from_ptr(dracostem::capi::version::dracostem_version()) };
    assert_eq!(library.to_str().unwrap(), version);
    assert_eq!(dracostem::capi::version::dracostem_version_number(), number);
}

#[test]
fn header_has_include_guard_and_no_draco_prefix() {
    let header = generate();
    assert!(header.contains("#ifndef DRACOSTEM_H"));
    assert!(header.contains("#define DRACOSTEM_H"));
    for line in header.lines() {
        if let Some(name) = line
            .split('(')
            .next()
            .and_then(|s| s.split_whitespace().last())
        {
            assert!(
                !name.trim_start_matches('*').starts_with("draco_"),
                "exported name without the dracostem_ prefix: {line}"
            );
        }
    }
}
