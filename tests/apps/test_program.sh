#!/usr/bin/env bash
# The cosil program end to end: every method (and the Markovian memory) trains one iteration on car-flag, writes
# its run files and evaluates through cosil::Policy; bad method and memory names, out-of-range method options and
# a corrupted run.cfg are refused naming the bad thing.   tests/apps/test_program.sh PATH_TO_COSIL
set -euo pipefail
cosil=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
passed=0
fail() { echo "FAIL: $*" >&2; exit 1; }
tiny=(--domain car-flag --warmup-episodes 1 --iterations 1 --updates-per-step 0.02 --eval-episodes 2 --batch 4)
for run in "cosil lstm" "sac lstm" "td3 lstm" "dagger gru" "sac none" "td3 none" "bc+sac lstm" "bc2sac gru" "adv-off lstm" "ppo gru" "adv-on lstm"; do
  set -- $run
  out="$dir/$1-$2"
  "$cosil" train "${tiny[@]}" --method "$1" --memory "$2" --out "$out" >/dev/null
  for f in progress.csv summary.json run.cfg policy.cosil checkpoint.cosil; do
    [ -s "$out/$f" ] || fail "$1/$2 did not write $f"
  done
  "$cosil" eval --run "$out" --episodes 2 | grep -q "\"method\": \"$1\"" || fail "cosil eval of $1/$2"
  echo "ok: $1 with memory $2 trains and evaluates"
  passed=$((passed + 1))
done
expect_refusal() {  # expect_refusal TEXT command...
  local text=$1
  shift
  if msg=$("$@" 2>&1); then fail "accepted: $*"; fi
  echo "$msg" | grep -qF -- "$text" || fail "refusal of '$*' does not name '$text': $msg"
  echo "ok: refused ($text)"
  passed=$((passed + 1))
}
expect_refusal "--method = 'sacc'" "$cosil" train "${tiny[@]}" --method sacc --out "$dir/x"
expect_refusal "--memory = 'lstn'" "$cosil" train "${tiny[@]}" --memory lstn --out "$dir/x"
expect_refusal "--memory-hidden = 16: the lstm of the method table is 128 wide" "$cosil" train "${tiny[@]}" --memory-hidden 16 --out "$dir/x"
expect_refusal "supports continuous actions only" "$cosil" train --domain minigrid-memory --method td3 --out "$dir/x"
expect_refusal "--bc-weight = 1.5" "$cosil" train "${tiny[@]}" --method bc+sac --bc-weight 1.5 --out "$dir/x"
expect_refusal "--bc-fraction = -0.1" "$cosil" train "${tiny[@]}" --method bc2sac --bc-fraction -0.1 --out "$dir/x"
expect_refusal "--advisor-alpha = -1" "$cosil" train "${tiny[@]}" --method adv-off --advisor-alpha -1 --out "$dir/x"
expect_refusal "--divergence-form = reference" "$cosil" train "${tiny[@]}" --method sac --divergence-form reference --out "$dir/x"
expect_refusal "--envs = 0: must be in [1, 4096]" "$cosil" train "${tiny[@]}" --method sac --envs 0 --out "$dir/x"
"$cosil" train "${tiny[@]}" --method sac --envs 2 --out "$dir/sac-envs" >/dev/null
grep -q "^envs=2$" "$dir/sac-envs/run.cfg" || fail "run.cfg of sac does not record envs"
[ -f "$dir/sac-envs/policy.cosil" ] || fail "sac with --envs 2 wrote no policy"
echo "ok: sac (off-policy) trains with --envs 2 (recorded in run.cfg)"
passed=$((passed + 1))
"$cosil" train "${tiny[@]}" --method ppo --envs 3 --out "$dir/ppo-envs" >/dev/null
grep -q "^envs=3$" "$dir/ppo-envs/run.cfg" || fail "run.cfg of ppo does not record envs"
grep -q "^batch_episodes=4$" "$dir/ppo-envs/run.cfg" || fail "--batch is not the rollout of ppo"
"$cosil" eval --run "$dir/ppo-envs" --episodes 2 >/dev/null || fail "cosil eval of ppo with --envs 3"
echo "ok: ppo trains with --envs 3 (recorded in run.cfg) and evaluates"
passed=$((passed + 1))
# batched evaluation: the episodes side by side (the default) are those played one at a time, to float rounding
seq=$("$cosil" eval --run "$dir/cosil-lstm" --episodes 7 --envs 1)
bat=$("$cosil" eval --run "$dir/cosil-lstm" --episodes 7)
field() { echo "$1" | grep -o "\"$2\": [-0-9.e+]*" | grep -o '[-0-9.e+]*$'; }
[ "$(field "$seq" success)" = "$(field "$bat" success)" ] && [ "$(field "$seq" length)" = "$(field "$bat" length)" ] ||
  fail "cosil eval side by side differs from one at a time: $bat vs $seq"
