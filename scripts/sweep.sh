#!/usr/bin/env bash
# Runs a configuration over seeds and summarises it: the paper's comparisons are four seeds (0–3) per method.
#   scripts/sweep.sh DOMAIN "METHODS" "SEEDS" [extra cosil-train options...]
#   scripts/sweep.sh car-flag "cosil sac" "0 1 2 3" --env-steps 20000 --threads 1
# Runs go to runs/sweep/DOMAIN-METHOD-SEED; each method's summary (mean ± std) and learning curve
# (runs/sweep/DOMAIN-METHOD-curve.csv) are printed/written at the end. Uses the native build of the program.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 3 ] || { sed -n '2,7p' "$0"; exit 2; }
domain=$1 methods=$2 seeds=$3
shift 3
cmake --preset native >/dev/null
cmake --build --preset native -j "$(nproc)" --target cosil_cli >/dev/null
cosil=build/native/apps/cosil
for method in $methods; do
  for seed in $seeds; do
    $cosil train --domain "$domain" --method "$method" --seed "$seed" --out "runs/sweep/$domain-$method-$seed" "$@"
  done
done
for method in $methods; do
  dirs=()
  for seed in $seeds; do dirs+=("runs/sweep/$domain-$method-$seed"); done
  echo "== $domain $method"
  $cosil summarize "${dirs[@]}" --curve "runs/sweep/$domain-$method-curve.csv"
done
