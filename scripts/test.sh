#!/usr/bin/env bash
# Installs what is missing (Debian packages), builds, and runs every test:
# cargo fmt --check, clippy, the Rust tests, then the CMake build and ctest (C/C++ API
# tests, header hygiene, install-tree consumer, and the CGAL comparators when present),
# then the fast C/C++ API programs under ASan+UBSan and valgrind (scripts/sanitize.sh).
#
# Environment:
#   DRACOSTEM_DATA   real label images (default: ../shared/data beside the repository)
#   BUILD_DIR        CMake build directory (default: build)
#   SKIP_APT=1       never call apt-get (fail later if something is missing)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD_DIR=${BUILD_DIR:-build}
export DRACOSTEM_DATA=${DRACOSTEM_DATA:-$ROOT/../shared/data}
export CARGO_TERM_COLOR=${CARGO_TERM_COLOR:-never}

step() { printf '\n==> %s\n' "$*"; }

# ---- system packages ---------------------------------------------------------------
APT_PACKAGES=(cmake ninja-build g++ pkg-config libcgal-dev libgmp-dev libmpfr-dev
              libboost-dev libeigen3-dev tetgen libtet1.5-dev libtiff-dev libopenmesh-dev
              valgrind)
missing=()
for p in "${APT_PACKAGES[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if ((${#missing[@]})); then
    if [[ ${SKIP_APT:-0} == 1 ]]; then
        echo "missing packages (SKIP_APT=1, not installing): ${missing[*]}" >&2
    else
        step "installing: ${missing[*]}"
        SUDO=()
        [[ $(id -u) -ne 0 ]] && SUDO=(sudo)
        export DEBIAN_FRONTEND=noninteractive
        "${SUDO[@]}" apt-get update -qq
        "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
    fi
fi
command -v cargo >/dev/null || { echo "cargo not found (install Rust >= 1.85)" >&2; exit 1; }

# ---- Rust --------------------------------------------------------------------------
step "cargo fmt --check"
cargo fmt --all --check
step "cargo clippy --all-targets -- -D warnings"
cargo clippy --locked --all-targets -- -D warnings
step "cargo test --release --locked (DRACOSTEM_DATA=$DRACOSTEM_DATA)"
cargo test --release --locked

# ---- CMake + ctest -----------------------------------------------------------------
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
step "cmake configure + build ($BUILD_DIR, Release)"
# Share cargo's target/ so the release library is built once.
cmake -S . -B "$BUILD_DIR" "${GENERATOR[@]}" -DCMAKE_BUILD_TYPE=Release \
      -DDRACOSTEM_CARGO_TARGET_DIR="$ROOT/target" -DDRACOSTEM_REQUIRE_COMPARATORS=ON
cmake --build "$BUILD_DIR" -j2
step "ctest"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 --timeout 600

# ---- sanitizers --------------------------------------------------------------------
step "C/C++ API programs under ASan+UBSan and valgrind (scripts/sanitize.sh)"
./scripts/sanitize.sh
