#!/usr/bin/env bash
# Build the libFuzzer target of the case reader (fuzz/) with clang in
# build-fuzz/ and fuzz it for a bounded time on a copy of fuzz/corpus
# (docs/testing.md). Fails when libFuzzer finds a crash, a hang (an input
# slower than 10 s), an input needing more than 2 GB, an exception other
# than InputError, or a sanitizer report; the input that did it is kept in
# build-fuzz/findings/.
#
#   scripts/fuzz.sh [seconds]     fuzz for at most that long (default 60)
#
# The run is reproducible: a fixed seed (LAMINA_FUZZ_SEED, default 1) and a
# fixed number of inputs (LAMINA_FUZZ_RUNS, default 100,000: about half a minute) make libFuzzer
# try the same inputs on every machine, so CI repeats a run that passed here
# instead of gambling on new ones; the time limit only cuts it short on a
# slow machine. Explore with another seed or more runs by hand.
#   build-fuzz/fuzz_case_reader build-fuzz/findings/crash-...   replay one input
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
seed=${LAMINA_FUZZ_SEED:-1}
runs=${LAMINA_FUZZ_RUNS:-100000}
build=build-fuzz
start=$SECONDS

# fuzz/ on its own: it needs only clang, fmt and toml++ (no OpenMP, HDF5 or
# cairo), so it builds where the top level cannot be configured with clang.
echo "+ configure and build $build (clang, libFuzzer, ASan, UBSan)"
cmake -S fuzz -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DLAMINA_WERROR=ON >/dev/null
cmake --build "$build" --target fuzz_case_reader

# A fresh copy of the checked-in corpus each time, so that the seeded run
# is the same here and in CI.
rm -rf "$build/corpus"
mkdir -p "$build/corpus" "$build/findings"
cp fuzz/corpus/valid/* fuzz/corpus/broken/* "$build/corpus/"

echo "+ fuzz $runs inputs from seed $seed, at most $seconds s"
status=0
"$build/fuzz_case_reader" "$build/corpus" -dict=fuzz/case.dict -max_total_time="$seconds" \
  -seed="$seed" -runs="$runs" \
  -timeout=10 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 \
  -artifact_prefix="$build/findings/" >"$build/fuzz.log" 2>&1 || status=$?
grep -E '^(stat::|#[0-9]+ +DONE)' "$build/fuzz.log" || true
if [[ $status -ne 0 ]]; then
  tail -n 60 "$build/fuzz.log"
  echo "fuzz.sh: libFuzzer found a problem (exit code $status); the input is in $build/findings/:" >&2
  ls -t "$build/findings/" | head -n 3 >&2
  echo "replay it with: $build/fuzz_case_reader $build/findings/<file>" >&2
  exit 1
fi
echo "fuzz.sh: nothing found in $runs inputs from seed $seed ($((SECONDS - start)) s with the build)"