awk -v a="$(field "$seq" return)" -v b="$(field "$bat" return)" 'BEGIN { d = a - b; exit !(d < 1e-4 && d > -1e-4) }' ||
  fail "cosil eval side by side: return $(field "$bat" return) vs $(field "$seq" return) one at a time"
grep -q "^eval_envs=32$" "$dir/cosil-lstm/run.cfg" || fail "run.cfg does not record eval_envs"
echo "ok: cosil eval plays its episodes side by side as one at a time (return $(field "$bat" return)), run.cfg records eval_envs"
passed=$((passed + 1))
expect_refusal "--envs = '0'" "$cosil" eval --run "$dir/cosil-lstm" --envs 0
# sampled evaluation: says so, plays the same episodes one at a time and side by side, acts otherwise than the
# deterministic policy (Car-Flag's returns are sums of per-step action costs); refused for TD3
sam1=$("$cosil" eval --run "$dir/cosil-lstm" --episodes 7 --envs 1 --sampled)
sam=$("$cosil" eval --run "$dir/cosil-lstm" --episodes 7 --sampled)
echo "$sam" | grep -q '"acting": "sampled"' || fail "cosil eval --sampled does not say so: $sam"
echo "$bat" | grep -q '"acting": "deterministic"' || fail "cosil eval does not say it is deterministic: $bat"
[ "$(field "$sam1" length)" = "$(field "$sam" length)" ] || fail "cosil eval --sampled side by side differs from one at a time: $sam vs $sam1"
[ "$(field "$sam" return)" != "$(field "$bat" return)" ] || fail "cosil eval --sampled returns what the deterministic policy returns: $sam"
expect_refusal "is deterministic, it has no distribution to sample" "$cosil" eval --run "$dir/td3-lstm" --sampled
echo "ok: cosil eval --sampled (return $(field "$sam" return) against $(field "$bat" return) deterministic)"
passed=$((passed + 1))
# the products' precision: fp32 by default and recorded; bf16 where the CPU has AVX512-BF16 (run, recorded, resumed
# from its record, evaluated), refused by name where it has not; any other value refused
grep -q "^precision=fp32$" "$dir/cosil-lstm/run.cfg" || fail "run.cfg does not record precision=fp32"
expect_refusal "--precision = 'bf8': must be fp32 or bf16" "$cosil" train "${tiny[@]}" --precision bf8 --out "$dir/x"
if grep -qw avx512_bf16 /proc/cpuinfo 2>/dev/null; then
  "$cosil" train "${tiny[@]}" --precision bf16 --out "$dir/bf16" >/dev/null
  grep -q "^precision=bf16$" "$dir/bf16/run.cfg" && grep -q '"products": "bf16"' "$dir/bf16/summary.json" || fail "a bf16 run's record"
  "$cosil" train --resume "$dir/bf16" | grep -q "the run had finished" || fail "a bf16 run does not resume from its record"
  "$cosil" eval --run "$dir/bf16" --episodes 2 >/dev/null || fail "cosil eval of a bf16 run"
  cmp -s "$dir/bf16/policy.cosil" "$dir/cosil-lstm/policy.cosil" && fail "the bf16 run's policy is the fp32 run's, bit for bit"
  echo "ok: --precision bf16 trains (recorded in run.cfg and summary.json), resumes and evaluates; its policy is not fp32's"
  passed=$((passed + 1))
