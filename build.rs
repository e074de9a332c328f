//! Build script: gives the shared library a SONAME (cargo does not), so that
//! binaries linked against it record `libdracostem.so.<abi>` instead of a build path.

fn main() {
    let major: u64 = env_u64("CARGO_PKG_VERSION_MAJOR");
    let minor: u64 = env_u64("CARGO_PKG_VERSION_MINOR");
    // cargo-c's rule: 0.y.z -> "0.y", x.y.z (x >= 1) -> "x".
    let abi = if major == 0 {
        format!("0.{minor}")
    } else {
        major.to_string()
    };
    let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if target_os == "linux" {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libdracostem.so.{abi}");
    }
    println!("cargo:rustc-env=DRACOSTEM_ABI_VERSION={abi}");
    println!("cargo:rerun-if-changed=build.rs");
}

fn env_u64(name: &str) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}
