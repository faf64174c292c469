#!/usr/bin/env bash
# Installs everything rotclean needs to build and test on a fresh Debian machine:
# the C++ libraries and compilers (Debian packages; clang and its runtime for the fuzzer; GNU
# parallel, which the sharding test runs `batch --shard` through) and the
# pinned npm tools the tests use as judges (the Khronos glTF validator, three.js).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
pkgs=(cmake g++ pkg-config libtinygltf-dev libglm-dev libeigen3-dev libgtest-dev libgmock-dev
      libbenchmark-dev libcli11-dev nlohmann-json3-dev libmeshoptimizer-dev clang libclang-rt-14-dev nodejs npm
      parallel)
missing=()
for p in "${pkgs[@]}"; do
  # nodejs builds from other sources (e.g. NodeSource) bundle npm and conflict with Debian's npm.
  if [ "$p" = npm ] && command -v npm > /dev/null; then continue; fi
  if [ "$p" = nodejs ] && command -v node > /dev/null; then continue; fi
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi
# Pinned npm tools the tests use as independent judges: the Khronos validator and three.js.
if [ "${ROTCLEAN_NO_NPM:-0}" != 1 ]; then
  for tool in validator threejs; do
    if [ ! -d "$here/$tool/node_modules" ]; then
      (cd "$here/$tool" && npm ci --no-audit --no-fund --loglevel=error)
    fi
  done
fi
