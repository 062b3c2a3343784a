#!/usr/bin/python3
"""Turns a log of alternating cosil-bench / PyTorch JSON lines (bench/run_side_by_side.sh) into the markdown
tables of docs/performance.md: every cosil-bench line is compared with the PyTorch line that follows it (several
cosil-bench lines before one PyTorch line: kernel variants of the same case). Usage: /usr/bin/python3 tools/bench_table.py LOG"""
import json
import sys

lines = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
peak = {l["threads"]: l["fma_gflops_per_s"] for l in lines if l.get("bench") == "peak"}
rows = [l for l in lines if l.get("bench") != "peak"]
print("| bench | case | method | memory | lengths | threads | kernels | cosil ms | PyTorch ms | speed-up | cosil GFLOP (performed) | cosil GFLOP/s | % of FMA peak | PyTorch GFLOP (padded) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def is_torch(line):
    return "ms_per_update_median" in line or "ms_fwd_bwd_median" in line


# Each PyTorch line closes a group: the cosil-bench lines before it (one, or one per kernel variant) are compared
# with it.
pending = []
for line in rows:
    if not is_torch(line):
        pending.append(line)
        continue
    t = line
    for c in pending:
        if c.get("bench") == "sequence":
            cms, tms, tfl = c["ms_per_iter"], t["ms_fwd_bwd_median"], t["gemm_flops"]
            flops, case, method = c["gemm_flops"], "-", "-"
        else:
            cms, tms, tfl = c["ms_per_update"], t["ms_per_update_median"], t.get("gemm_flops_per_update")
            flops, case, method = c["gemm_flops_per_update"], c["case"], c["method"]
        kernels = ", ".join(f"{k} {c[k]}" for k in ("products", "conv") if k in c) or "-"
        gf = c["gemm_gflops_per_s"]
        print(f"| {c['bench']} | {case} | {method} | {c['memory']} | {c['lengths']} | {c['threads']} | {kernels} | {cms:.1f} | {tms:.1f} | "
              f"{tms / cms:.2f}x | {flops / 1e9:.2f} | {gf:.0f} | {100 * gf / peak[c['threads']]:.0f} % | "
              f"{'-' if tfl is None else f'{tfl / 1e9:.2f}'} |")
    pending = []
print()
print("FMA peak (cosil-bench peak):", ", ".join(f"{k} thread(s) {v:.0f} GFLOP/s" for k, v in sorted(peak.items())))
loads = [l.get("other_load", 0) for l in lines]
print("max other_load over all runs:", max(loads))
