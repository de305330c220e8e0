"""Rows of docs/validation.md's table "The sweep again with the default scheme and the stopping rule" from a
sweep folder's summaries (the figures by the measured stream U_s, then the classical blockage correction).

usage: python3 sweep_rows.py SWEEP_DIR   (results/sweep/paper-d20, or docs/data/session20/sweep-paper-d20)
"""
import glob
import json
import os
import sys

dirs = sorted(glob.glob(os.path.join(sys.argv[1], "re*")), key=lambda d: float(d.rsplit("re", 1)[1]))
print("| Re | St (U_s) | Cd (U_s) = pressure + friction | Cl rms (U_s) | U_s / U | exit non-uniformity | "
      "corrected St / Cd / Cl rms | momentum: conditioner / body + side walls | stopped | case wall s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for d in dirs:
    f = os.path.join(d, "summary.json")
    if not os.path.exists(f):
        continue
    s = json.load(open(f))
    if s["status"] != "ok":
        continue
    m = s["metrics"]
    sn, bc = m["stream_normalised"], m["blockage_corrected"]
    body = m["cd_mean"] + m["cd_side_walls"]
    # The imbalance counts the fluid's own momentum change over the window too (metrics.momentum_imbalance).
    apart = 100 * m["momentum_imbalance"] / m["cd_mean"]
    reason = s["stop_reason"].replace("_", " ")
    if reason == "converged":
        stop = f"converged at {s['simulated_time']:.1f} s ({m['shedding_cycles']:.1f} cycles)"
    else:
        stop = f"{reason} at {s['simulated_time']:.1f} s"
    print(f"| {m['reynolds']:g} | {sn['strouhal']:.4f} | {sn['cd_mean']:.3f} = {sn['cd_pressure']:.3f} + "
          f"{sn['cd_viscous']:.3f} | {sn['cl_rms']:.3f} | {sn['stream_to_target']:.4f} | "
          f"{100 * m['exit_nonuniformity']:.1f} % | {bc['strouhal']:.3f} / {bc['cd_mean']:.3f} / {bc['cl_rms']:.3f} | "
          f"{m['cd_conditioner']:.3f} / {body:.3f} ({apart:.1f} % apart) | {stop} | {s['wall_seconds']:.0f} |")
