#!/usr/bin/env bash
# cosil sweep end to end (apps/cosil/sweep.hpp): a grid of tiny Car-Flag runs expands in a stable order with stable
# ids, runs on the local pool, is skipped when run again; a sweep killed in the middle (sweep and runs, SIGKILL)
# continues where it was — finished cells skipped, unfinished ones resumed — to the same files as the cells of a
# sweep never killed; a failing cell is reported with its log and the others finish; --budget-scale scales the
# budget; bad sweep files are refused naming the file, the line and the key.
# And the paper's experiments (experiments/*.toml) expand into their cells.
#   tests/apps/test_sweep.sh PATH_TO_COSIL EXPERIMENTS_DIR
set -euo pipefail
cosil=$1
experiments=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
passed=0
fail() { echo "FAIL: $*" >&2; exit 1; }
ok() { echo "ok: $*"; passed=$((passed + 1)); }
cat > "$dir/tiny.toml" <<'TOML'
# four tiny runs: two methods x two seeds
name = "tiny"
[budget]
env_steps = 800
[fixed]
domain = "car-flag"
warmup_episodes = 1
updates_per_step = 0.02
batch_episodes = 4
eval_episodes = 1
eval_interval = 2
checkpoint_every = 1
mlp_hidden = 32
[grid]
seed = [0, 1]
method = ["cosil", "sac"]
TOML
ids=$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --list | awk '{print $2}' | tr '\n' ' ')
[ "$ids" = "cosil_seed-0 cosil_seed-1 sac_seed-0 sac_seed-1 " ] || fail "cells or their order: $ids"
grep -q -- "--env-steps 800 " <<< "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --list)" || fail "--list does not show the budget"
grep -q -- "--env-steps 400 " <<< "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --list --budget-scale 0.5)" || fail "--budget-scale 0.5"
ok "the grid expands method-major, seed last, with ids from the values; --budget-scale halves the budget"
"$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --jobs 2 > "$dir/a.log" || fail "the sweep failed: $(cat "$dir/a.log")"
for id in cosil_seed-0 cosil_seed-1 sac_seed-0 sac_seed-1; do
  grep -q '"interrupted": false' "$dir/a/$id/summary.json" || fail "cell $id did not finish"
done
grep -q "^method=sac$" "$dir/a/sac_seed-1/run.cfg" && grep -q "^seed=1$" "$dir/a/sac_seed-1/run.cfg" || fail "cell options"
ok "a sweep of 4 tiny runs completes on 2 jobs, one run folder per cell"
grep -q "4 finished, 0 to run" <<< "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a")" || fail "a finished sweep is run again"
grep -q "4 cells: 4 finished" <<< "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --status)" || fail "--status of a finished sweep"
ok "run again, a finished sweep skips every cell; --status counts them"
# killed in the middle: the sweep and its run, by SIGKILL (the sweep frozen first, so that it starts nothing more)
"$cosil" sweep "$dir/tiny.toml" --out "$dir/b" --jobs 1 > "$dir/b.log" 2>&1 &
sweep_pid=$!
for _ in $(seq 300); do
  [ -e "$dir/b/cosil_seed-1/checkpoint.cosil" ] && break
  sleep 0.05
done
kill -STOP "$sweep_pid"
children=$(pgrep -P "$sweep_pid" || true)
kill -9 $children "$sweep_pid" 2>/dev/null || true
wait "$sweep_pid" 2>/dev/null || true
# SIGKILL is delivered asynchronously: a loaded machine can take a moment to end the run (CI once saw it still
# running here). Wait until each child is gone or a zombie (which holds no lock), at most 10 s.
for child in $children; do
  for _ in $(seq 200); do
    state=$(sed 's/.*) //' "/proc/$child/stat" 2>/dev/null | cut -d' ' -f1 || true)
    [ -z "$state" ] || [ "$state" = Z ] || [ "$state" = X ] && break
    sleep 0.05
  done
