#!/usr/bin/env python3
"""One markdown row per arm of a sweep: the evaluations and COSIL's temperature and divergence, seed by seed.

    tools/arm_table.py docs/results/sweeps/car-flag-dbar-x0.02 [--metric success|return] [--column NAME]
                       [--policy-eval FILE]

An arm is the cells of a sweep folder that differ only in their seed (the cell name before `_seed-N`). Each row
gives, for the evaluation metric chosen (progress.csv's eval_success or eval_return): the final evaluation, the mean
over the run's evaluations and the best one, as mean ± sample std over the seeds, then the final value of each seed;
then alpha at the last evaluation and the batch divergence <D> averaged over the second half of the evaluations, one
value per seed (the columns COSIL's adaptive temperature is judged by, docs/algorithms.md 2.4; "—" for a method
without a temperature, DAgger's and PPO's runs). --column names the first column (default "arm"). Only finished
cells (a summary.json that is not interrupted) count. --policy-eval FILE adds a last column from each cell's FILE,
the JSON line `cosil eval --run CELL --episodes K --seed S > CELL/FILE` prints: the final policy's metric over K fresh
episodes (one evaluation's 10 episodes are a noisy estimate of it), mean ± std over the seeds that have the file, then
per seed ("—" where a cell has none).

`cosil summarize --markdown` gives the final and best figures alone; this adds the per-seed view that a 4-seed sweep
at a scaled budget needs, since one seed at 0 and three at 1 is not the same result as four at 0.75.
"""
import csv
import json
import pathlib
import re
import statistics
import sys


def finished(cell):
    summary = cell / "summary.json"
    if not summary.exists():
        return False
    return not json.loads(summary.read_text()).get("interrupted", False)


def mean_std(values, digits):
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{statistics.mean(values):.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def main(argv):
    args = list(argv)
    metric, column = "success", "arm"
    policy_eval = None
    for flag in ("--metric", "--column", "--policy-eval"):
        if flag in args:
            i = args.index(flag)
            if i + 1 >= len(args):
                sys.exit(f"arm_table.py: {flag} needs a value")
            value = args[i + 1]
            del args[i:i + 2]
            if flag == "--metric":
                if value not in ("success", "return"):
                    sys.exit(f"arm_table.py: --metric must be success or return, not '{value}'")
                metric = value
            elif flag == "--column":
                column = value
            else:
                policy_eval = value
    if len(args) != 1:
        sys.exit(__doc__)
    root = pathlib.Path(args[0])
    if not root.is_dir():
        sys.exit(f"arm_table.py: no folder '{root}'")
    digits = 2 if metric == "success" else 1
    arms = {}
    for cell in sorted(root.iterdir()):
        match = re.fullmatch(r"(.+)_seed-(\d+)", cell.name)
        if not match or not cell.is_dir() or not finished(cell):
            continue
        rows = list(csv.DictReader(open(cell / "progress.csv")))
        if not rows:
            continue
        values = [float(r["eval_" + metric]) for r in rows]
        half = rows[len(rows) // 2:]
        arms.setdefault(match.group(1), []).append(dict(
            seed=int(match.group(2)), final=values[-1], mean=statistics.mean(values), best=max(values),
            # DAgger and PPO have no temperature: their progress.csv has no alpha / divergence columns
            alpha=float(rows[-1]["alpha"]) if "alpha" in rows[-1] else None,
            divergence=statistics.mean(float(r["divergence"]) for r in half) if "divergence" in rows[-1] else None,
            policy=(json.loads((cell / policy_eval).read_text())[metric]
                    if policy_eval and (cell / policy_eval).exists() else None)))
    if not arms:
        sys.exit(f"arm_table.py: no finished cell named ARM_seed-N in '{root}'")
    print(f"| {column} | seeds | final {metric} | mean {metric} over the evaluations | best {metric} | "
          f"final {metric} per seed | α at the end (seeds) | ⟨D⟩, second half (seeds) |"
          + (f" final policy's {metric}, {policy_eval} (seeds) |" if policy_eval else ""))
    print("|---|---|---|---|---|---|---|---|" + ("---|" if policy_eval else ""))
    natural = lambda name: [float(t) if re.fullmatch(r"\d+(\.\d+)?", t) else t for t in re.split(r"-(?=\d)|_", name)]
    for arm, seeds in sorted(arms.items(), key=lambda item: [(isinstance(t, str), t) for t in natural(item[0])]):
        seeds.sort(key=lambda s: s["seed"])
        per_seed = lambda key, d: ", ".join("—" if s[key] is None else f"{s[key]:.{d}f}" for s in seeds)
        print(f"| {arm} | {len(seeds)} | {mean_std([s['final'] for s in seeds], digits)} | "
              f"{mean_std([s['mean'] for s in seeds], digits)} | {mean_std([s['best'] for s in seeds], digits)} | "
              f"{per_seed('final', digits)} | {per_seed('alpha', 2)} | {per_seed('divergence', 2)} |", end="")
        if policy_eval:
            measured = [s["policy"] for s in seeds if s["policy"] is not None]
            print(f" {mean_std(measured, digits) if measured else '—'} ({per_seed('policy', digits)}) |", end="")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
