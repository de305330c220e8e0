#!/bin/bash
# More realisations of the default cylinder (paper tunnel, D/dp 10, Re 100, 25 s) with a kept hierarchy:
# other periods and the Galerkin refresh, to tell a systematic change from the rounding spread (session 18's
# five realisations: sd St 1.3 %, Cd 1.0 %, momentum Cd 0.7 %, Cl rms 8.7 %). One thread each, in turn.
# usage: keep2.sh MPS_DRIVER OUT_DIR
B=$1; OUT=$2; S=$(dirname "$0")/../session18/c10/c10_tol1e-6/scene.ron
export RAYON_NUM_THREADS=1
m=pressure.solver.multigrid
for v in 3:Nothing 5:Nothing 4:Galerkin 8:Nothing; do
  "$B" run "$S" --set $m.rebuild_every=${v%%:*} --set $m.refresh=${v##*:} --out "$OUT/c10_keep${v%%:*}_${v##*:}" --quiet
done
