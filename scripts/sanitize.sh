#!/usr/bin/env bash
# Build lamina with g++ under AddressSanitizer and UndefinedBehaviorSanitizer
# (build-asan/) and run the unit tier and a few short runs of the coarse cases
# under them (docs/testing.md). Any sanitizer report fails the script: every
# check halts on its first error and the test or run then fails.
#
# The verification and validation tiers are left out: under the sanitizers
# they take far longer than CI's budget, and the runs below drive the same
# solver, laminate, damage and output code.
#
#   scripts/sanitize.sh            build, then run everything
#   JOBS=1 scripts/sanitize.sh     build with one job (default: 2)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${JOBS:-2}
build=build-asan
start=$SECONDS

# -O1 with line tables only: stack traces name file and line, and the build
# is about half as long as RelWithDebInfo with full debug information.
flags="-O1 -g1 -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
echo "+ configure $build ($flags)"
# Portable code (LAMINA_NATIVE=OFF): the pair loops are one source whose
# SIMD lanes follow the target (sph/simd.hpp); here they are two wide
# (SSE2), where the main build has four (AVX2) or eight (AVX-512).
# The library as a unity build (batches of 8 sources) and the test code at
# -O0 (the library keeps -O1, where the tests' time is): together about half
# the CPU time of building everything file by file at -O1 (docs/testing.md).
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=None -DLAMINA_WERROR=ON -DLAMINA_BENCH=OFF -DLAMINA_NATIVE=OFF \
  -DLAMINA_UNITY_BUILD=ON -DLAMINA_TEST_CXX_FLAGS=-O0 \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
# Which sources share a batch shifts as files are added, so the rule the
# unity build needs (no two sources of the library define or import one name
# in their anonymous namespaces) is checked for every pair at once: all of
# them as one translation unit, syntax only (about 10 s).
echo "+ the library's sources as one translation unit (syntax only)"
check=build-unity-check
cmake -S . -B "$check" -G Ninja -DCMAKE_BUILD_TYPE=None -DLAMINA_WERROR=ON -DLAMINA_TESTS=OFF \
  -DLAMINA_BENCH=OFF -DLAMINA_NATIVE=OFF -DLAMINA_UNITY_BUILD=ON -DLAMINA_UNITY_BUILD_BATCH_SIZE=0 >/dev/null
# The generated headers (version, resources) the sources include.
ninja -C "$check" cmake_object_order_depends_target_lamina_core >/dev/null
python3 - "$check" <<'PY' || {
import json, subprocess, sys
for e in json.load(open(sys.argv[1] + "/compile_commands.json")):
    if e["file"].endswith("unity_0_cxx.cxx"):
        sys.exit(subprocess.call(e["command"] + " -fsyntax-only", shell=True, cwd=e["directory"]))
sys.exit("no unity source in " + sys.argv[1] + "/compile_commands.json")
PY
  echo "sanitize.sh: two sources of the library clash as one translation unit (above): give" \
    "the helper one home or a name of its own (docs/testing.md)" >&2
  exit 1
}
echo "+ build lamina and the unit tests"
cmake --build "$build" -j "$jobs" --target lamina lamina_unit_tests

# detect_leaks: memory still held at exit is a report too. The leak suppressions
# cover leaks inside system libraries that lamina cannot free (see the file);
# fast_unwind_on_malloc=0 records whole stacks through those libraries (built
# without frame pointers), so that a suppression can name the allocating
# function rather than the whole library. It costs about 15 % here.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/sanitize.supp:print_suppressions=0:fast_unwind_on_malloc=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

echo "+ unit tier under the sanitizers"
ctest --test-dir "$build" -L unit -j "$jobs" --output-on-failure --timeout 900

runs=$build/runs
rm -rf "$runs"
mkdir -p "$runs"
lamina="$build/lamina"
run() {
  local name=$1
  shift
  echo "+ lamina $*"
  # A sanitizer report makes lamina exit non-zero; set -e stops the script.
  "$lamina" "$@" >"$runs/$name.log" 2>&1 || {
    local rc=$?
    cat "$runs/$name.log"
    echo "sanitize.sh: lamina $* failed with exit code $rc" >&2
    exit 1
  }
}
# 30 steps of each coarse case: the laminate with damage, maps (at 0.1 us
# after contact), VTK frames and checkpoints; the isotropic plate; a check.
run check-paper check cases/paper-coarse-600.toml --threads 2
run paper-coarse-600 run cases/paper-coarse-600.toml --threads 2 --quiet --out "$runs/paper-coarse-600" \
  --set run.max_steps=30 --set 'run.output_interval=0.05 us' --set 'output.map_times=[0.1e-6]' \
  --set checkpoint.interval_steps=10
run iso-plate-600 run cases/iso-plate-600.toml --threads 2 --quiet --out "$runs/iso-plate-600" \
  --set run.max_steps=30
# A sweep of the smallest case to its end: the sweep table and its plots.
run sweep sweep tests/data/cases/minimal.toml --threads 2 --quiet --velocities 50,100 \
  --out "$runs/sweep" --set 'run.end_time=0.1 us'
echo "sanitize.sh: no sanitizer reports ($((SECONDS - start)) s)"
