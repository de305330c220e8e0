"""The state error of each solver setting after 20 steps on the same flow (step_error.sh), against the
1e-11 solve: rms and largest velocity difference, rms position and pressure difference.

usage: python3 step_error.py OUT_DIR
"""
import json
import math
import os
import sys

def state(d):
    p = json.load(open(os.path.join(d, "checkpoint.json")))["particles"]
    return p["position"], p["velocity"], p["pressure"]

def rms(x):
    return math.sqrt(sum(y * y for y in x) / len(x))

out = sys.argv[1]
tp, tv, tpr = state(os.path.join(out, "truth"))
print("| setting | velocity rms (m/s) | velocity max (m/s) | position rms (m) | pressure rms (Pa) |")
print("|---|---:|---:|---:|---:|")
for name in ["rebuilt_1e-8", "rebuilt_1e-6", "kept4_nothing_1e-6", "kept4_galerkin_1e-6"]:
    p, v, pr = state(os.path.join(out, name))
    dv = [math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(v, tv)]
    dp = [math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(p, tp)]
    dpr = [a - b for a, b in zip(pr, tpr)]
    print(f"| {name} | {rms(dv):.2e} | {max(dv):.2e} | {rms(dp):.2e} | {rms(dpr):.2e} |")
print(f"\n(the pressure's own rms: {rms(tpr):.3e} Pa)")
