#!/usr/bin/env python3
"""The settled response of an elastic body from a run folder's forces.csv.

Usage: viv_windows.py RUN_DIR [RUN_DIR ...] [--from T] [--window W] [--diameter D] [--body NAME]

Prints, per run, the largest |y|/D in consecutive windows of W seconds (default 2) from 3 s, and the
settled amplitude: the mean and spread of those window maxima from T (default 20 s) to the end, which is
the steady-cycle amplitude once the response has stopped growing (the summary's amplitude_max is the
largest |y| over the whole analysis window, growth included). Also the mean Cd from T (forces.csv's raw
Cl carries the step-to-step pressure noise; the filtered Cl rms is the summary's).
Reads the pose column NAME_dy (default body name "cylinder").
"""
import csv
import sys


def window_maxima(d, window=2.0, body="cylinder", diameter=1.0):
    """(start, largest |y|/D) of consecutive windows of `window` seconds from 3 s, and the run's rows."""
    with open(f"{d}/forces.csv") as f:
        rows = list(csv.DictReader(f))
    t = [float(r["time"]) for r in rows]
    y = [float(r[f"{body}_dy"]) / diameter for r in rows]
    maxima, lo = [], 3.0
    while lo + window <= t[-1] + 1e-9:
        seg = [abs(v) for tt, v in zip(t, y) if lo <= tt < lo + window]
        maxima.append((lo, max(seg) if seg else float("nan")))
        lo += window
    return maxima, rows


def settled_amplitude(d, start=20.0, window=2.0, body="cylinder", diameter=1.0):
    """Mean, least and largest of the window maxima from `start`."""
    maxima, _ = window_maxima(d, window, body, diameter)
    settled = [m for lo, m in maxima if lo >= start]
    return sum(settled) / len(settled), min(settled), max(settled)


def main(argv):
    dirs, start, window, diameter, body = [], 20.0, 2.0, 1.0, "cylinder"
    it = iter(argv)
    for a in it:
        if a == "--from":
            start = float(next(it))
        elif a == "--window":
            window = float(next(it))
        elif a == "--diameter":
            diameter = float(next(it))
        elif a == "--body":
            body = next(it)
        else:
            dirs.append(a)
    for d in dirs:
        maxima, rows = window_maxima(d, window, body, diameter)
        t = [float(r["time"]) for r in rows]
        cd = [float(r["cd"]) for r in rows]
        settled = [m for lo, m in maxima if lo >= start]
        mean = sum(settled) / len(settled) if settled else float("nan")
        spread = (max(settled) - min(settled)) if settled else float("nan")
        late = [i for i, tt in enumerate(t) if tt >= start]
        cd_mean = sum(cd[i] for i in late) / len(late)
        print(f"{d}: |y|/D max by {window:g} s from 3 s: " + ", ".join(f"{m:.3f}" for _, m in maxima))
        print(
            f"{d}: settled from {start:g} s: A/D {mean:.3f} (window maxima {min(settled):.3f}-{max(settled):.3f},"
            f" spread {spread:.3f}); Cd {cd_mean:.3f} over {t[late[0]]:.1f}-{t[-1]:.1f} s"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
