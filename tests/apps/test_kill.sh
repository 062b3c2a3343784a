#!/usr/bin/env bash
# The kill -9 test (docs/reliability.md §2): a short cosil training run is killed with SIGKILL at random moments —
# every third trial exactly while a checkpoint is being written over an earlier one (as soon as its temporary
# file appears) — then
# resumed with `cosil train --resume`, itself killed once more in every other trial, until it completes. Each
# killed folder's files must all be readable (`cosil inspect`), and every completed run must end with the files
# of the same run never interrupted: policy.cosil byte for byte, progress.csv and summary.json identical except
# their wall-clock fields.
#   tests/apps/test_kill.sh PATH_TO_COSIL [TRIALS (default 3)] [SEED (default 1)]
set -euo pipefail
cosil=$1
trials=${2:-3}
RANDOM=${3:-1}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
run=(--domain car-flag --method cosil --seed 3 --threads 1 --warmup-episodes 1 --iterations 16 --updates-per-step 0.02
     --batch 4 --eval-episodes 1 --eval-interval 3 --checkpoint-every 1 --mlp-hidden 32)

t0=$(date +%s%N)
"$cosil" train "${run[@]}" --out "$dir/reference" >/dev/null
duration_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
echo "reference run: ${duration_ms} ms"

no_clock_progress() { cut -d, -f4 --complement "$1/progress.csv"; }
no_clock_summary() { grep -v -e wall_seconds -e _per_second -e cpu_seconds "$1/summary.json"; }
same_as_reference() {
  cmp -s "$dir/reference/policy.cosil" "$1/policy.cosil" || fail "$1: policy.cosil differs from the uninterrupted run's"
  diff <(no_clock_progress "$dir/reference") <(no_clock_progress "$1") >&2 || fail "$1: progress.csv differs"
  diff <(no_clock_summary "$dir/reference") <(no_clock_summary "$1") >&2 || fail "$1: summary.json differs"
}
# every file a killed run left must be readable: the atomic writes leave old or new, never torn
check_readable() {
  local f
  for f in policy.cosil checkpoint.cosil checkpoint.prev.cosil run.cfg; do
    [ -e "$1/$f" ] || continue
    "$cosil" inspect "$1/$f" >/dev/null 2>"$dir/inspect.log" || fail "$1/$f is corrupt after a kill: $(cat "$dir/inspect.log")"
    corrupt_checked=$((corrupt_checked + 1))
  done
  if [ -e "$1/progress.csv" ]; then
    awk -F, 'NR == 1 { n = NF } NF != n { exit 1 }' "$1/progress.csv" || fail "$1/progress.csv is torn after a kill"
  fi
}
# start a command in the background and kill -9 it: at a random moment, or while a checkpoint is written
kill_during() {  # kill_during MODE command...
  local mode=$1
  shift
  "$@" >"$dir/run.log" 2>&1 &
  local pid=$! out=${*: -1}
  if [ "$mode" = write ]; then
    while kill -0 "$pid" 2>/dev/null; do
      # a checkpoint write that replaces an earlier checkpoint (the first one would leave nothing to resume)
      if [ -e "$out/checkpoint.cosil" ] && compgen -G "$out/checkpoint.cosil.tmp*" >/dev/null; then
        kill -9 "$pid" 2>/dev/null && during_write=$((during_write + 1))
        break
      fi
    done
  else
    local ms=$(( RANDOM % (duration_ms * 9 / 10 + 1) ))
    sleep "$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))"
    kill -9 "$pid" 2>/dev/null && kills=$((kills + 1))
  fi
  wait "$pid" 2>/dev/null || true
}

kills=0 during_write=0 resumes=0 restarts=0 corrupt_checked=0
for trial in $(seq 1 "$trials"); do
  out="$dir/trial-$trial"
  if (( trial % 3 == 0 )); then kill_during write "$cosil" train "${run[@]}" --out "$out"
  else kill_during random "$cosil" train "${run[@]}" --out "$out"; fi
  check_readable "$out"
  second_kill=$(( trial % 2 ))
  for attempt in 1 2 3 4 5; do
    if [ ! -e "$out/checkpoint.cosil" ] && [ ! -e "$out/checkpoint.prev.cosil" ]; then
      # killed before its first checkpoint: nothing to resume, the run starts again
      restarts=$((restarts + 1))
      "$cosil" train "${run[@]}" --out "$out" --overwrite >/dev/null 2>"$dir/run.log" || fail "restart of $out: $(cat "$dir/run.log")"
      break
    fi
    if (( second_kill )); then
      second_kill=0
      kill_during random "$cosil" train --resume "$out"
      check_readable "$out"
      continue
    fi
    resumes=$((resumes + 1))
    "$cosil" train --resume "$out" >/dev/null 2>"$dir/run.log" || fail "resume of $out: $(cat "$dir/run.log")"
    break
  done
  [ -e "$out/summary.json" ] || fail "$out did not complete"
  same_as_reference "$out"
  echo "ok: trial $trial"
  rm -rf "$out"
done
echo "kill -9: $trials trials, $kills kills at random moments, $during_write during a checkpoint write; $resumes resumes," \
     "$restarts restarts before a first checkpoint; $corrupt_checked files checked after kills, 0 corrupt; 0 differences"
