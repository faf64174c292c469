#!/usr/bin/env bash
# Builds everything with AddressSanitizer + UndefinedBehaviorSanitizer (-DROTCLEAN_SANITIZE=ON,
# -fno-sanitize-recover) into build-asan/ and runs the whole CTest suite there. The CLI the
# end-to-end tests start is instrumented too. Prints the number of tests run; fails on any
# failure or sanitizer report.
#
#   tools/sanitize.sh
#
# Environment: SANITIZE_JOBS (build and test parallelism, default 2).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-asan"
jobs=${SANITIZE_JOBS:-2}

# -O1 -g1: the usual optimization for ASan (half the compile time of -O2 -g on this code, and
# the line tables the reports need); the build is the longest step of CI.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DROTCLEAN_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DROTCLEAN_BENCH=OFF > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j"$jobs" > "$build.build.log" 2>&1 || { tail -n 60 "$build.build.log"; exit 1; }

# A sanitizer report exits with its own code (not 1, which the malformed-file tests expect from
# a clean refusal), so a report in a child process can never pass for an error message.
export ASAN_OPTIONS="detect_leaks=1:exitcode=86${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=87${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export ROTCLEAN_SANITIZED=1
# Per-test timeout: tests/CMakeLists.txt (15 minutes under ROTCLEAN_SANITIZE, 5 otherwise).
log="$build/ctest.log"
set +e
(cd "$build" && ctest --output-on-failure -j"$jobs") > "$log" 2>&1
rc=$?
set -e
count=$(grep -oE 'tests passed, [0-9]+ tests failed out of [0-9]+' "$log" | grep -oE '[0-9]+$' || echo 0)
if [ $rc -ne 0 ] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:' "$log"; then
  grep -E 'Failed|\*\*\*|ERROR: |runtime error:' "$log" | head -n 40 >&2 || true
  tail -n 40 "$log" >&2
  echo "sanitize: FAILED ($count tests run under ASan+UBSan; log: $log)" >&2
  exit 1
fi
echo "sanitize: OK, $count tests passed under AddressSanitizer + UBSan"
