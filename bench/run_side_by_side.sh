#!/bin/bash
# Runs cosil-bench and the PyTorch reference scripts alternately, same session, same cases (docs/performance.md).
# Needs the bench preset built and scripts/setup-debian.sh --bench. Output: JSON lines; tools/bench_table.py formats them.
#   bench/run_side_by_side.sh            every table of docs/performance.md
#   bench/run_side_by_side.sh methods    only the TD3 / DAgger rows, with the COSIL Car-Flag rows as this session's baseline
#   bench/run_side_by_side.sh hybrids    only the BC+SAC / BC2SAC / ADV-Off rows, with SAC and COSIL as the baseline
#   bench/run_side_by_side.sh pixels     the convolutional cases (Block-Picking, Minigrid-Memory) with the convolutions'
#                                        two product paths (--conv packed | implicit) beside PyTorch, two rounds
#   bench/run_side_by_side.sh products   the vector domains' updates (Car-Flag, Bumps-1D, LunarLander-P) on the two
#                                        float product kernels (--products eigen | cosil) beside PyTorch, two rounds;
#                                        COSIL_BENCH=build/release/bench/cosil-bench times the plain Release build
#   bench/run_side_by_side.sh advisor    ADV-Off against BC+SAC (the same update without the auxiliary head), six
#                                        alternations of 20 updates each, Bumps-1D and Car-Flag, full length, 1 thread
#   bench/run_side_by_side.sh before-after
#                                        the first table's cases (sequence, update) on two builds alternated — the
#                                        one of COSIL_BENCH_BEFORE (a cosil-bench of an older commit), then
#                                        COSIL_BENCH — each pair beside PyTorch; then `cosil-bench train` of both
#                                        builds on Car-Flag, Minigrid-Memory and Bumps-1D at the paper's rho (1),
#                                        1 and 2 threads. Lines carry "build": "before" | "after"
cd "$(dirname "$0")/.."
B=${COSIL_BENCH:-./build/bench/bench/cosil-bench}
T=${TORCH_BENCH:-../shared/bench}
export LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-openmp
$B peak --threads 1; $B peak --threads 2
methods() {  # TD3 and DAgger beside bench/torch_method_update.py; COSIL on Car-Flag as the baseline of the same session
  for len in full mix; do for th in 1 2; do
    $B update --case car-flag --lengths $len --threads $th --warmup 3 --iters 10
    /usr/bin/python3 $T/torch_cosil_update.py --case car-flag --lengths $len --threads $th --warmup 3 --iters 10 --json
    for spec in "td3 car-flag" "dagger car-flag" "dagger bumps-1d"; do
      set -- $spec
      $B update --method $1 --case $2 --lengths $len --threads $th --warmup 3 --iters 10
      /usr/bin/python3 bench/torch_method_update.py --method $1 --case $2 --lengths $len --threads $th --warmup 3 --iters 10 --json
    done
  done; done
}
hybrids() {  # BC+SAC, BC2SAC (BC phase), ADV-Off beside bench/torch_method_update.py; SAC(-D) and COSIL as the baseline
  for len in full mix; do for th in 1 2; do for case in car-flag bumps-1d; do
    for m in cosil sac; do
      $B update --method $m --case $case --lengths $len --threads $th --warmup 3 --iters 10
      /usr/bin/python3 $T/torch_cosil_update.py --method $m --case $case --lengths $len --threads $th --warmup 3 --iters 10 --json
    done
    for m in bc+sac bc2sac adv-off; do
      $B update --method $m --case $case --lengths $len --threads $th --warmup 3 --iters 10
      /usr/bin/python3 bench/torch_method_update.py --method $m --case $case --lengths $len --threads $th --warmup 3 --iters 10 --json
    done
  done; done; done
}
advisor() {  # what the auxiliary head costs: the two methods alternate, so that drifts of the VM hit both alike
  for case in bumps-1d car-flag; do for rep in 1 2 3 4 5 6; do for m in bc+sac adv-off; do
    $B update --method $m --case $case --lengths full --threads 1 --warmup 3 --iters 20
  done; done; done
}
pixels() {  # cosil/nn/conv_kernels.hpp against the packed path it replaces, alternated with PyTorch
  for round in 1 2; do for len in full mix; do for th in 1 2; do
    for conv in packed implicit; do
      $B update --case block-picking --conv $conv --batch 32 --lengths $len --threads $th --warmup 1 --iters 3
    done
    /usr/bin/python3 $T/torch_cosil_update.py --case block-picking --batch 32 --lengths $len --threads $th --warmup 1 --iters 3 --json
    for conv in packed implicit; do
      $B update --case minigrid-memory --conv $conv --lengths $len --threads $th --warmup 3 --iters 10
    done
    /usr/bin/python3 $T/torch_cosil_update.py --case minigrid-memory --lengths $len --threads $th --warmup 3 --iters 10 --json
  done; done; done
}
products() {  # cosil/nn/gemm_kernels.hpp against Eigen's GEBP kernel, alternated with PyTorch
  for round in 1 2; do for len in full mix; do for th in 1 2; do for case in car-flag bumps-1d lunarlander-p; do
    for p in eigen cosil; do
      $B update --case $case --products $p --lengths $len --threads $th --warmup 3 --iters 10
    done
    /usr/bin/python3 $T/torch_cosil_update.py --case $case --lengths $len --threads $th --warmup 3 --iters 10 --json
  done; done; done; done
}
before_after() {  # issue #15's before/after: every case of the first table on two builds, alternated
  local A=${COSIL_BENCH_BEFORE:?set COSIL_BENCH_BEFORE to an older build of cosil-bench}
  tag() { sed "s/^{/{\"build\": \"$1\", /"; }
  $A peak --threads 1 | tag before; $A peak --threads 2 | tag before
  for mem in lstm gru; do for len in full mix; do for th in 1 2; do
    $A sequence --memory $mem --lengths $len --threads $th --warmup 3 --iters 10 | tag before
    $B sequence --memory $mem --lengths $len --threads $th --warmup 3 --iters 10 | tag after
    /usr/bin/python3 $T/torch_sequence_model.py --memory $mem --lengths $len --threads $th --warmup 3 --iters 10
  done; done; done
  for spec in "car-flag cosil lstm" "minigrid-memory cosil lstm" "bumps-1d cosil lstm" "lunarlander-p cosil lstm" \
              "car-flag sac lstm" "car-flag cosil gru"; do
    set -- $spec
    for len in full mix; do for th in 1 2; do
      [ "$2/$3" != cosil/lstm ] && [ $len = mix ] && continue  # the first table has the SAC and GRU rows at full length only
      $A update --case $1 --method $2 --memory $3 --lengths $len --threads $th --warmup 3 --iters 10 | tag before
      $B update --case $1 --method $2 --memory $3 --lengths $len --threads $th --warmup 3 --iters 10 | tag after
      /usr/bin/python3 $T/torch_cosil_update.py --case $1 --method $2 --memory $3 --lengths $len --threads $th --warmup 3 --iters 10 --json
    done; done
  done
  for spec in "car-flag 1200" "minigrid-memory 1000" "bumps-1d 1000"; do
    set -- $spec
    for th in 1 2; do
      $A train --domain $1 --method cosil --env-steps $2 --updates-per-step 1 --threads $th | tag before
      $B train --domain $1 --method cosil --env-steps $2 --updates-per-step 1 --threads $th | tag after
    done
  done
}
if [ "${1:-all}" = before-after ]; then before_after; exit 0; fi
if [ "${1:-all}" = products ]; then products; exit 0; fi
if [ "${1:-all}" = pixels ]; then pixels; exit 0; fi
if [ "${1:-all}" = advisor ]; then advisor; exit 0; fi
if [ "${1:-all}" = methods ]; then methods; exit 0; fi
if [ "${1:-all}" = hybrids ]; then hybrids; exit 0; fi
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
methods
hybrids
