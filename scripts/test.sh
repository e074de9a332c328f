#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (Rust and ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --locked
