"""The rounding spread of a 25 s run of the default cylinder, and the solver tolerance against it
(docs/performance.md, session 18).

usage: python3 spread.py DIR...   (run folders or the copies in c10/, each holding summary.json; the ones
       whose scene has the tolerance 1e-8 form the ensemble, the others are compared with it)
"""
import json
import re
import statistics
import sys

rows = []
for d in sys.argv[1:]:
    s = json.load(open(f"{d}/summary.json"))
    m = s["metrics"]
    b = m["momentum_budget"]
    momentum = m["cd_conditioner"] - b["cd_momentum_rate"] - m["cd_side_walls"]
    scene = open(f"{d}/scene.ron").read()
    tolerance = float(re.search(r"tolerance: *([0-9.e+-]+)", scene).group(1))
    rows.append((d, tolerance, m["strouhal"], m["cd_mean"], momentum, m["cl_rms"], s["pressure_iterations_mean"]))

print("| run | tolerance | St | Cd | momentum Cd | Cl rms | PCG iterations a step |")
print("|---|---:|---:|---:|---:|---:|---:|")
for d, tol, st, cd, mom, cl, it in rows:
    print(f"| {d} | {tol:g} | {st:.4f} | {cd:.3f} | {mom:.3f} | {cl:.3f} | {it:.2f} |")
ensemble = [r for r in rows if r[1] == 1e-8]
if len(ensemble) > 1:
    print()
    for k, name in [(2, "St"), (3, "Cd"), (4, "momentum Cd"), (5, "Cl rms")]:
        values = [r[k] for r in ensemble]
        mean, sd = statistics.mean(values), statistics.stdev(values)
        others = ", ".join(f"{r[0]} {100 * (r[k] / mean - 1):+.1f} %" for r in rows if r[1] != 1e-8)
        print(f"- {name}: 1e-8 ensemble of {len(values)} mean {mean:.4f}, sd {100 * sd / mean:.1f} %, range "
              f"{100 * (min(values) / mean - 1):+.1f} to {100 * (max(values) / mean - 1):+.1f} %; {others}")
