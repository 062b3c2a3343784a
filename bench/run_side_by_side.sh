#!/bin/bash
# Runs cosil-bench and the PyTorch reference scripts alternately, same session, same cases (docs/performance.md).
# Needs the bench preset built and scripts/setup-debian.sh --bench. Output: JSON lines; tools/bench_table.py formats them.
cd "$(dirname "$0")/.."
B=./build/bench/bench/cosil-bench
T=${TORCH_BENCH:-../shared/bench}
export LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-openmp
$B peak --threads 1; $B peak --threads 2
for mem in lstm gru; do for len in full mix; do for th in 1 2; do
  $B sequence --memory $mem --lengths $len --threads $th --warmup 3 --iters 10
  /usr/bin/python3 $T/torch_sequence_model.py --memory $mem --lengths $len --threads $th --warmup 3 --iters 10
done; done; done
for case in car-flag minigrid-memory bumps-1d lunarlander-p; do for len in full mix; do for th in 1 2; do
  $B update --case $case --lengths $len --threads $th --warmup 3 --iters 10
  /usr/bin/python3 $T/torch_cosil_update.py --case $case --lengths $len --threads $th --warmup 3 --iters 10 --json
done; done; done
for th in 1 2; do
  $B update --case car-flag --method sac --threads $th --warmup 3 --iters 10
  /usr/bin/python3 $T/torch_cosil_update.py --case car-flag --method sac --threads $th --warmup 3 --iters 10 --json
  $B update --case car-flag --memory gru --threads $th --warmup 3 --iters 10
  /usr/bin/python3 $T/torch_cosil_update.py --case car-flag --memory gru --threads $th --warmup 3 --iters 10 --json
done
