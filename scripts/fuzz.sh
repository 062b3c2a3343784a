#!/usr/bin/env bash
# Fuzzes cosil's file readers with libFuzzer (docs/reliability.md §3): builds each target of tests/fuzz/targets.hpp
# (parameters, checkpoint, run_config, sweep_file)
# with clang-14 -fsanitize=fuzzer,address,undefined and COSIL_FUZZING, starts from the seeds and the committed
# corpus (tests/fuzz/corpus/NAME), runs it for SECONDS of one core, and merges the inputs that found new
# coverage back into the corpus (minimised: `-merge=1` keeps one input per new feature).
#   scripts/fuzz.sh [SECONDS (default 600)] [TARGET... (default: all four)]
# Prints each target's executions, coverage and corpus size; a crash stops it with the reproducer's path.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
shift || true
targets=("$@")
[ "${#targets[@]}" -gt 0 ] || targets=(parameters checkpoint run_config sweep_file)
scripts/setup-debian.sh --fuzz >/dev/null  # clang-14 and libFuzzer
build=build/fuzz
mkdir -p "$build"
# the valid seeds, from the normal build's seed writer (do not run this while another build uses build/release)
cmake --preset release >/dev/null
cmake --build --preset release --target cosil-fuzz-seeds >/dev/null
build/release/tests/cosil-fuzz-seeds "$build/seeds" >/dev/null
mkdir -p "$build/seeds/sweep_file" && cp experiments/*.toml "$build/seeds/sweep_file/"  # the paper's sweep files
for t in "${targets[@]}"; do
  bin="$build/fuzz_$t"
  clang++-14 -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    -DCOSIL_FUZZING=1 -DCOSIL_HAVE_TOMLPLUSPLUS=1 -DCOSIL_FUZZ_TARGET="\"$t\"" -Iinclude -Itests -Iapps/cosil \
    -isystem /usr/include/eigen3 tests/fuzz/fuzz_main.cpp apps/cosil/sweep.cpp -ltomlplusplus -o "$bin"
  corpus=tests/fuzz/corpus/$t
  work="$build/work_$t"
  mkdir -p "$corpus" "$work"
  cp -n "$build/seeds/$t"/* "$corpus"/ 2>/dev/null || true
  log="$build/fuzz_$t.log"
  # -rss_limit_mb bounds memory (an unbounded allocation is a finding); -timeout a hang
  timer=()
  [ -x /usr/bin/time ] && timer=(/usr/bin/time -f "%U CPU-s" -o "$build/time_$t")  # CPU time, when Debian's time is there
  "${timer[@]}" "$bin" "$work" "$corpus" -max_total_time="$seconds" -rss_limit_mb=1024 -timeout=10 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$build/crash_${t}_" >"$log" 2>&1 || {
    echo "fuzz.sh: $t found a failure; see $log and $build/crash_${t}_*" >&2; tail -40 "$log" >&2; exit 1; }
  # keep the inputs that add coverage to the committed corpus, minimised
  "$bin" -merge=1 "$corpus" "$work" >"$build/merge_$t.log" 2>&1
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$')
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$log" | tail -1)
  cpu=$([ -f "$build/time_$t" ] && cat "$build/time_$t" || echo "CPU time not measured")
  echo "$t: $execs executions in ${seconds} s ($cpu), final $cov, corpus $(ls "$corpus" | wc -l) files ($(du -sh "$corpus" | cut -f1))"
done