else
  expect_refusal "this CPU has no AVX512-BF16" "$cosil" train "${tiny[@]}" --precision bf16 --out "$dir/x"
fi
expect_refusal "--sim2real: the sim-to-real noise is Block-Picking's" "$cosil" train "${tiny[@]}" --sim2real --out "$dir/x"
expect_refusal "--divergence-form = 'tanh'" "$cosil" train "${tiny[@]}" --divergence-form tanh --out "$dir/x"
"$cosil" train "${tiny[@]}" --method cosil --divergence-form reference --out "$dir/reference" >/dev/null
grep -q "^divergence_form=reference$" "$dir/reference/run.cfg" || fail "run.cfg does not record divergence_form=reference"
"$cosil" eval --run "$dir/reference" --episodes 2 >/dev/null || fail "cosil eval of the reference form"
echo "ok: COSIL in the released code's form trains, records divergence_form and evaluates"
passed=$((passed + 1))
for method in cosil td3 adv-off; do  # the asymmetric critic: the policy file evaluates like any other
  "$cosil" train "${tiny[@]}" --method $method --critic-input history+state --out "$dir/asym-$method" >/dev/null
  grep -q "^critic_input=history+state$" "$dir/asym-$method/run.cfg" || fail "run.cfg of $method does not record critic_input"
  "$cosil" eval --run "$dir/asym-$method" --episodes 2 >/dev/null || fail "cosil eval of $method with an asymmetric critic"
  echo "ok: $method trains with --critic-input history+state and its policy evaluates"
  passed=$((passed + 1))
done
expect_refusal "--critic-input = history+state: DAgger has no critic" "$cosil" train "${tiny[@]}" --method dagger --critic-input history+state --out "$dir/x"
expect_refusal "--critic-input = 'state'" "$cosil" train "${tiny[@]}" --critic-input state --out "$dir/x"
cp -r "$dir/cosil-lstm" "$dir/bad"
echo "colour=blue" >> "$dir/bad/run.cfg"
expect_refusal "unknown key 'colour'" "$cosil" eval --run "$dir/bad"
sed -i '/^colour=/d; s/^gamma=.*/gamma=ninety/' "$dir/bad/run.cfg"
expect_refusal "key 'gamma' has a malformed value 'ninety'" "$cosil" eval --run "$dir/bad"
sed -i '/^gamma=/d' "$dir/bad/run.cfg"
expect_refusal "missing key 'gamma'" "$cosil" eval --run "$dir/bad"
# one run per folder: an old run is kept unless --overwrite; a live run's folder is refused; a killed run's lock
# is stale and taken over; a folder that cannot be created is named
expect_refusal "already holds a run (run.cfg)" "$cosil" train "${tiny[@]}" --out "$dir/cosil-lstm"
"$cosil" train "${tiny[@]}" --out "$dir/cosil-lstm" --overwrite >/dev/null || fail "--overwrite is refused"
echo "ok: --overwrite replaces a finished run"
passed=$((passed + 1))
"$cosil" train --domain car-flag --iterations 100000 --out "$dir/live" >/dev/null 2>&1 &
live=$!
for _ in $(seq 100); do [ -f "$dir/live/.lock" ] && break; sleep 0.1; done
[ -f "$dir/live/.lock" ] || fail "a training run holds no lock"
expect_refusal "is in use by process $live" "$cosil" train "${tiny[@]}" --out "$dir/live"
kill -9 $live
wait $live 2>/dev/null || true
"$cosil" train "${tiny[@]}" --out "$dir/live" --overwrite >/dev/null || fail "the lock of a run killed by SIGKILL is not taken over"
[ ! -f "$dir/live/.lock" ] || fail "a finished run leaves its lock"
echo "ok: a killed run's stale lock is taken over, and a finished run releases its lock"
passed=$((passed + 1))
expect_refusal "cannot create the run folder $dir/cosil-lstm/run.cfg/sub" "$cosil" train "${tiny[@]}" --out "$dir/cosil-lstm/run.cfg/sub"
# --resume: only with the run's own configuration; a finished run resumes to itself; cosil inspect names a bad file
expect_refusal "--seed cannot be given with --resume" "$cosil" train --resume "$dir/cosil-lstm" --seed 4
expect_refusal "no run.cfg in $dir/nothing" "$cosil" train --resume "$dir/nothing"
before=$(md5sum < "$dir/cosil-lstm/policy.cosil")
"$cosil" train --resume "$dir/cosil-lstm" | grep -q "the run had finished" || fail "resuming a finished run does not say so"
[ "$(md5sum < "$dir/cosil-lstm/policy.cosil")" = "$before" ] || fail "resuming a finished run changed its policy"
echo "ok: --resume of a finished run changes nothing"
passed=$((passed + 1))
"$cosil" inspect "$dir/cosil-lstm/policy.cosil" "$dir/cosil-lstm/checkpoint.cosil" "$dir/cosil-lstm/run.cfg" | grep -q "sections: agent.identity" \
  || fail "cosil inspect of a run's files"
