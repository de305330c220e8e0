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

# The default cylinder's realisations: session 18's five rebuilt-every-step runs at 1e-8 that differ only
# in rounding (the spread) and its 1e-6 run, against the kept-hierarchy runs of keep.sh and keep2.sh.
import statistics

s18 = os.path.join(here, "..", "session18", "c10")
rebuilt = ["c10_ref", "c10_split", "c10_fromsweep", "c10_single", "c10_fast", "c10_tol1e-6"]
kept = ["c10_keep4", "c10_keep3_Nothing", "c10_keep5_Nothing", "c10_keep8_Nothing", "c10_keep4_Galerkin"]
runs = [(n, row(os.path.join(s18, n))) for n in rebuilt]
runs += [(n, row(os.path.join(sys.argv[1], n))) for n in kept
         if os.path.exists(os.path.join(sys.argv[1], n, "summary.json"))
         and json.load(open(os.path.join(sys.argv[1], n, "summary.json")))["status"] == "ok"]
print()
print("| run (paper tunnel, D/dp 10, Re 100, 25 s) | St | Cd | momentum Cd | Cl rms | PCG iterations a step |")
print("|---|---:|---:|---:|---:|---:|")
for n, r in runs:
    print(f"| {n} | {r[0]:.4f} | {r[1]:.3f} | {r[2]:.3f} | {r[3]:.3f} | {r[4]:.2f} |")
ensemble = [r for n, r in runs[:5]]
family = [r for n, r in runs[6:]]
print()
for k, name in [(0, "St"), (1, "Cd"), (2, "momentum Cd"), (3, "Cl rms")]:
    values = [r[k] for r in ensemble]
    mean, sd = statistics.mean(values), statistics.stdev(values)
    if family:
        f = statistics.mean(r[k] for r in family)
        spread = ", ".join(f"{100 * (r[k] / mean - 1):+.1f}" for r in family)
        print(f"- {name}: rounding ensemble of 5: mean {mean:.4f}, sd {100 * sd / mean:.1f} %; the {len(family)} kept runs "
              f"{spread} % (mean {100 * (f / mean - 1):+.1f} %, {(f - mean) / (sd / len(family) ** 0.5):+.1f} standard "
              f"errors of a mean of {len(family)})")

# Re 1e5 (paper tunnel, D/dp 10, 33 s): session 18's two rebuilt runs (1e-8, 1e-6), one more rebuilt 1e-6
# realisation (split sums, keep3.sh) and the kept runs.
print()
print("| run (paper tunnel, D/dp 10, Re 1e5, 33 s) | St | Cd | momentum Cd | Cl rms | PCG iterations a step |")
print("|---|---:|---:|---:|---:|---:|")
for d in [os.path.join(here, "..", "session18", "extremes", "e5_ref"), os.path.join(here, "..", "session18", "extremes", "e5_tol")] + \
        [os.path.join(sys.argv[1], n) for n in ["e5_split", "e5_keep4", "e5_keep3_Nothing"]]:
    if os.path.exists(f"{d}/summary.json") and json.load(open(f"{d}/summary.json"))["status"] == "ok":
        r = row(d)
        print(f"| {os.path.basename(d)} | {r[0]:.4f} | {r[1]:.3f} | {r[2]:.3f} | {r[3]:.3f} | {r[4]:.2f} |")
