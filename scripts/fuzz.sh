#!/usr/bin/env bash
# Runs one fuzz target (cargo-fuzz / libFuzzer, nightly toolchain) for a given time:
#
#     scripts/fuzz.sh TARGET SECONDS        TARGET: tiff | inr | ply | mesh_from_arrays | all
#
# The working corpus is fuzz/corpus/TARGET (not checked in), seeded from the checked-in
# regression corpus tests/corpus/<reader>/ on each run. Crashes, leaks, timeouts and
# inputs that make the target allocate more than 2 GiB (-rss_limit_mb / -malloc_limit_mb)
# land in fuzz/artifacts/TARGET/: reproduce with
# `cargo +nightly fuzz run TARGET fuzz/artifacts/TARGET/crash-...`, fix, then copy the file
# to tests/corpus/<reader>/ and add its expected outcome to tests/corpus/expected.txt, so
# that the stable test run (tests/hostile_input.rs) replays it.
# Needs: rustup's nightly toolchain and `cargo install cargo-fuzz`.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGETS=(tiff inr ply mesh_from_arrays)
if [[ $# -ne 2 || ! $2 =~ ^[0-9]+$ ]]; then
    echo "usage: $0 TARGET|all SECONDS   (targets: ${TARGETS[*]})" >&2
    exit 2
fi
target=$1 seconds=$2
if [[ $target == all ]]; then
    for t in "${TARGETS[@]}"; do "$0" "$t" "$seconds"; done
    exit 0
fi
[[ " ${TARGETS[*]} " == *" $target "* ]] || { echo "unknown target $target" >&2; exit 2; }
cargo +nightly fuzz --help >/dev/null 2>&1 || {
    echo "needs the nightly toolchain and cargo-fuzz (cargo install cargo-fuzz)" >&2; exit 1; }

corpus=fuzz/corpus/$target
mkdir -p "$corpus"
seed_dir=tests/corpus/$target
[[ -d $seed_dir ]] && cp -n "$seed_dir"/* "$corpus"/ 2>/dev/null || true
cd fuzz
exec cargo +nightly fuzz run -O "$target" "corpus/$target" -- \
    -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=65536 \
    -timeout=20 -print_final_stats=1