echo "ok: cosil inspect reads a policy, a checkpoint and a run.cfg"
passed=$((passed + 1))
head -c 1000 "$dir/cosil-lstm/checkpoint.cosil" > "$dir/torn.cosil"
expect_refusal "truncated" "$cosil" inspect "$dir/torn.cosil"
# run folders written before the rename of checkpoint_interval to checkpoint_every, and before the hybrids' and the
# asymmetric critic's keys existed, still evaluate; other missing keys are still refused
sed -i 's/^checkpoint_every=/checkpoint_interval=/; /^critic_input=/d; /^bc_weight=/d; /^advisor_alpha=/d' "$dir/reference/run.cfg"
"$cosil" eval --run "$dir/reference" --episodes 1 >/dev/null || fail "an older run.cfg is refused"
echo "ok: an older run.cfg (checkpoint_interval, no critic_input, bc_weight, advisor_alpha) is read"
passed=$((passed + 1))
# cosil plot: one curve per configuration (here the method), mean +- std over its seeds, expert and random lines;
# PNG and SVG are real files of their kind; summarize --markdown has one row per configuration
for method in cosil sac; do
  for seed in 0 1; do
    "$cosil" train "${tiny[@]}" --iterations 10 --eval-interval 5 --method $method --seed $seed --out "$dir/plot/$method-$seed" >/dev/null
  done
done
"$cosil" plot "$dir/plot" --out "$dir/fig/curves.svg" --metric success,return --reference-episodes 20 >/dev/null || fail "cosil plot (svg)"
"$cosil" plot "$dir/plot" --out "$dir/fig/curves.png" --reference-episodes 20 >/dev/null || fail "cosil plot (png)"
[ "$(head -c 4 "$dir/fig/curves.png" | od -An -c | tr -d ' ')" = "211PNG" ] || fail "curves.png is not a PNG file"
grep -q "<svg" "$dir/fig/curves.svg" || fail "curves.svg is not an SVG file"
[ "$(grep -c '^# panel car-flag success, curve' "$dir/fig/curves.svg.dat")" = 2 ] || fail "the success panel does not have 2 curves"
grep -q "^# panel car-flag success, curve cosil, 2 runs" "$dir/fig/curves.svg.dat" || fail "no cosil curve over 2 runs"
grep -q "^# panel car-flag return, curve sac, 2 runs" "$dir/fig/curves.svg.dat" || fail "no sac curve over 2 runs: $(grep "^#" "$dir/fig/curves.svg.dat")"
for label in "cosil (2 seeds)" "sac (2 seeds)" "state expert" "uniform random"; do
  grep -qF "$label" "$dir/fig/curves.svg" || fail "curves.svg has no '$label'"
