#!/bin/bash
# The pressure solver's tolerance and the cheaper cycle on the default cylinder (cases/cylinder.ron: paper
# tunnel, D/dp 10, Re 100), 25 s, one thread. The 1e-8 reference is spread.sh's c10_ref (the same metrics
# as session 17's c10_dt004: same scene and command, byte-identical default path).
# usage: tol.sh MPS_DRIVER OUT_DIR
B=$1; OUT=$2; C=$(dirname "$0")/../../../cases/cylinder.ron
export RAYON_NUM_THREADS=1
common=(--set time.end=25 --set output.recording=false --set output.checkpoint_every=2000)
"$B" run "$C" "${common[@]}" --set pressure.solver.tolerance=1e-7 --out "$OUT/c10_tol1e-7"
"$B" run "$C" "${common[@]}" --set pressure.solver.tolerance=1e-6 --out "$OUT/c10_tol1e-6"
"$B" run "$C" "${common[@]}" --set 'pressure.solver.multigrid=(split_sums: true, residual: FromSweep)' --out "$OUT/c10_fast"
