#!/bin/bash
# Realisations of the default cylinder (cases/cylinder.ron, 25 s, one thread) that differ from the default
# only at rounding level (another summation order or rounding in the preconditioner, the same tolerance
# 1e-8), to measure how far a 25 s run's St, Cd and Cl rms move under rounding alone; plus the default
# itself again, for solve times measured in the same session as the tolerance runs.
# usage: spread.sh MPS_DRIVER OUT_DIR
B=$1; OUT=$2; C=$(dirname "$0")/../../../cases/cylinder.ron
export RAYON_NUM_THREADS=1
common=(--set time.end=25 --set output.recording=false --set output.checkpoint_every=2000)
"$B" run "$C" "${common[@]}" --out "$OUT/c10_ref"
"$B" run "$C" "${common[@]}" --set 'pressure.solver.multigrid=(split_sums: true)' --out "$OUT/c10_split"
"$B" run "$C" "${common[@]}" --set 'pressure.solver.multigrid=(residual: FromSweep)' --out "$OUT/c10_fromsweep"
"$B" run "$C" "${common[@]}" --set 'pressure.solver.multigrid=(precision: Single)' --out "$OUT/c10_single"
