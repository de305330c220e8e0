#!/bin/bash
# The multigrid hierarchy kept for four steps (coarse levels and all: rebuild_every 4, refresh Nothing)
# against the case default (rebuilt every step), on the scenes of session 18's tolerance study at the
# case's tolerance 1e-6 (their summaries are the references), one thread each, one after another.
# usage: keep.sh MPS_DRIVER OUT_DIR
B=$1; OUT=$2; S=$(dirname "$0")/../session18
export RAYON_NUM_THREADS=1
keep=(--set pressure.solver.multigrid.rebuild_every=4 --set pressure.solver.multigrid.refresh=Nothing)
for pair in c10/c10_tol1e-6:c10_keep4 extremes/e5_tol:e5_keep4 extremes/e50_tol:e50_keep4 \
  open10/open10_tol1e-6:open10_keep4 p20/p20_tol1e-6:p20_keep4; do
  "$B" run "$S/${pair%%:*}/scene.ron" "${keep[@]}" --out "$OUT/${pair##*:}" --quiet
done
