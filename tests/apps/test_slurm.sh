#!/usr/bin/env bash
# cosil sweep --slurm against a real Slurm: a one-node cluster (scripts/slurm-single-node.sh: Debian's slurm-wlm
# and munge, no systemd) with a small MaxArraySize. A sweep of five tiny cells, one of which fails, is submitted
# as a job array packed to fit MaxArraySize; every finished cell's result files are there and `--status` (which
# reads the files, not Slurm's exit codes) counts four finished and one failed. Then a job cancelled in the middle
# (scancel: SIGTERM, then SIGKILL) is submitted again: the cancelled cell resumes and ends with the files of the
# same cell run locally, uninterrupted.
#   tests/apps/test_slurm.sh PATH_TO_COSIL PATH_TO_SLURM_SINGLE_NODE_SH
# Exit status 77 (ctest: skipped) when Slurm is not installed or this is not root — unless COSIL_REQUIRE_SLURM=1
# (CI), where that is a failure.
set -euo pipefail
cosil=$(realpath "$1")
cluster=$(realpath "$2")
skip() {
  if [ "${COSIL_REQUIRE_SLURM:-0}" = 1 ]; then echo "FAIL: $* (COSIL_REQUIRE_SLURM=1)" >&2; exit 1; fi
  echo "skipped: $*"; exit 77
}
[ "$(id -u)" = 0 ] || skip "slurmd runs as root"
for d in munged slurmctld slurmd sbatch squeue scontrol; do
  command -v "$d" > /dev/null || skip "$d is not installed (scripts/setup-debian.sh --slurm)"
done
dir=$(mktemp -d /tmp/cosil-test-slurm.XXXXXX)
chmod 755 "$dir"  # munged wants every folder above its socket searchable by all
export COSIL_SLURM_DIR=$dir/cluster COSIL_SLURM_MAX_ARRAY_SIZE=3 COSIL_SLURM_CPUS=2
# a free pair of ports for slurmctld and slurmd
for p in 6817 16817 26817 36817; do
  if ! (exec 3<> "/dev/tcp/127.0.0.1/$p") 2> /dev/null && ! (exec 3<> "/dev/tcp/127.0.0.1/$((p + 1))") 2> /dev/null; then
    export COSIL_SLURM_PORT=$p; break
  fi
done
[ -n "${COSIL_SLURM_PORT:-}" ] || { echo "FAIL: no free port pair for the test cluster" >&2; exit 1; }
trap 'bash "$cluster" down || true; rm -rf "$dir"' EXIT
passed=0
fail() {
  echo "FAIL: $*" >&2
  for f in "$dir"/out/logs/slurm-*.out; do [ -e "$f" ] && { echo "--- $f"; tail -5 "$f"; } >&2; done
  exit 1
}
ok() { echo "ok: $*"; passed=$((passed + 1)); }
bash "$cluster" up
. "$COSIL_SLURM_DIR/env"
wait_job() {  # wait_job ID: until it has left the queue, at most 300 s
  for _ in $(seq 300); do [ -z "$(squeue -h -j "$1" 2> /dev/null)" ] && return 0; sleep 1; done
  fail "job $1 still queued after 300 s: $(squeue)"
}
common='warmup_episodes = 1
updates_per_step = 0.02
batch_episodes = 4
eval_episodes = 1
eval_interval = 2
checkpoint_every = 1
mlp_hidden = 32'
cat > "$dir/tiny.toml" <<TOML
name = "tiny"
[budget]
env_steps = 400
[fixed]
$common
[[grid]]
domain = ["car-flag"]
method = ["cosil", "sac"]
seed = [0, 1]
[[grid]]
domain = ["minigrid-memory"]
method = ["dagger"]
memory_hidden = [16]
TOML
# an LSTM width the method table does not have: accepted by the sweep (an option of cosil train), refused by cosil
# train when the cell runs
out=$("$cosil" sweep "$dir/tiny.toml" --out "$dir/out" --slurm --cpus-per-task 1 --time 10:00) || fail "submission: $out"
echo "$out"
grep -q "5 cells to run as 3 array tasks of at most 2 cell(s) (the cluster's MaxArraySize (scontrol show config): 3)" <<< "$out" \
  || fail "not packed to the cluster's MaxArraySize: $out"
