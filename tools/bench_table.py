#!/usr/bin/python3
"""Turns a log of alternating cosil-bench / PyTorch JSON lines (bench/run_side_by_side.sh) into the markdown
tables of docs/performance.md. Usage: /usr/bin/python3 tools/bench_table.py LOG"""
import json
import sys

lines = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
peak = {l["threads"]: l["fma_gflops_per_s"] for l in lines if l.get("bench") == "peak"}
rows = [l for l in lines if l.get("bench") != "peak"]
print("| bench | case | method | memory | lengths | threads | cosil ms | PyTorch ms | speed-up | cosil GFLOP (performed) | cosil GFLOP/s | % of FMA peak | PyTorch GFLOP (padded) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for c, t in zip(rows[0::2], rows[1::2]):
    if c.get("bench") == "sequence":
        cms, tms, tfl = c["ms_per_iter"], t["ms_fwd_bwd_median"], t["gemm_flops"]
        flops, case, method = c["gemm_flops"], "-", "-"
    else:
        cms, tms, tfl = c["ms_per_update"], t["ms_per_update_median"], t.get("gemm_flops_per_update")
        flops, case, method = c["gemm_flops_per_update"], c["case"], c["method"]
    gf = c["gemm_gflops_per_s"]
    print(f"| {c['bench']} | {case} | {method} | {c['memory']} | {c['lengths']} | {c['threads']} | {cms:.1f} | {tms:.1f} | "
          f"{tms / cms:.2f}x | {flops / 1e9:.2f} | {gf:.0f} | {100 * gf / peak[c['threads']]:.0f} % | "
          f"{'-' if tfl is None else f'{tfl / 1e9:.2f}'} |")
print()
print("FMA peak (cosil-bench peak):", ", ".join(f"{k} thread(s) {v:.0f} GFLOP/s" for k, v in sorted(peak.items())))
loads = [l.get("other_load", 0) for l in lines]
print("max other_load over all runs:", max(loads))
