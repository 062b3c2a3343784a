#!/usr/bin/env bash
# The README's main job: installs what the build needs, builds the cosil program (Release, -march=native) and
# trains COSIL on Car-Flag with a budget that ends in under 10 minutes on 2 cores. The run folder is
# runs/quickstart: progress.csv (one row per evaluation), summary.json, policy.cosil.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh --minimal
cmake --preset native >/dev/null
cmake --build --preset native -j "$(nproc)" --target cosil_cli
threads=$(nproc)
[ "$threads" -gt 2 ] && threads=2
exec build/native/apps/cosil train --domain car-flag --method cosil --seed 0 \
  --env-steps 8000 --updates-per-step 0.25 --threads "$threads" --out runs/quickstart "$@"
