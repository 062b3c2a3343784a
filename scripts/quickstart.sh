#!/usr/bin/env bash
# The README's main job: installs what the build needs, builds the cosil program (Release; no -march: the products
# choose their AVX2 / AVX-512 kernels at run time, so the binary also runs on another x86-64 machine) and
# trains COSIL on Car-Flag with a budget that ends in under 10 minutes on 2 cores, then draws its learning curve
# (success and alpha against environment steps, with the state expert's and a random policy's success) to
# runs/quickstart/curve.png. The run folder is runs/quickstart: progress.csv (one row per evaluation),
# summary.json, policy.cosil, checkpoint.cosil (cosil train --resume runs/quickstart continues a killed run).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh --minimal  # (includes gnuplot, which cosil plot drives)
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target cosil_cli
threads=$(nproc)
[ "$threads" -gt 2 ] && threads=2
build/release/apps/cosil train --domain car-flag --method cosil --seed 0 \
  --env-steps 8000 --updates-per-step 0.25 --threads "$threads" --out runs/quickstart "$@"
build/release/apps/cosil plot runs/quickstart --out runs/quickstart/curve.png --metric success,alpha \
  --title "COSIL on Car-Flag, seed 0, 8,000 environment steps (the quick start)"
echo "learning curve: runs/quickstart/curve.png"
