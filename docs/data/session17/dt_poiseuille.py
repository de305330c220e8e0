"""Rows of docs/validation.md's "A smaller time step" from the runs of dt_poiseuille.sh: the profile and
wall shear errors at 4 s per scheme and step.

usage: python3 dt_poiseuille.py DIR   (the OUT_DIR of dt_poiseuille.sh, or this folder's copy)
"""
import json
import os
import sys

root = sys.argv[1]
runs = {}
for tag in os.listdir(root):
    scheme, dt = tag.rsplit("_dt", 1)
    s = json.load(open(os.path.join(root, tag, "summary.json")))
    m = s["metrics"]
    runs[(scheme, float(dt))] = (m["velocity_l2_error"], m["wall_shear_error"], s["status"])
schemes = ["paper", "paper_per_second", "cylinder", "cylinder_per_second"]
steps = sorted({dt for _, dt in runs}, reverse=True)
print("| dt (s) | " + " | ".join(schemes) + " |")
print("|---:|" + "---:|" * len(schemes))
for dt in steps:
    cells = []
    for scheme in schemes:
        profile, shear, status = runs[(scheme, dt)]
        cells.append(f"{100 * profile:.1f} / {100 * shear:.1f} %" + ("" if status == "ok" else f" ({status})"))
    print(f"| {dt:g} | " + " | ".join(cells) + " |")
