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

#[test]
fn header_version_macros_match_cargo_toml() {
    let header = generate();
    let version = env!("CARGO_PKG_VERSION");
    assert!(header.contains(&format!("#define DRACOSTEM_VERSION_STRING \"{version}\"")));
    let parts: Vec<u32> = version.split('.').map(|p| p.parse().unwrap()).collect();
    let number = parts[0] * 10000 + parts[1] * 100 + parts[2];
    assert!(header.contains(&format!("#define DRACOSTEM_VERSION_NUMBER {number}")));
    assert!(header.contains(&format!("#define DRACOSTEM_VERSION_MINOR {}", parts[1])));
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
