#!/usr/bin/python3
"""Turns a log of alternating cosil-bench / PyTorch JSON lines (bench/run_side_by_side.sh) into the markdown
tables of docs/performance.md: every cosil-bench line is compared with the PyTorch line that follows it (several
cosil-bench lines before one PyTorch line: kernel variants of the same case). Usage: /usr/bin/python3 tools/bench_table.py LOG"""
import json
import sys

lines = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
# A before/after log (bench/run_side_by_side.sh before-after) has lines of two builds, marked "build"; each build's
# figures are taken against its own peak lines when it has them.
peak = {(l.get("build"), l["threads"]): l["fma_gflops_per_s"] for l in lines if l.get("bench") == "peak"}
rows = [l for l in lines if l.get("bench") not in ("peak", "train")]
trains = [l for l in lines if l.get("bench") == "train"]


def peak_of(line):
    return peak.get((line.get("build"), line["threads"]), peak.get((None, line["threads"])))
print("| bench | case | method | memory | lengths | threads | kernels | cosil ms | PyTorch ms | speed-up | cosil GFLOP (performed) | cosil GFLOP/s | % of FMA peak | PyTorch GFLOP (padded) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def is_torch(line):
    return "ms_per_update_median" in line or "ms_fwd_bwd_median" in line


# Each PyTorch line closes a group: the cosil-bench lines before it (one, or one per kernel variant or build) are
# compared with it. cosil-bench lines with no PyTorch line after them (PyTorch not installed) get "-" there.
def emit(c, t):
    if c.get("bench") == "sequence":
        cms, flops, case, method = c["ms_per_iter"], c["gemm_flops"], "-", "-"
        tms, tfl = (t["ms_fwd_bwd_median"], t["gemm_flops"]) if t else (None, None)
    else:
        cms, flops, case, method = c["ms_per_update"], c["gemm_flops_per_update"], c["case"], c["method"]
        tms, tfl = (t["ms_per_update_median"], t.get("gemm_flops_per_update")) if t else (None, None)
    kernels = ", ".join(f"{k} {c[k]}" for k in ("build", "products", "conv") if k in c) or "-"
    gf = c["gemm_gflops_per_s"]
    torch = "- | -" if tms is None else f"{tms:.1f} | {tms / cms:.2f}x"
    print(f"| {c['bench']} | {case} | {method} | {c['memory']} | {c['lengths']} | {c['threads']} | {kernels} | {cms:.1f} | {torch} | "
          f"{flops / 1e9:.2f} | {gf:.0f} | {100 * gf / peak_of(c):.0f} % | {'-' if tfl is None else f'{tfl / 1e9:.2f}'} |")


pending = []
for line in rows:
    if not is_torch(line):
        pending.append(line)
        continue
    for c in pending:
        emit(c, line)
    pending = []
for c in pending:
    emit(c, None)
print()
builds = {l.get("build") for l in rows if not is_torch(l)}
if {"before", "after"} <= builds:  # a before/after log: one row per case, the two builds side by side
    def ms(x):
        return x["ms_per_iter"] if x["bench"] == "sequence" else x["ms_per_update"]

    pairs = {}
    for l in rows:
        if not is_torch(l):
            key = (l["bench"], l.get("case", "-"), l.get("method", "-"), l["memory"], l["lengths"], l["threads"])
            pairs.setdefault(key, {})[l["build"]] = l
    print("| bench | case | method | memory | lengths | threads | before ms (% of FMA peak) | after ms (% of FMA peak) | after / before |")
    print("|---|---|---|---|---|---|---|---|---|")
    for key, v in pairs.items():
        b, a = v["before"], v["after"]
        pb, pa = (100 * x["gemm_gflops_per_s"] / peak_of(x) for x in (b, a))
        print(f"| {' | '.join(str(k) for k in key)} | {ms(b):.1f} ({pb:.0f} %) | {ms(a):.1f} ({pa:.0f} %) | **{ms(b) / ms(a):.2f}×** |")
    print()
    runs = {}
    for t in trains:
        runs.setdefault((t["domain"], t["threads"]), {})[t.get("build")] = t
    print("| domain | threads | before env steps/s | after env steps/s | after / before | update share (after) |")
    print("|---|---|---|---|---|---|")
    for (domain, threads), v in runs.items():
        b, a = v["before"], v["after"]
        parts = a["wall_seconds_by_part"]
        print(f"| {domain} | {threads} | {b['env_steps_per_second']:.2f} | {a['env_steps_per_second']:.2f} | "
              f"**{a['env_steps_per_second'] / b['env_steps_per_second']:.2f}×** | {100 * parts['update'] / sum(parts.values()):.1f} % |")
    print()
elif trains:  # cosil-bench train: the whole job
    print("| domain | threads | build | env steps | updates | wall s | env steps/s | update share |")
    print("|---|---|---|---|---|---|---|---|")
    for t in trains:
        parts = t["wall_seconds_by_part"]
        share = parts["update"] / max(sum(parts.values()), 1e-12)
        print(f"| {t['domain']} | {t['threads']} | {t.get('build', '-')} | {t['env_steps']} | {t['updates']} | {t['wall_seconds']:.1f} | "
              f"{t['env_steps_per_second']:.2f} | {100 * share:.1f} % |")
    print()
print("FMA peak (cosil-bench peak):", ", ".join(f"{k[1]} thread(s){'' if k[0] is None else ' (' + k[0] + ')'} {v:.0f} GFLOP/s"
                                             for k, v in sorted(peak.items(), key=lambda kv: (str(kv[0][0]), kv[0][1]))))
loads = [l.get("other_load", 0) for l in lines]
print("max other_load over all runs:", max(loads))
