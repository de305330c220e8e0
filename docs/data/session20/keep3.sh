#!/bin/bash
# Re 1e5 (paper tunnel, D/dp 10, 33 s): one more realisation of the default (rebuilt every step, the rows
# summed in four parts: a rounding-level change, as in session 18's spread) and one more with a kept
# hierarchy (3 steps), to size the spread there. One thread each, in turn.
# usage: keep3.sh MPS_DRIVER OUT_DIR
B=$1; OUT=$2; S=$(dirname "$0")/../session18/extremes/e5_tol/scene.ron
export RAYON_NUM_THREADS=1
m=pressure.solver.multigrid
"$B" run "$S" --set $m.split_sums=true --out "$OUT/e5_split" --quiet
"$B" run "$S" --set $m.rebuild_every=3 --set $m.refresh=Nothing --out "$OUT/e5_keep3_Nothing" --quiet
