#!/usr/bin/env bash
# cosil-bench train end to end: a short `cosil train` run reported as one JSON line with the rates and the loop's
# time by part; a bad domain is refused naming it.   tests/apps/test_bench_train.sh PATH_TO_COSIL_BENCH
set -euo pipefail
bench=$1
fail() { echo "FAIL: $*" >&2; exit 1; }
line=$("$bench" train --domain car-flag --method dagger --env-steps 200 --batch 4 --threads 1)
echo "$line"
[ "$(printf '%s\n' "$line" | wc -l)" -eq 1 ] || fail "more than one line of output"
for key in '"bench": "train"' '"env_steps": ' '"updates": ' '"env_steps_per_second": ' '"updates_per_second": ' \
           '"wall_seconds_by_part": {"acting": ' '"environment": ' '"expert": ' '"replay": ' '"update": ' \
           '"evaluation": ' '"saving": ' '"other": ' '"other_load": '; do
  grep -qF -- "$key" <<< "$line" || fail "no $key in: $line"
done
# the parts are numbers, the update's is positive (DAgger updates at every step)
update=$(grep -o '"update": [0-9.e+-]*' <<< "$line" | grep -o '[0-9.e+-]*$')
awk -v u="$update" 'BEGIN { exit !(u > 0) }' || fail "update part $update is not positive"
echo "ok: cosil-bench train reports the run's rates and parts"
if msg=$("$bench" train --domain car-flagg --env-steps 10 2>&1); then fail "accepted --domain car-flagg"; fi
grep -qF "car-flagg" <<< "$msg" || fail "the refusal does not name the domain: $msg"
echo "ok: a bad domain is refused naming it"
