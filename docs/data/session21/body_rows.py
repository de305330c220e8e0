#!/usr/bin/env python3
"""Per-body figures of fixed-body tunnel runs from their summary.json: St, Cd = pressure + viscous +
collision, Cl rms, the lift noise ratio, the front pressure coefficient, fluid inside, and the stream.

Usage: body_rows.py RUN_DIR [RUN_DIR ...]
"""
import json
import sys

print("| run | body | St | Cd = pressure + viscous + collision | Cl rms | lift noise ratio | Cp front | fluid inside | stream U_s/U | wall s |")
print("|---|---|---:|---|---:|---:|---:|---:|---:|---:|")
for d in sys.argv[1:]:
    s = json.load(open(f"{d}/summary.json"))
    m = s["metrics"]
    for b in m["bodies"]:
        print(
            f"| {d} | {b['name']} | {b['strouhal']:.3f} | {b['cd_mean']:.3f} = {b['cd_pressure']:.3f} +"
            f" {b['cd_viscous']:.3f} + {b['cd_collision']:.3f} | {b['cl_rms']:.3f} | {b['lift_noise_ratio']:.1f} |"
            f" {b['front_pressure_coefficient']:.2f} | {b['fluid_inside_body']} | {m['stream_velocity'] / 3.0:.4f} |"
            f" {s['wall_seconds']:.0f} |"
        )
