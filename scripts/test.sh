#!/usr/bin/env bash
# Installs what the build needs, builds cosil's tests and runs the default (fast) test suite.
#   scripts/test.sh [PRESET]     PRESET = release (default), dev (ASan+UBSan), ci, ci-sanitize
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
scripts/setup-debian.sh
cmake --preset "$preset"
cmake --build --preset "$preset" -j "$(nproc)"
ctest --preset "$preset" -j "$(nproc)"
