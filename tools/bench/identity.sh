#!/usr/bin/env bash
# Whether a change kept rotclean's results: runs two rotclean binaries on the same inputs under
# several option sets and compares what they write, byte for byte, and their JSON reports (the
# run's `seconds`, `input` and `output` set aside). Prints one line per difference, then the
# count; exits 0 when nothing differs, 1 otherwise. A measuring tool for refactors and speed
# work, run by hand: build the reference from the commit to compare against (a worktree and a
# second build folder), e.g.
#
#   git worktree add /tmp/ref HEAD~3 && cmake -S /tmp/ref -B /tmp/ref/build && \
#     cmake --build /tmp/ref/build -j2 --target rotclean_cli
#   tools/bench/identity.sh /tmp/ref/build/rotclean build/rotclean [EXTRA_INPUT ...]
#
# Inputs: every testdata rig with a rotation channel, ../shared/rigs/BrainStem/BrainStem.glb and
# ../shared/mocap/pirouette.glb when present, and any EXTRA_INPUT (a rotclean_gen clip, say).
# IDENTITY_IGNORE="key1 key2": report keys also set aside (e.g. budget_evaluations, for a change
# that only saves evaluations).
set -uo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 OLD_ROTCLEAN NEW_ROTCLEAN [EXTRA_INPUT ...]" >&2
  exit 2
fi
old=$1
new=$2
shift 2
root="$(cd "$(dirname "$0")/../.." && pwd)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

inputs=()
for f in "$root"/testdata/*/*.glb "$root"/testdata/*/*.gltf; do
  case "$f" in *SimpleSparseAccessor* | *AnimatedMorphCube*) continue ;; esac  # no rotations
  inputs+=("$f")
done
for f in "$root/../shared/rigs/BrainStem/BrainStem.glb" "$root/../shared/mocap/pirouette.glb"; do
  [ -f "$f" ] && inputs+=("$f")
done
inputs+=("$@")

options=("" "--no-reduce --quantize float" "--player both" "--meshopt" "--max-error-mm 1"
  "--shared-times" "--drop-rest" "--quantize 8" "--rate 30")

strip='import json, os, sys
skip = {"seconds", "input", "output"} | set(os.environ.get("IDENTITY_IGNORE", "").split())
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in skip}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
a, b = (strip(json.load(open(p))) for p in sys.argv[1:3])
sys.exit(0 if a == b else 1)'

cases=0
differ=0
for f in "${inputs[@]}"; do
  for o in "${options[@]}"; do
    cases=$((cases + 1))
    # shellcheck disable=SC2086  # the option set is a list of words
    "$old" clean "$f" -o "$work/a.glb" $o -q --report "$work/a.json" 2>/dev/null
    ea=$?
    # shellcheck disable=SC2086
    "$new" clean "$f" -o "$work/b.glb" $o -q --report "$work/b.json" 2>/dev/null
    eb=$?
    if [ $ea -ne $eb ]; then
      echo "EXIT $ea vs $eb: $f $o"
      differ=$((differ + 1))
      continue
    fi
    [ $ea -ne 0 ] && continue
    if ! cmp -s "$work/a.glb" "$work/b.glb"; then
      echo "OUTPUT: $f $o"
      differ=$((differ + 1))
    fi
    if ! python3 -c "$strip" "$work/a.json" "$work/b.json"; then
      echo "REPORT: $f $o"
      differ=$((differ + 1))
    fi
  done
done
echo "$cases cases, $differ differences"
[ $differ -eq 0 ]
