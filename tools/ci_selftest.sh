#!/usr/bin/env bash
# Shows that .ci/run fails when any step of the README's test command fails, and that nothing
# after it (the robustness stage) runs then. For each step it builds a throw-away tree holding
# the real .ci/run, verbatim, beside stubs: a tools/setup.sh and a .ci/robustness.sh that log
# that they ran, and a tiny CMake project (no compiler) that is broken at the step under test --
# setup exits 1, configure hits FATAL_ERROR, the build runs a failing command, a test fails.
# A last tree breaks nothing and must pass with the robustness stage run. It also checks that
# the README's test command is the one .ci/run runs. About 5 seconds; no real build.
#
#   tools/ci_selftest.sh          # exit 0 when .ci/run behaves, 1 with the reason otherwise
#
# Test CiSelftest.EveryFailingStepFailsTheRun runs it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failed=0
fail() { echo "ci_selftest: FAILED: $*" >&2; failed=1; }

# The README's test command (the line after "**Build and run every test**" and its ```sh) is
# the command .ci/run runs, with only the status check after it.
readme_cmd=$(awk '/^\*\*Build and run every test\*\*/ {f = 1} f && /^```sh/ {getline; print; exit}' \
  "$root/README.md")
[ -n "$readme_cmd" ] || fail "README.md has no 'Build and run every test' command"
grep -qxF -- "$readme_cmd || exit \$?" "$root/.ci/run" ||
  fail ".ci/run does not run the README's test command: $readme_cmd"

# make_tree NAME SETUP_STATUS CMAKE_BODY: a tree whose CMakeLists.txt is CMAKE_BODY.
make_tree() {
  local t="$work/$1"
  mkdir -p "$t/.ci" "$t/tools"
  cp "$root/.ci/run" "$t/.ci/run"
  printf '#!/bin/sh\necho setup >> "%s/stages"\nexit %s\n' "$t" "$2" > "$t/tools/setup.sh"
  printf '#!/bin/sh\necho robustness >> "%s/stages"\n' "$t" > "$t/.ci/robustness.sh"
  chmod +x "$t/.ci/run" "$t/tools/setup.sh" "$t/.ci/robustness.sh"
  printf 'cmake_minimum_required(VERSION 3.16)\nproject(ci_selftest NONE)\nenable_testing()\n%s\n' \
    "$3" > "$t/CMakeLists.txt"
  : > "$t/stages"
}

ok_build='add_custom_target(ok ALL COMMAND ${CMAKE_COMMAND} -E true)'
ok_test='add_test(NAME ok COMMAND ${CMAKE_COMMAND} -E true)'
# name | setup status | CMakeLists body | expect: "red" or "green"
run_case() {
  local name=$1 setup=$2 body=$3 expect=$4
  make_tree "$name" "$setup" "$body"
  local rc=0
  bash "$work/$name/.ci/run" > "$work/$name.log" 2>&1 < /dev/null || rc=$?
  local stages
  stages=$(tr '\n' ' ' < "$work/$name/stages")
  if [ "$expect" = red ]; then
    [ $rc -ne 0 ] || fail "$name: .ci/run exited 0 (stages run: $stages)"
    if grep -q robustness "$work/$name/stages"; then
      fail "$name: the robustness stage ran after a failed step"
    fi
  else
    [ $rc -eq 0 ] || { fail "$name: .ci/run exited $rc"; tail -n 20 "$work/$name.log" >&2; }
    grep -q robustness "$work/$name/stages" || fail "$name: the robustness stage did not run"
  fi
  echo "ci_selftest: $name: exit $rc, stages run: ${stages:-none}"
}

run_case setup-fails 1 "$ok_build
$ok_test" red
run_case configure-fails 0 'message(FATAL_ERROR "deliberately broken configure")' red
run_case build-fails 0 "add_custom_target(boom ALL COMMAND \${CMAKE_COMMAND} -E false)
$ok_test" red
run_case test-fails 0 "$ok_build
add_test(NAME boom COMMAND \${CMAKE_COMMAND} -E false)" red
run_case all-pass 0 "$ok_build
$ok_test" green

if [ $failed -ne 0 ]; then exit 1; fi
echo "ci_selftest: OK, every failing step fails .ci/run before the robustness stage"
