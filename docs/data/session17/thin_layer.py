"""Rows of docs/validation.md's "The wall shear of a thin layer" from the runs of thin_layer.sh: per run and
sample time, the layer thickness sqrt(nu t) in spacings, the wall shear error of the two plates' mean against
the series, its viscous and pressure-pair parts, and the profile error.

usage: python3 thin_layer.py DIR   (the OUT_DIR of thin_layer.sh, or this folder's copy)
"""
import json
import math
import os
import re
import sys


def scene_number(text, field):
    return float(re.search(rf"^\s*{field}: ([0-9.eE+-]+),", text, re.M).group(1))


root = sys.argv[1]
print("| run | sqrt(nu t) / l0 | wall shear error | viscous part | pressure pairs | profile error |")
print("|---|---:|---:|---:|---:|---:|")
for tag in sorted(os.listdir(root)):
    path = os.path.join(root, tag, "summary.json")
    if not os.path.exists(path):
        continue
    s = json.load(open(path))
    m = s["metrics"]
    scene = open(os.path.join(root, tag, "scene.ron")).read()
    nu, l0 = scene_number(scene, "viscosity"), scene_number(scene, "spacing")
    profiles = [e["error"] for e in m["velocity_l2_error_at"]] + [m["velocity_l2_error"]]
    for w, e in zip(m["wall_shear_at"], profiles):
        exact = w["bottom_exact"]
        total = 0.5 * (w["bottom"] + w["top"]) / exact - 1
        viscous = 0.5 * (w["bottom_viscous"] + w["top_viscous"]) / exact - 1
        delta = math.sqrt(nu * w["time"]) / l0
        print(f"| {tag} | {delta:.2f} | {100 * total:+.1f} % | {100 * viscous:+.1f} % "
              f"| {100 * (total - viscous):+.1f} % | {100 * e:.2f} % |")
