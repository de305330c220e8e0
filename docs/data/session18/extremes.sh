#!/bin/bash
# The stability extremes of the paper tunnel at D/dp 10 (Re 50 and 1e5, 33 s as `cargo xtask stability`)
# at the solver tolerance 1e-8 (the case's) or 1e-6, one thread.
# usage: extremes.sh MPS_DRIVER OUT_DIR RE TOLERANCE NAME
B=$1; OUT=$2; C=$(dirname "$0")/../../../cases/cylinder.ron
export RAYON_NUM_THREADS=1
"$B" run "$C" --reynolds "$3" --resolution 10 --set setup.tunnel=Paper --set time.end=33 \
  --set output.recording=false --set pressure.solver.tolerance=$4 --out "$OUT/$5"