job=$(sed -n 's/^submitted job \([0-9]*\);.*/\1/p' <<< "$out")
[ -n "$job" ] || fail "no job id in: $out"
script=$(ls "$dir"/out/slurm/*/job.sbatch)
grep -qx "#SBATCH --array=0-2" "$script" || fail "the array: $(grep array "$script")"
[ "$(tr '\n' ' ' < "$(dirname "$script")/tasks.txt")" = "0-1 2-3 4 " ] || fail "tasks.txt: $(cat "$(dirname "$script")/tasks.txt")"
ok "5 cells packed into 3 array tasks (MaxArraySize 3 read from the cluster), submitted as job $job"
wait_job "$job"
for id in car-flag_cosil_seed-0 car-flag_cosil_seed-1 car-flag_sac_seed-0 car-flag_sac_seed-1; do
  for f in summary.json progress.csv policy.cosil checkpoint.cosil; do
    [ -s "$dir/out/$id/$f" ] || fail "cell $id has no $f"
  done
  grep -q '"interrupted": false' "$dir/out/$id/summary.json" || fail "cell $id did not finish"
done
for t in 0 1 2; do [ -s "$dir/out/logs/slurm-${job}_$t.out" ] || fail "no Slurm output of array task $t"; done
status=$("$cosil" sweep "$dir/tiny.toml" --out "$dir/out" --status)
grep -q "5 cells: 4 finished, 0 running, 0 started (will resume), 1 failed, 0 waiting" <<< "$status" || fail "--status: $status"
grep -q "failed: minigrid-memory_dagger_memory-hidden-16" <<< "$status" || fail "--status does not name the failed cell: $status"
grep -q "the lstm of the method table is 128 wide" "$dir/out/logs/minigrid-memory_dagger_memory-hidden-16.log" || fail "the failed cell's log"
ok "the array completed: 4 cells with every result file, the failing one reported failed by --status, with its log"
# submitted again, only the unfinished cell goes (and fails again)
out=$("$cosil" sweep "$dir/tiny.toml" --out "$dir/out" --slurm --cpus-per-task 1) || fail "second submission: $out"
grep -q "1 cells to run as 1 array tasks" <<< "$out" || fail "the second submission is not the failed cell alone: $out"
wait_job "$(sed -n 's/^submitted job \([0-9]*\);.*/\1/p' <<< "$out")"
grep -q "4 finished, 0 running, 0 started (will resume), 1 failed" <<< "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/out" --status)" \
  || fail "after the second submission"
ok "submitted again, only the unfinished cell is in the array"
# cancelled in the middle, then submitted again: the cell resumes to the files of an uninterrupted run
cat > "$dir/long.toml" <<TOML
name = "long"
[budget]
env_steps = 12000
[fixed]
$common
domain = "car-flag"
method = "cosil"
[grid]
seed = [3]
TOML
out=$("$cosil" sweep "$dir/long.toml" --out "$dir/long" --slurm --cpus-per-task 1) || fail "submission: $out"
job=$(sed -n 's/^submitted job \([0-9]*\);.*/\1/p' <<< "$out")
for _ in $(seq 600); do
  [ -e "$dir/long/seed-3/checkpoint.prev.cosil" ] && break
  sleep 0.1
done
[ -e "$dir/long/seed-3/checkpoint.prev.cosil" ] || fail "the long cell wrote no second checkpoint within 60 s"
scancel "$job"
wait_job "$job"
status=$("$cosil" sweep "$dir/long.toml" --out "$dir/long" --status)
grep -q "1 cells: 0 finished, 0 running, 1 started (will resume)" <<< "$status" || fail "after scancel: $status"
out=$("$cosil" sweep "$dir/long.toml" --out "$dir/long" --slurm --cpus-per-task 1) || fail "resubmission: $out"
wait_job "$(sed -n 's/^submitted job \([0-9]*\);.*/\1/p' <<< "$out")"
grep -q "(resumed)" "$dir"/long/logs/slurm-*.out || fail "the cell was not resumed"
"$cosil" sweep "$dir/long.toml" --out "$dir/local" --jobs 1 > "$dir/local.log" || fail "the local run: $(cat "$dir/local.log")"
cmp "$dir/long/seed-3/policy.cosil" "$dir/local/seed-3/policy.cosil" || fail "the resumed cell differs from the local run"
ok "scancel in the middle, submitted again: the cell resumes to the policy of the uninterrupted local run, byte for byte"
echo "slurm checks: $passed passed, 0 failed"
