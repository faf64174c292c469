#!/usr/bin/env bash
# Robustness stage of CI: the whole test suite under ASan + UBSan, then a minute of fuzzing.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/tools/sanitize.sh"
"$here/tools/fuzz.sh" "${ROTCLEAN_FUZZ_SECONDS:-60}"
