#!/usr/bin/env bash
# The benchmark table of issue 10: DRACO-STEM stage by stage (seconds and peak memory,
# medians of several runs) on the shared images and generated meristem-like tissues,
# against `gzip -dc` of the same file, VTK's SurfaceNets3D and, when built, the
# harness's CGAL baseline (IDRA by CGAL Mesh_3). It prints; nothing is asserted, and CI
# does not run it.
#
#   scripts/bench.sh [IMAGE_OR_SYNTH...]        e.g. p194-t2 seg_2_ok synth-1000
#
# Defaults: p194-t1 p194-t2 seg_2_ok synth-1000 synth-10000 synth-100000.
# Environment:
#   BENCH_RUNS=3            runs per input (the medians); synth-100000 runs once
#   BENCH_THREADS=          rayon threads (default: all cores)
#   BENCH_PYTHON=python3    a Python with `vtk` and `numpy` (pip install vtk numpy, a
#                           venv is fine); SurfaceNets3D is skipped when it has no vtk
#   BENCH_HARNESS=          the harness executable (default: build/cpp_tests/harness/harness
#                           when present); its `table` run gives the CGAL seconds
#   BENCH_STEM=1            0: DRACO-Star only (no STEM stages)
#   DRACOSTEM_DATA          the shared images (default ../shared/data)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
data=${DRACOSTEM_DATA:-$root/../shared/data}
runs=${BENCH_RUNS:-3}
python=${BENCH_PYTHON:-python3}
harness=${BENCH_HARNESS:-$root/build/cpp_tests/harness/harness}
work=$(mktemp -d /tmp/dracostem_bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

inputs=("$@")
[ ${#inputs[@]} -gt 0 ] || inputs=(p194-t1 p194-t2 seg_2_ok synth-1000 synth-10000 synth-100000)

cargo build --release --example pipeline_bench >&2
bench=$root/target/release/examples/pipeline_bench

image_of() {
  case $1 in
    p194-t1) echo "$data/vplants/tissue_data/p194-t1_imgSeg_SegExp_CellShapeCorr.inr.gz" ;;
    p194-t2) echo "$data/vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz" ;;
    seg_2_ok) echo "$data/vplants/mars_alt_test/seg_2_ok.inr.gz" ;;
    synth-*) echo "$work/$1.inr" ;;
    *) echo "$1" ;;
  esac
}

median_of() { sort -g | awk '{v[NR]=$1} END {if (NR%2) print v[(NR+1)/2]; else print (v[NR/2]+v[NR/2+1])/2}'; }

time_cmd() { # median wall seconds of $runs runs of "$@"
  for _ in $(seq "$runs"); do
    local t0 t1
    t0=$(date +%s.%N)
    "$@" >/dev/null 2>&1 || return 1
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc -l
  done | median_of | xargs printf '%.3f'
}

has_vtk=0
"$python" -c 'import vtk, numpy' 2>/dev/null && has_vtk=1

echo "# DRACO-STEM benchmark, $(date -u '+%Y-%m-%d %H:%M UTC'), commit $(git rev-parse --short HEAD)"
echo "# CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores," \
  "rayon threads ${BENCH_THREADS:-$(nproc)}, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# medians of $runs runs (synth-100000: 1); wall-clock seconds on a possibly shared machine"
echo

summary=()
for name in "${inputs[@]}"; do
  image=$(image_of "$name")
  name=$(basename "$name" | sed 's/\.inr\(\.gz\)\{0,1\}$//; s/[^A-Za-z0-9_.-]/_/g')
  args=(--name "$name" --tsv)
  n=$runs
  if [[ $name == synth-* ]]; then
    cells=${name#synth-}
    "$bench" --synth "$cells" --save-image "$image" >&2
    [ "$cells" -ge 100000 ] && n=1
    args+=(--synth "$cells")
  else
    args+=("$image")
  fi
  [ "${BENCH_STEM:-1}" = 0 ] && args+=(--no-stem)
  [ -n "${BENCH_THREADS:-}" ] && args+=(--threads "$BENCH_THREADS")
  "$bench" "${args[@]}" --runs "$n" | tee "$work/$name.out" | grep -v '^RESULT'
  echo
  result() { awk -F'\t' -v s="$1" '$1=="RESULT" && $3==s {print $'"${2:-4}"'}' "$work/$name.out"; }
  total=$(result total)
  peak=$(result total 5)
  load=$(result load)
  [ -n "$load" ] || load=$(result generate)
  gz=-
  if [[ $image == *.gz ]]; then gz=$(time_cmd sh -c "gzip -dc '$image' >/dev/null"); fi
  nets=-
  nets_ratio=-
  if [ $has_vtk = 1 ]; then
    nets=$("$python" scripts/surfacenets_bench.py "$image" "$n" | awk '/^SURFACENETS/ {print $2}')
    nets_ratio=$(echo "$total / $nets" | bc -l | xargs printf '%.2f')
  fi
  cgal=-
  cgal_ratio=-
  if [ -x "$harness" ] && [[ $name != synth-1* || $name == synth-1000 ]]; then
    mkdir -p "$work/harness_$name" # the harness writes into an existing directory
    if "$harness" table "$image" "$name" "$work/harness_$name" >/dev/null 2>&1; then
      cgal=$(grep -h '^| IDRA (CGAL) |' "$work/harness_$name"/*.md | head -1 | awk -F'|' '{print $(NF-1)}' | tr -d ' ')
      [ -n "$cgal" ] && cgal_ratio=$(echo "$total / $cgal" | bc -l | xargs printf '%.2f')
    fi
  fi
  summary+=("| $name | $load | $gz | $(result analysis) | $(result optimization) | $total | $peak | $nets | $nets_ratio | $cgal | $cgal_ratio |")
done

method="DRACO-STEM"; [ "${BENCH_STEM:-1}" = 0 ] && method="DRACO-Star"
echo "## Summary ($method with quality, read to written file)"
echo "| input | load s | gzip -dc s | analysis s | annealing s | end to end s | peak MiB | SurfaceNets3D s | ratio | CGAL IDRA s | ratio |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
printf '%s\n' "${summary[@]}"
[ $has_vtk = 1 ] || echo "(SurfaceNets3D skipped: $python has no vtk; pip install vtk numpy)"
[ -x "$harness" ] || echo "(CGAL baseline skipped: no harness at $harness; cmake --build build)"
