#!/bin/bash
# 200 steps of a developed wake with a multigrid setting: a copy of a finished run (for session 20, the
# D/dp 20 sweep's Re 100 case, results/sweep/paper-d20/re100, stopped at t = 21.668 s) with the multigrid
# options edited, the stopping rule and the recording off, resumed for 0.4 s on one thread; prints the user
# CPU, the phases' seconds and the segment's mean PCG iterations (docs/performance.md, session 20).
# usage: ab.sh MPS_DRIVER SOURCE_RUN OUT_DIR NAME REBUILD_EVERY REFRESH [END]
B=$1; SRC=$2; OUT=$3; NAME=$4; END=${7:-22.068}
d=$OUT/$NAME; rm -rf "$d"; mkdir -p "$d"
cp "$SRC"/{checkpoint.json,forces.csv,series.csv,stream_profile.csv,summary.json} "$d"/
python3 - "$SRC/scene.ron" "$d/scene.ron" "$5" "$6" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
t = re.sub(r"rebuild_every: \d+,", f"rebuild_every: {sys.argv[3]},", t)
t = re.sub(r"refresh: \w+,", f"refresh: {sys.argv[4]},", t)
t = re.sub(r"stop_when_converged: Some\(\(.*?\)\),", "stop_when_converged: None,", t, flags=re.S)
t = t.replace("recording: true,", "recording: false,")
open(sys.argv[2], "w").write(t)
PY
start=$(python3 -c "import json; print(json.load(open('$d/checkpoint.json'))['time'])")
/usr/bin/time -f "$NAME user %U s" env RAYON_NUM_THREADS=1 "$B" run --resume "$d" --end "$END" --force-scene --quiet
python3 - "$d" "$start" <<'PY'
import csv, json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
rows = [r for r in csv.DictReader(open(sys.argv[1] + "/series.csv")) if float(r["time"]) > float(sys.argv[2]) + 1e-9]
its = [float(r["pressure_iterations"]) for r in rows]
print({k: round(v, 2) for k, v in s["timings"].items()}, f"iterations {sum(its) / len(its):.3f} over {len(its)} steps")
PY