done
"$cosil" sweep "$dir/tiny.toml" --out "$dir/b" --status > "$dir/status.log"
grep -q "1 finished, 0 running, 1 started (will resume)" "$dir/status.log" || fail "--status after the kill: $(cat "$dir/status.log")"
"$cosil" sweep "$dir/tiny.toml" --out "$dir/b" --jobs 1 > "$dir/b2.log" || fail "the sweep does not continue: $(cat "$dir/b2.log")"
grep -q "start  cosil_seed-1 (resumed)" "$dir/b2.log" || fail "the unfinished cell was not resumed: $(cat "$dir/b2.log")"
grep -q "start  cosil_seed-0" "$dir/b2.log" && fail "a finished cell was run again"
for id in cosil_seed-0 cosil_seed-1 sac_seed-0 sac_seed-1; do
  cmp -s "$dir/a/$id/policy.cosil" "$dir/b/$id/policy.cosil" || fail "cell $id differs from the sweep never killed"
done
ok "a sweep killed by SIGKILL continues: the finished cell skipped, the unfinished one resumed, the same files"
# a failing cell (an LSTM width the method table does not have: refused by cosil train when the cell runs) is
# reported with its log; the others finish
cat > "$dir/fails.toml" <<'TOML'
[budget]
env_steps = 300
[fixed]
domain = "minigrid-memory"
warmup_episodes = 1
updates_per_step = 0.02
batch_episodes = 4
eval_episodes = 1
mlp_hidden = 32
[[grid]]
method = ["dagger"]
memory_hidden = [16]
[[grid]]
method = ["cosil"]
TOML
if "$cosil" sweep "$dir/fails.toml" --out "$dir/c" > "$dir/c.log" 2>&1; then fail "a sweep with a failing cell exits 0"; fi
grep -q "FAILED dagger_memory-hidden-16" "$dir/c.log" || fail "the failed cell is not reported: $(cat "$dir/c.log")"
grep -q "the lstm of the method table is 128 wide" "$dir/c.log" || fail "the failed cell's log is not shown"
grep -q '"interrupted": false' "$dir/c/cosil/summary.json" || fail "the other cell did not finish"
grep -q "1 failed" <<< "$("$cosil" sweep "$dir/fails.toml" --out "$dir/c" --status)" || fail "--status does not count the failure"
ok "a failing cell is reported with its log, the others finish, --status counts it"
# --cells takes a subset: listed, counted and run alone
grep -q "^   1  cosil_seed-1 .*^   3  sac_seed-1" <<< "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --list --cells 1,3 | tr '\n' '^')" \
  || fail "--list --cells 1,3: $("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --list --cells 1,3)"
[ "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --list --cells 0-2,1 | wc -l)" = 3 ] || fail "--cells 0-2,1 is not 3 cells"
order=$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --list --cells 3,0-1,3 | awk '{print $1}' | tr '\n' ' ')
[ "$order" = "3 0 1 " ] || fail "--cells 3,0-1,3 lists cells '$order', not 3 0 1 (the order given, each once)"
grep -q "(cells 2-3 of 4): 2 cells: 2 finished" <<< "$("$cosil" sweep "$dir/tiny.toml" --out "$dir/a" --status --cells 2-3)" || fail "--status --cells"
"$cosil" sweep "$dir/tiny.toml" --out "$dir/d" --cells 2 --jobs 1 > "$dir/d.log" || fail "--cells 2: $(cat "$dir/d.log")"
[ -e "$dir/d/sac_seed-0/summary.json" ] && [ ! -e "$dir/d/cosil_seed-0" ] || fail "--cells 2 ran other cells: $(ls "$dir/d")"
cmp -s "$dir/a/sac_seed-0/policy.cosil" "$dir/d/sac_seed-0/policy.cosil" || fail "a cell run alone differs from the same cell in the whole sweep"
for bad in "4:cell 4 does not exist (the sweep has cells 0 to 3)" "2-1:the range 2-1 is empty" "x:'x' is not a cell index" "1,,2:'' is not a cell index"; do
  if msg=$("$cosil" sweep "$dir/tiny.toml" --list --cells "${bad%%:*}" 2>&1); then fail "--cells ${bad%%:*} accepted"; fi
  grep -qF -- "${bad#*:}" <<< "$msg" || fail "--cells ${bad%%:*}: $msg"
