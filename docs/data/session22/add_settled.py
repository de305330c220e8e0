#!/usr/bin/env python3
"""Adds the settled amplitude to a VIV table written before it existed.

Usage: add_settled.py TABLE STUDY_DIR OUT

TABLE is a viv.csv of `cargo xtask viv` from before the columns amplitude_settled / amplitude_trend /
reynolds; STUDY_DIR the study folder whose case folders (u3p5, u4, u4p47, ...) hold analysis.json of
`mps-driver analyse` (docs/data/session22/settled_rows.py runs it). Writes OUT with the columns in the
order of today's table, the settled figures from analysis.json's `settled`, and Re from summary.json.
"""
import csv
import json
import sys

HEADER = ["reduced_velocity", "amplitude_settled", "amplitude_trend", "amplitude_max", "amplitude_rms",
          "frequency_ratio", "strouhal", "cd_mean", "energy_residual", "steps", "simulated_time",
          "wall_seconds", "status", "reynolds"]


def folder(u):
    text = ("%.2f" % float(u)).rstrip("0").rstrip(".")
    return "u" + text.replace(".", "p")


def main(table, study, out):
    with open(table) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        d = f"{study}/{folder(r['reduced_velocity'])}"
        with open(f"{d}/analysis.json") as f:
            settled = dict(json.load(f).get("settled", []))
        with open(f"{d}/summary.json") as f:
            re = json.load(f)["metrics"]["reynolds"]
        s = next(iter(settled.values()), None)
        r["amplitude_settled"] = "" if s is None else "%.4f" % s["amplitude"]
        r["amplitude_trend"] = "" if s is None else "%.3f" % s["trend"]
        r["reynolds"] = "%.1f" % re
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=HEADER, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in HEADER})


if __name__ == "__main__":
    main(*sys.argv[1:4])
