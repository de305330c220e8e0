"""The kept multigrid hierarchy (rebuild_every 4, refresh Nothing) against the case default, run by run
(docs/performance.md, session 20).

usage: python3 keep.py KEEP_DIR   (the folder keep.sh wrote, or docs/data/session20/keep; the references
       are session 18's summaries of the same scenes)
"""
import json
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
pairs = [("c10/c10_tol1e-6", "c10_keep4", "paper tunnel D/dp 10, Re 100, 25 s"),
         ("extremes/e5_tol", "e5_keep4", "paper tunnel D/dp 10, Re 1e5, 33 s"),
         ("extremes/e50_tol", "e50_keep4", "paper tunnel D/dp 10, Re 50, 33 s"),
         ("open10/open10_tol1e-6", "open10_keep4", "open tunnel D/dp 10, Re 100, 25 s"),
         ("p20/p20_tol1e-6", "p20_keep4", "paper tunnel D/dp 20, Re 100, 25 s")]


def row(d):
    s = json.load(open(f"{d}/summary.json"))
    m = s["metrics"]
    b = m["momentum_budget"]
    momentum = m["cd_conditioner"] - b["cd_momentum_rate"] - m["cd_side_walls"]
    return [m["strouhal"], m["cd_mean"], momentum, m["cl_rms"], s["pressure_iterations_mean"],
            s["timings"]["solve"], s["wall_seconds"], s.get("wall_pushes") or 0,
            s.get("pressure_unconverged_steps") or 0]


# Seconds are left out: the references ran in another session at another load (the speed is measured
# side by side, docs/performance.md).
print("| case | hierarchy | St | Cd | momentum Cd | Cl rms | PCG iterations a step | pushes, unconverged steps |")
print("|---|---|---:|---:|---:|---:|---:|---|")
for ref, keep, name in pairs:
    k = os.path.join(sys.argv[1], keep)
    if not os.path.exists(f"{k}/summary.json") or json.load(open(f"{k}/summary.json"))["status"] != "ok":
        continue
    a, b = row(os.path.join(here, "..", "session18", ref)), row(k)
    print(f"| {name} | every step | {a[0]:.4f} | {a[1]:.3f} | {a[2]:.3f} | {a[3]:.3f} | {a[4]:.2f} | {a[7]}, {a[8]} |")
    d = [100 * (b[i] / a[i] - 1) for i in range(5)]
    print(f"| | kept 4 steps | {b[0]:.4f} ({d[0]:+.1f} %) | {b[1]:.3f} ({d[1]:+.1f} %) | {b[2]:.3f} ({d[2]:+.1f} %) | "
          f"{b[3]:.3f} ({d[3]:+.1f} %) | {b[4]:.2f} ({d[4]:+.1f} %) | {b[7]}, {b[8]} |")
