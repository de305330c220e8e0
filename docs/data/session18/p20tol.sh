#!/bin/bash
# The default cylinder at D/dp 20 (cases/cylinder.ron, spacing 0.05, dt 0.002: the paper tunnel, Re 100,
# 25 s, one thread) at the solver tolerance 1e-8 (the case's) or 1e-6.
# usage: p20tol.sh MPS_DRIVER OUT_DIR TOLERANCE NAME
B=$1; OUT=$2; C=$(dirname "$0")/../../../cases/cylinder.ron
export RAYON_NUM_THREADS=1
"$B" run "$C" --set spacing=0.05 --set time.dt=0.002 --set time.end=25 --set output.recording=false \
  --set output.checkpoint_every=2000 --set pressure.solver.tolerance=$3 --out "$OUT/$4"