done
ok "--cells 1,3 / 0-2 / 2 take those cells, 3,0-1 in that order (a cell run alone gives the same files); bad lists refused naming the value"
# --slurm --dry-run: the job array for a grid larger than MaxArraySize is packed (no cluster needed to write it)
{
  printf 'name = "big"\n[budget]\nenv_steps = 1000\n[fixed]\ndomain = "car-flag"\n[grid]\n'
  printf 'method = ["cosil", "sac", "td3", "dagger", "bc+sac", "bc2sac", "adv-off"]\n'
  printf 'target_divergence = [%s]\n' "$(seq -s ', ' 0.5 0.1 1.5)"
  printf 'seed = [%s]\n' "$(seq -s ', ' 0 33)"
} > "$dir/big.toml"
n=$("$cosil" sweep "$dir/big.toml" --list --out "$dir/big" | wc -l)
[ "$n" = 2618 ] || fail "the big grid has $n cells, not 7 x 11 x 34 = 2618"
out=$("$cosil" sweep "$dir/big.toml" --out "$dir/big" --slurm --dry-run --max-array-size 1001 --time 2:00:00 --partition short \
      --cpus-per-task 2 --threads-per-run 1 --max-parallel 64 --sbatch-option --mem=2G) || fail "--dry-run: $out"
grep -q "2618 cells to run as 873 array tasks of at most 3 cell(s) (--max-array-size: 1001), 2 cpu(s) per task" <<< "$out" || fail "packing: $out"
grep -q "not submitted (--dry-run); to submit: sbatch --parsable" <<< "$out" || fail "--dry-run says how to submit: $out"
job=$(ls "$dir"/big/slurm/*/job.sbatch)
for line in "#SBATCH --array=0-872%64" "#SBATCH --cpus-per-task=2" "#SBATCH --time=2:00:00" "#SBATCH --partition=short" "#SBATCH --mem=2G" \
            "#SBATCH --output=$(realpath "$dir")/big/logs/slurm-%A_%a.out"; do
  grep -qxF -- "$line" "$job" || fail "the job script lacks '$line': $(cat "$job")"
done
grep -q -- "--jobs 2 --no-pin --cells \"\$cells\"" "$job" || fail "each task runs its cells 2 at a time, unpinned: $(tail -1 "$job")"
tasks=$(dirname "$job")/tasks.txt
[ "$(wc -l < "$tasks")" = 873 ] && [ "$(head -1 "$tasks")" = 0-2 ] && [ "$(tail -1 "$tasks")" = 2616-2617 ] || fail "tasks.txt: $(head -2 "$tasks") ... $(tail -1 "$tasks")"
cmp -s "$dir/big.toml" "$(dirname "$job")/big.toml" || fail "the job's copy of the sweep file"
bash -n "$job" || fail "the job script is not valid bash"
[ -d "$dir/big/logs" ] || fail "the log folder must exist before sbatch runs (Slurm writes the output there)"
if msg=$("$cosil" sweep "$dir/big.toml" --out "$dir/big" --slurm --dry-run --cpus-per-task 3 --threads-per-run 2 2>&1); then fail "3 cpus for 2-thread runs accepted"; fi
grep -q "is not a multiple of --threads-per-run 2" <<< "$msg" || fail "$msg"
if msg=$("$cosil" sweep "$dir/big.toml" --out "$dir/big" --slurm --partition "a b" 2>&1); then fail "a partition with a space accepted"; fi
grep -q "must be one word" <<< "$msg" || fail "$msg"
out=$("$cosil" sweep "$dir/big.toml" --out "$dir/big-part" --slurm --dry-run --cells 10-15 --max-array-size 4) || fail "--cells with --slurm: $out"
grep -q "6 cells to run as 3 array tasks of at most 2 cell(s)" <<< "$out" || fail "--slurm --cells 10-15: $out"
[ "$(tr '\n' ' ' < "$(dirname "$(ls "$dir"/big-part/slurm/*/job.sbatch)")/tasks.txt")" = "10-11 12-13 14-15 " ] || fail "tasks.txt of --cells 10-15"
ok "--slurm --dry-run: 2,618 cells packed 3 per task into an array of 873 (< MaxArraySize 1001), the script's settings, its cells"
# bad sweep files: the file, the line and the key
expect_refusal() {  # expect_refusal TEXT FILE_CONTENT
  printf '%s\n' "$2" > "$dir/bad.toml"
  if msg=$("$cosil" sweep "$dir/bad.toml" --list 2>&1); then fail "accepted: $2"; fi
  echo "$msg" | grep -qF -- "$1" || fail "the refusal does not say '$1': $msg"
  ok "refused: $1"
}
expect_refusal "bad.toml:2: colour: unknown key" $'name = "x"\ncolour = "blue"\n[grid]\nseed = [0]'
expect_refusal "bad.toml:3: fixed.lr_actor: not an option of cosil train" $'[fixed]\ndomain = "car-flag"\nlr_actor = [0.1]\n[grid]\nseed = [0]'
expect_refusal "bad.toml:4: grid.method: --method = 'soc'" $'[fixed]\ndomain = "car-flag"\n[grid]\nmethod = ["soc"]'
expect_refusal "bad.toml:2: grid.domain: --domain = 'mars'" $'[grid]\ndomain = ["mars"]'
expect_refusal "bad.toml:4: grid.method: cell td3: --method = 'td3': supports continuous actions only, and minigrid-memory's are discrete" \
  $'[fixed]\ndomain = "minigrid-memory"\n[grid]\nmethod = ["cosil", "td3"]'
