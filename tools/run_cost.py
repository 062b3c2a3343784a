#!/usr/bin/env python3
"""What runs cost: wall time, updates/s and environment steps/s from the summary.json files of run folders.

    tools/run_cost.py docs/results/sweeps/main-lunarlander-p-x0.1 [more folders or run folders...] [--markdown]

One row per configuration (domain, method, memory) of each folder given: runs, environment steps and updates per
run, wall time per run (min – max) and in all, median updates/s and environment steps/s; then the total of every row.
A run that was resumed counts the wall time summary.json records (its clock continues across processes). The wall
time is the runs' own: two runs side by side on a 2-core machine each count their whole time, so the total is in
thread-hours of one thread per run. "CPU h" sums summary.json's cpu_seconds (every thread's processor time, which a
paused or crowded run does not inflate); runs written before cosil recorded it, or resumed from such a checkpoint,
have none, and the column then says how many of the row's runs it covers.
"""
import json
import pathlib
import statistics
import sys


def summaries(path):
    path = pathlib.Path(path)
    if (path / "summary.json").exists():
        yield path / "summary.json"
        return
    yield from sorted(path.glob("*/summary.json"))


def label(s):
    memory = "" if s.get("memory", "lstm") == "lstm" else f", memory {s['memory']}"
    return f"{s['domain']}", f"{s['method']}{memory}"


def cpu_cell(cpus, runs, covered=None):
    """The CPU hours of `cpus` (seconds), with how many of `runs` they cover when not all."""
    covered = len(cpus) if covered is None else covered
    if covered == 0:
        return "-"
    hours = f"{sum(cpus) / 3600:.2f}"
    return hours if covered == runs else f"{hours} ({covered} of {runs} runs)"


def main(argv):
    markdown = "--markdown" in argv
    folders = [a for a in argv if a != "--markdown"]
    if not folders:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    rows = {}
    for folder in folders:
        files = list(summaries(folder))
        if not files:
            print(f"run_cost: no summary.json in {folder} or its sub-folders", file=sys.stderr)
            return 1
        for f in files:
            s = json.loads(f.read_text())
            if s.get("interrupted"):
                continue  # unfinished: its time is counted when it finishes
            rows.setdefault(label(s), []).append(s)
    header = ["domain", "method", "runs", "env steps / run", "updates / run", "wall min / run (min – max)",
              "wall h in all", "CPU h in all", "updates/s (median)", "env steps/s (median)"]
    out = []
    total = 0.0
    cpu_total, cpu_runs = 0.0, 0
    for (domain, method), runs in sorted(rows.items()):
        walls = [r["wall_seconds"] for r in runs]
        total += sum(walls)
        cpus = [r["cpu_seconds"] for r in runs if r.get("cpu_seconds") is not None]
        cpu_total += sum(cpus)
        cpu_runs += len(cpus)
        out.append([domain, method, str(len(runs)), f"{statistics.median(r['env_steps'] for r in runs):,.0f}",
                    f"{statistics.median(r['updates'] for r in runs):,.0f}",
                    f"{statistics.median(walls) / 60:.1f} ({min(walls) / 60:.1f} – {max(walls) / 60:.1f})",
                    f"{sum(walls) / 3600:.2f}", cpu_cell(cpus, len(runs)),
                    f"{statistics.median(r['updates_per_second'] for r in runs):.1f}",
                    f"{statistics.median(r['env_steps_per_second'] for r in runs):.1f}"])
    runs_in_all = sum(len(r) for r in rows.values())
    out.append(["all", "", str(runs_in_all), "", "", "", f"{total / 3600:.2f}",
                cpu_cell([cpu_total] if cpu_runs else [], runs_in_all, cpu_runs), "", ""])
    if markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for r in out:
            print("| " + " | ".join(r) + " |")
    else:
        widths = [max(len(h), *(len(r[i]) for r in out)) for i, h in enumerate(header)]
        print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
        for r in out:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