done
echo "ok: cosil plot draws one curve per method over its seeds, with the reference lines, as PNG and SVG"
passed=$((passed + 1))
rows=$("$cosil" summarize "$dir/plot" --markdown | grep -c "^| car-flag |")
[ "$rows" = 2 ] || fail "summarize --markdown: $rows rows for 2 configurations"
echo "ok: summarize --markdown has one row per configuration"
passed=$((passed + 1))
# a seed with one evaluation more than the other (its last iteration crossed the budget after a scheduled one): the
# curve's last point is each seed's final evaluation, the "final" of summarize, not the longer seed's last but one
mkdir -p "$dir/uneven"
cp -r "$dir/plot/cosil-0" "$dir/uneven/a"
cp -r "$dir/plot/cosil-1" "$dir/uneven/b"
awk -F, -v OFS=, 'NR > 1 { last = $0 } { print } END { $0 = last; $1 = $1 + 7; $6 = 0.875; print }' \
  "$dir/plot/cosil-1/progress.csv" > "$dir/uneven/b/progress.csv"
final_a=$(awk -F, 'END { print $6 }' "$dir/uneven/a/progress.csv")
"$cosil" plot "$dir/uneven" --out "$dir/fig/uneven.svg" --no-reference >/dev/null || fail "cosil plot (uneven runs)"
plotted=$(awk '/^# panel car-flag success/ { p = 1; next } p && NF == 4 { last = $2 } p && /^$/ { p = 0 } END { print last }' "$dir/fig/uneven.svg.dat")
awk -v p="$plotted" -v a="$final_a" 'BEGIN { exit !(p - (a + 0.875) / 2 < 1e-9 && (a + 0.875) / 2 - p < 1e-9) }' ||
  fail "the plotted final success is $plotted, not the mean of the seeds' finals ($final_a, 0.875)"
"$cosil" summarize "$dir/uneven" --curve "$dir/fig/uneven.csv" >/dev/null || fail "cosil summarize --curve (uneven runs)"
tail -1 "$dir/fig/uneven.csv" | awk -F, -v a="$final_a" '{ m = (a + 0.875) / 2; exit !($5 - m < 1e-9 && m - $5 < 1e-9) }' ||
  fail "summarize --curve's last row is '$(tail -1 "$dir/fig/uneven.csv")', not the mean of the seeds' finals"
echo "ok: plot and summarize --curve end on every seed's final evaluation when the seeds have unequal evaluation counts"
passed=$((passed + 1))
# an ablation's labels name the keys that tell its configurations apart, but not the α parameters a mode never reads
"$cosil" train "${tiny[@]}" --method cosil --alpha fixed:0.3 --out "$dir/ablation/fixed" >/dev/null
"$cosil" train "${tiny[@]}" --method cosil --out "$dir/ablation/adaptive" >/dev/null
"$cosil" plot "$dir/ablation" --out "$dir/fig/ablation.svg" --no-reference >/dev/null || fail "cosil plot (ablation)"
grep -q "^# panel car-flag success, curve cosil alpha_mode=adaptive, 1 runs" "$dir/fig/ablation.svg.dat" ||
  fail "the adaptive arm's label: $(grep '^# panel' "$dir/fig/ablation.svg.dat")"
grep -q "^# panel car-flag success, curve cosil alpha_mode=fixed alpha_fixed=0.3, 1 runs" "$dir/fig/ablation.svg.dat" ||
  fail "the fixed arm's label: $(grep '^# panel' "$dir/fig/ablation.svg.dat")"