expect_refusal "bad.toml:4: grid.seed: an empty list makes an empty grid" $'[fixed]\ndomain = "car-flag"\n[grid]\nseed = []'
expect_refusal "no [grid]" $'[fixed]\ndomain = "car-flag"'
expect_refusal "bad.toml:2: budget.env_steps: must be an integer >= 1" $'[budget]\nenv_steps = "many"\n[fixed]\ndomain = "car-flag"\n[grid]\nseed = [0]'
expect_refusal "bad.toml:4: grid.seed: mixes values of different types" $'[fixed]\ndomain = "car-flag"\n[grid]\nseed = [0, "one"]'
expect_refusal "the value '0' twice would make duplicate cells" $'[fixed]\ndomain = "car-flag"\n[grid]\nseed = [0, 0]'
expect_refusal "grid.threads: set by the sweep" $'[fixed]\ndomain = "car-flag"\n[grid]\nthreads = [1, 2]'
expect_refusal "bad.toml:3:" $'[grid]\nseed = [0,\n= 1'
expect_refusal "bad.toml:2: expected a table name" $'seed = 1\n[~grid]'
expect_refusal "bad.toml:2: expected a value (a string, a number, true, false or a list), not '}'" $'[grid]\nseed = [2,}'
expect_refusal "bad.toml:1: escapes" $'name = "a\\tb"\n[grid]\nseed = [0]'
expect_refusal "bad.toml:2: a byte 195: sweep files are ASCII" $'[grid]\nseed = [0] # \xc3\xa9t\xc3\xa9'
# the paper's experiments: each file expands; the cell counts of experiments/README.md
declare -A cells=([main-car-flag]=32 [main-bumps-1d]=28 [main-bumps-2d]=28 [main-lunarlander-p]=32 [main-lunarlander-v]=32
                  [main-minigrid-memory]=28 [minigrid-crossing]=12 [car-flag-alpha]=28 [car-flag-dbar]=28
                  [bumps-2d-penalty]=12 [on-policy-car-flag]=8 [on-policy-minigrid-memory]=8 [main-block-picking]=32
                  [block-picking-short]=12 [precision-car-flag]=8 [precision-lunarlander-p]=8
                  [divergence-form-car-flag]=8 [divergence-form-lunarlander-p]=8 [minigrid-memory-dbar]=14 [lunarlander-p-dbar]=10
                  [block-picking-dbar]=10)
for f in "$experiments"/*.toml; do
  name=$(basename "$f" .toml)
  if ! out=$("$cosil" sweep "$f" --list --out "$dir/x" 2>&1); then
    if echo "$out" | grep -q "adapter, which is off in this build"; then echo "skipped (not counted): $name needs an adapter this build lacks"; continue; fi
    fail "$name does not expand: $out"
  fi
  n=$(echo "$out" | wc -l)
  [ "$n" = "${cells[$name]:-unknown}" ] || fail "$name expands into $n cells, experiments/README.md says ${cells[$name]:-nothing}"
  ok "experiments/$name.toml expands into its $n cells"
done
echo "sweep checks: $passed passed, 0 failed"
