#!/bin/bash
# The error one solver setting injects into the state, on the same flow: 20 steps of the default cylinder
# (paper tunnel, D/dp 10, Re 100) from the t = 25 s checkpoint of a run, with each setting, against the same
# 20 steps solved to 1e-11. Before the wake's chaos amplifies anything, the difference is what the solves
# leave (docs/performance.md, session 20). Then: python3 step_error.py OUT_DIR
# usage: step_error.sh MPS_DRIVER RUN_DIR OUT_DIR [END]   (RUN_DIR: a finished run with its checkpoint.json;
#        END: the time 20 steps after it, default 25.08 for a 25 s run at dt 0.004)
B=$1; SRC=$2; OUT=$3; END=${4:-25.08}
export RAYON_NUM_THREADS=1
one() {  # NAME REBUILD_EVERY REFRESH TOLERANCE
  d=$OUT/$1; rm -rf "$d"; mkdir -p "$d"
  cp "$SRC"/{checkpoint.json,forces.csv,series.csv,stream_profile.csv,summary.json} "$d"/
  sed -E -e "s/rebuild_every: [0-9]+,/rebuild_every: $2,/" -e "s/refresh: [A-Za-z]+,/refresh: $3,/" \
    -e "s/tolerance: [0-9.e+-]+,/tolerance: $4,/" "$SRC/scene.ron" > "$d/scene.ron"
  "$B" run --resume "$d" --end "$END" --force-scene --quiet
}
one truth 1 Galerkin 1e-11
one rebuilt_1e-8 1 Galerkin 1e-8
one rebuilt_1e-6 1 Galerkin 1e-6
one kept4_nothing_1e-6 4 Nothing 1e-6
one kept4_galerkin_1e-6 4 Galerkin 1e-6