echo "ok: an ablation's curves are labelled by the keys each configuration uses"
passed=$((passed + 1))
# an alpha panel whose curves span more than two decades is drawn on a log axis, one that does not stays linear
axes() { awk '/^set ylabel/ { sub(/^set ylabel /, ""); p = $0 } /^(un)?set logscale y/ { printf "%s %s; ", p, $1 }' "$1"; }
"$cosil" plot "$dir/ablation" --out "$dir/fig/ablation-alpha.svg" --metric alpha,success --no-reference >/dev/null ||
  fail "cosil plot (alpha)"
[ "$(axes "$dir/fig/ablation-alpha.svg.gp")" = '"alpha" unset; "success rate" unset; ' ] ||
  fail "alpha 0.3 against about 1: $(axes "$dir/fig/ablation-alpha.svg.gp")"
cp -r "$dir/ablation" "$dir/ablation-wide"
awk -F, -v OFS=, 'NR > 1 { $8 = 2000 + NR } { print }' "$dir/ablation/adaptive/progress.csv" > "$dir/ablation-wide/adaptive/progress.csv"
"$cosil" plot "$dir/ablation-wide" --out "$dir/fig/wide.svg" --metric alpha,success --no-reference >/dev/null ||
  fail "cosil plot (alpha over four decades)"
[ "$(axes "$dir/fig/wide.svg.gp")" = '"alpha" set; "success rate" unset; ' ] ||
  fail "alpha 0.3 against 2000: $(axes "$dir/fig/wide.svg.gp")"
grep -qF 'using 1:($2-$3 > $2/10 ? $2-$3 : $2/10)' "$dir/fig/wide.svg.gp" || fail "the log axis's bands are not kept positive"
echo "ok: an alpha panel spanning more than two decades is drawn on a log axis, its bands kept positive"
passed=$((passed + 1))
expect_refusal "must be a .png or an .svg" "$cosil" plot "$dir/plot" --out "$dir/fig/curves.jpg"
expect_refusal "--metric = 'speed'" "$cosil" plot "$dir/plot" --out "$dir/fig/x.png" --metric speed
# Block-Picking (when this build has the Bullet adapter): the pixel path end to end — one tiny COSIL run, its
# packed replay (< 1/2 of the 84,672 bytes of an unpacked image per stored transition), evaluation of its policy
if "$cosil" domains | grep -q "^block-picking  *Block-Picking"; then
  "$cosil" train --domain block-picking --method cosil --warmup-episodes 1 --iterations 1 --updates-per-step 0.02 \
    --eval-episodes 1 --batch 2 --out "$dir/pixels" >/dev/null
  bytes=$(grep -o '"replay_bytes_per_transition": [0-9.]*' "$dir/pixels/summary.json" | grep -o '[0-9.]*$')
  awk -v b="$bytes" 'BEGIN { exit !(b > 28000 && b < 42336) }' || fail "block-picking stores $bytes bytes per transition"
  "$cosil" eval --run "$dir/pixels" --episodes 1 | grep -q '"method": "cosil"' || fail "cosil eval of block-picking"
  echo "ok: block-picking trains from pixels ($bytes bytes per stored transition) and evaluates"
  passed=$((passed + 1))
  "$cosil" train --domain block-picking --sim2real --method cosil --warmup-episodes 1 --iterations 1 --updates-per-step 0.02 \
    --eval-episodes 2 --batch 2 --out "$dir/sim2real" >/dev/null
  grep -q "^domain=block-picking-sim2real$" "$dir/sim2real/run.cfg" || fail "--sim2real is not recorded as the domain in run.cfg"
  "$cosil" eval --run "$dir/sim2real" --episodes 2 | grep -q '"domain": "block-picking-sim2real"' || fail "cosil eval of block-picking-sim2real"
  echo "ok: block-picking --sim2real trains as the domain block-picking-sim2real and evaluates"
  passed=$((passed + 1))
fi
echo "program checks: $passed passed, 0 failed"
