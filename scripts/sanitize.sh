#!/usr/bin/env bash
# The C and C++ programs of ctest's API tests (cpp_tests/: test_capi.c, test_capi.cpp and
# the header tests; test_stem.cpp too with SANITIZE_ALL=1) under AddressSanitizer +
# UndefinedBehaviorSanitizer and under valgrind memcheck: an invalid access, undefined
# behaviour or leak (definite or indirect) fails the run. Each tool has its own CMake build
# directory with its own flags (the normal build is untouched); both link the release
# library of cargo's target/. The Rust code is not instrumented, but ASan's allocator and
# leak checker and valgrind see every heap block it hands to C or keeps behind a handle.
# A handle the caller never frees is not reported: the library's registry of live handles
# keeps it reachable (a leaked malloc in the C code is: both tools fail on it).
#
# Usage: scripts/sanitize.sh [asan|valgrind|all]        (default: all)
# Environment:
#   SANITIZE_ALL=1     also run test_stem.cpp (slow under valgrind)
#   ASAN_BUILD_DIR     default build-asan
#   MEMCHECK_BUILD_DIR default build-memcheck
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
MODE=${1:-all}
ASAN_BUILD_DIR=${ASAN_BUILD_DIR:-build-asan}
MEMCHECK_BUILD_DIR=${MEMCHECK_BUILD_DIR:-build-memcheck}
export DRACOSTEM_DATA=${DRACOSTEM_DATA:-$ROOT/../shared/data}

# program and its arguments (as cpp_tests/CMakeLists.txt gives them to ctest)
PROGRAMS=(capi_c capi_cpp header_alone_c11 header_alone_cpp17 header_twice_c11 header_twice_cpp17)
[[ ${SANITIZE_ALL:-0} == 1 ]] && PROGRAMS+=(stem_cpp)
needs_dir() { [[ $1 == capi_c || $1 == stem_cpp ]]; }

step() { printf '\n==> %s\n' "$*"; }

GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)

# configure DIR C_AND_CXX_FLAGS LINKER_FLAGS: a build of the test programs alone.
configure() {
    local dir=$1 flags=$2 ldflags=$3
    cmake -S . -B "$dir" "${GENERATOR[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
          -DDRACOSTEM_CARGO_TARGET_DIR="$ROOT/target" \
          -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
          -DCMAKE_EXE_LINKER_FLAGS="$ldflags" >/dev/null
    cmake --build "$dir" -j2 --target "${PROGRAMS[@]}"
}

# run DIR WRAPPER...: every program, from its build directory, with its arguments.
run_all() {
    local dir=$1; shift
    local failed=0 bin
    for p in "${PROGRAMS[@]}"; do
        bin="$dir/cpp_tests/$p"
        local args=()
        needs_dir "$p" && args=("$dir/cpp_tests")
        local start=$SECONDS
        if "$@" "$bin" "${args[@]}" >"$dir/$p.log" 2>&1; then
            printf '  %-22s ok (%ds)\n' "$p" $((SECONDS - start))
        else
            printf '  %-22s FAILED (%ds), log %s:\n' "$p" $((SECONDS - start)) "$dir/$p.log"
            tail -n 40 "$dir/$p.log"
            failed=1
        fi
    done
    return $failed
}

status=0
if [[ $MODE == asan || $MODE == all ]]; then
    step "AddressSanitizer + UndefinedBehaviorSanitizer ($ASAN_BUILD_DIR)"
    san="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g"
    configure "$ASAN_BUILD_DIR" "$san" "-fsanitize=address,undefined"
    export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    run_all "$ASAN_BUILD_DIR" env || status=1
    unset ASAN_OPTIONS UBSAN_OPTIONS
fi
if [[ $MODE == valgrind || $MODE == all ]]; then
    step "valgrind memcheck ($MEMCHECK_BUILD_DIR)"
    command -v valgrind >/dev/null || { echo "valgrind not found (apt-get install valgrind)" >&2; exit 1; }
    configure "$MEMCHECK_BUILD_DIR" "-g -O1" ""
    run_all "$MEMCHECK_BUILD_DIR" valgrind --quiet --error-exitcode=1 --leak-check=full \
        --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect || status=1
fi
if ((status)); then
    echo "sanitize: FAILED" >&2
else
    echo "sanitize: every program clean"
fi
exit $status
