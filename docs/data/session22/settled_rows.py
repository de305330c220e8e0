#!/usr/bin/env python3
"""The settled response of VIV runs, read from `mps-driver analyse DIR --until-converged` (analysis.json).

Usage: settled_rows.py DRIVER RUN_DIR [RUN_DIR ...]

Runs the driver's `analyse --until-converged` on each run folder (it reads scene.ron and forces.csv and writes
analysis.json there), then prints one markdown row per run: the settled amplitude over the whole analysis
window (`settled`: mean amplitude of the whole cycles in the window's late half, least-largest, cycles,
trend), and where the stopping rule with the amplitude would have stopped (`settling_replay`) with the
settled amplitude up to there.
"""
import json
import subprocess
import sys


def main(argv):
    driver, dirs = argv[0], argv[1:]
    print("| run | end s | A/D settled (least-largest, cycles) | trend | rule stops at s | A/D at the stop | trend at the stop |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for d in dirs:
        subprocess.run([driver, "analyse", d, "--until-converged"], check=True, stdout=subprocess.DEVNULL)
        with open(f"{d}/analysis.json") as f:
            a = json.load(f)
        with open(f"{d}/summary.json") as f:
            end = json.load(f)["simulated_time"]
        settled = dict(a.get("settled", []))
        r = a["settling_replay"]
        at_stop = dict(r.get("settled", []))
        for name, s in settled.items():
            stop = r["stopped_at"]
            t = at_stop.get(name)
            run = d.rstrip("/").split("/")[-1]
            stop_cell = "never" if stop is None else "%.1f" % stop
            a_stop = "" if t is None else "%.3f" % t["amplitude"]
            trend_stop = "" if t is None else "%+.3f" % t["trend"]
            print(
                "| %s | %.1f | %.3f (%.3f-%.3f, %d) | %+.3f | %s | %s | %s |"
                % (run, end, s["amplitude"], s["least"], s["largest"], s["cycles"], s["trend"], stop_cell, a_stop, trend_stop)
            )


if __name__ == "__main__":
    main(sys.argv[1:])
