#!/usr/bin/env bash
# Fuzzes rotclean's loader and clean pipeline with libFuzzer for a set time.
#
#   tools/fuzz.sh [SECONDS]        # default 60
#
# Builds the `rotclean_fuzz` target with clang, AddressSanitizer and UBSan into build-fuzz/ (the
# library is instrumented too), seeds the corpus with the rigs in testdata/ (symlinks, no copies)
# and runs for SECONDS. Fails (non-zero exit) on any crash, leak, timeout, out-of-memory or
# sanitizer report; the offending input is saved under build-fuzz/artifacts/ — copy it into
# tests/regress/ (see README.md, "Robustness") once the bug is fixed, so the test suite replays it.
#
# Environment: FUZZ_JOBS (build parallelism, default 2), FUZZ_ARGS (extra libFuzzer flags).
set -euo pipefail
seconds=${1:-60}
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-fuzz"
jobs=${FUZZ_JOBS:-2}

cmake -S "$root" -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DROTCLEAN_FUZZ=ON -DROTCLEAN_TESTS=OFF -DROTCLEAN_BENCH=OFF \
  > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" --target rotclean_fuzz -j"$jobs" > "$build.build.log" 2>&1 \
  || { tail -n 60 "$build.build.log"; exit 1; }

# Seeds: every .glb / .gltf in testdata/, linked (not copied) into a folder libFuzzer only reads.
# New inputs libFuzzer finds go to corpus/, which persists between runs.
seeds="$build/seeds"
rm -rf "$seeds"
mkdir -p "$seeds" "$build/corpus" "$build/artifacts"
for f in "$root"/testdata/*/*.glb "$root"/testdata/*/*.gltf; do
  ln -s "$f" "$seeds/$(basename "$f")"
done

# Generated seeds the byte mutator would never build: AnimatedTriangle with extras nested just
# within and just past the loader's JSON nesting limit (512, src/gltf_limits.hpp), as objects
# and as arrays, so mutations explore both sides of it (the dictionary has nesting tokens too).
triangle="$root/testdata/AnimatedTriangle/AnimatedTriangle.gltf"
repeat() { local out=""; for ((k = 0; k < $2; ++k)); do out+=$1; done; printf '%s' "$out"; }
for depth in 510 512; do
  body=$(cat "$triangle")
  body=${body%\}*}  # drop the closing brace
  printf '%s,"extras":%s%s}\n' "$body" "$(repeat '[' $depth)" "$(repeat ']' $depth)" \
    > "$seeds/nested-arrays-$depth.gltf"
  printf '%s,"extras":%s0%s}\n' "$body" "$(repeat '{"a":' $depth)" "$(repeat '}' $depth)" \
    > "$seeds/nested-objects-$depth.gltf"
done

# A .gltf seed's external files (AnimatedCube.bin, its images) resolve here.
export ROTCLEAN_FUZZ_BASE="$root/testdata/AnimatedCube"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:allocator_may_return_null=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"

# -max_len 64 KiB: whole small rigs fit, and the mutator spends its time in JSON and animation
# data instead of flipping bytes deep inside 500 KB of mesh data (larger seeds are truncated,
# which is itself a useful seed). -malloc_limit_mb: no single allocation a 64 KiB input can
# justify comes near 256 MB; -rss_limit_mb bounds the process; -timeout per input.
log="$build/fuzz.log"
echo "rotclean_fuzz: running for ${seconds}s (log: $log)"
set +e
"$build/rotclean_fuzz" "$build/corpus" "$seeds" \
  -dict="$root/tests/fuzz/gltf.dict" -max_len=65536 -max_total_time="$seconds" \
  -timeout=10 -rss_limit_mb=1024 -malloc_limit_mb=256 -print_final_stats=1 \
  -artifact_prefix="$build/artifacts/" ${FUZZ_ARGS:-} > "$log" 2>&1
rc=$?
set -e
grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb)|^Done [0-9]+ runs' "$log" || true
if [ $rc -ne 0 ] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY: ' "$log"; then
  echo "rotclean_fuzz: FAILED (exit $rc); last lines of $log:" >&2
  tail -n 60 "$log" >&2
  ls -l "$build/artifacts" >&2 || true
  exit 1
fi
echo "rotclean_fuzz: OK, no crash, leak, timeout or sanitizer report in ${seconds}s"
