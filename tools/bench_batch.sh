#!/usr/bin/env bash
# Measures how much faster `rotclean batch -j 2` cleans a folder of rigs than `-j 1`.
#
#   tools/bench_batch.sh [ROTCLEAN_BINARY] [COPIES] [RUNS]
#
# The folder: every rig in testdata/ (with its .bin and images) COPIES times (default 20), plus
# /work/shared/rigs/BrainStem/BrainStem.glb (or $BRAINSTEM) as many times when it exists; hard
# links, so it costs no disk. Each setting runs RUNS times (default 3), alternating, and the best
# time of each is kept (the least disturbed by other load on the machine). It also checks that the
# two settings wrote byte-identical trees. The issue asks for a ratio >= 1.7 on 2 cores.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-}"
if [[ -z "$bin" ]]; then
  for candidate in "$here"/build*/rotclean; do
    [[ -x "$candidate" ]] && bin="$candidate" && break
  done
fi
[[ -n "$bin" && -x "$bin" ]] || { echo "usage: $0 [ROTCLEAN_BINARY] [COPIES] [RUNS]" >&2; exit 2; }
copies="${2:-20}"
runs="${3:-3}"
brainstem="${BRAINSTEM:-/work/shared/rigs/BrainStem/BrainStem.glb}"

work="$(mktemp -d "${TMPDIR:-/tmp}/rotclean-bench-batch.XXXXXX")"
trap 'rm -rf "$work"' EXIT

for ((i = 0; i < copies; i++)); do
  mkdir -p "$work/lib/copy$i"
  cp -rl "$here/testdata/." "$work/lib/copy$i/" 2>/dev/null || cp -r "$here/testdata/." "$work/lib/copy$i/"
  if [[ -f "$brainstem" ]]; then
    mkdir -p "$work/lib/copy$i/BrainStem"
    ln "$brainstem" "$work/lib/copy$i/BrainStem/BrainStem.glb" 2>/dev/null ||
      cp "$brainstem" "$work/lib/copy$i/BrainStem/BrainStem.glb"
  fi
done
files="$(find "$work/lib" -name '*.glb' -o -name '*.gltf' | wc -l)"
echo "library: $files files ($copies copies of testdata$([[ -f "$brainstem" ]] && echo ' + BrainStem')), $(du -shL "$work/lib" | cut -f1)"

# Seconds one run takes (the exit code is ignored: a rig that fails fails in both settings).
run() {
  local jobs="$1" out="$work/out-j$1"
  rm -rf "$out"
  local t0 t1
  t0="$(date +%s.%N)"
  "$bin" batch "$work/lib" -o "$out" -j "$jobs" -q >/dev/null 2>&1 || true
  t1="$(date +%s.%N)"
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }'
}

run 2 >/dev/null  # warm the page cache
best1="" best2=""
for ((r = 0; r < runs; r++)); do
  t1="$(run 1)"
  t2="$(run 2)"
  echo "run $((r + 1)): -j 1 ${t1} s   -j 2 ${t2} s"
  best1="$(awk -v a="$t1" -v b="${best1:-$t1}" 'BEGIN { print (a < b ? a : b) }')"
  best2="$(awk -v a="$t2" -v b="${best2:-$t2}" 'BEGIN { print (a < b ? a : b) }')"
done

if diff -r "$work/out-j1" "$work/out-j2" >/dev/null; then
  echo "outputs: byte-identical for -j 1 and -j 2"
else
  echo "outputs: DIFFER between -j 1 and -j 2" >&2
  exit 1
fi
echo "cores available: $(nproc)"
awk -v a="$best1" -v b="$best2" -v n="$files" 'BEGIN {
  printf "best -j 1: %.3f s (%.1f files/s)\nbest -j 2: %.3f s (%.1f files/s)\n", a, n / a, b, n / b
  printf "speed-up -j 2 / -j 1: %.2fx\n", a / b
}'
