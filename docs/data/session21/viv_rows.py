#!/usr/bin/env python3
"""One table row per elastic-body run folder: U*, the summary's A/D max and its amplitude_rms (sqrt 2 times
the rms of y over the analysis window from 8 s, growth included), f/f_n, the lift frequency, St, Cd, Cl
rms, the energy residual, fluid inside the body and the wall time (summary.json), plus the settled
amplitude from forces.csv (viv_windows.py's: the mean of the 2-s window maxima from 20 s, the windows
counted from 3 s).

Usage: viv_rows.py RUN_DIR [RUN_DIR ...]
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


from viv_windows import settled_amplitude  # noqa: E402


print("| U* | A/D settled (20 s on: mean, range of 2-s maxima) | A/D max | A/D sqrt 2 rms (window) | f / f_n | lift f (Hz) | St | Cd | Cl rms | energy residual (J/m) | fluid inside | wall s |")
print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for d in sys.argv[1:]:
    s = json.load(open(f"{d}/summary.json"))
    b = s["metrics"]["bodies"][0]
    m = b["motion"]
    u = 3.0 / m["natural_frequency"]
    a, lo, hi = settled_amplitude(d)
    print(
        f"| {u:.2f} | {a:.3f} ({lo:.3f}-{hi:.3f}) | {m['amplitude_max']:.3f} | {m['amplitude_rms']:.3f} |"
        f" {m['frequency_ratio']:.3f} | {m['lift_frequency']:.3f} | {b['strouhal']:.3f} | {b['cd_mean']:.3f} |"
        f" {b['cl_rms']:.3f} | {m['energy']['residual']:.0e} | {b['fluid_inside_body']} | {s['wall_seconds']:.0f} |"
    )
