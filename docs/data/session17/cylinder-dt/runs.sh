#!/bin/bash
# The default cylinder (cases/cylinder.ron: paper tunnel, D/dp 10, Re 100), 25 s, at its step 0.004 s and
# at a half and a quarter of it, with the relaxation per step (the case) and per second (reference_dt 0.004 s).
# usage: runs.sh MPS_DRIVER OUT_DIR      rows: python3 ../../session16/table.py OUT_DIR/*
B=$1; OUT=$2; C=$(dirname "$0")/../../../../cases/cylinder.ron
export RAYON_NUM_THREADS=1
common=(--set time.end=25 --set output.recording=false --set output.checkpoint_every=2000)
per_second=(--set 'pressure.source=Mixed(relaxation: 0.05, reference_dt: Some(0.004))')
"$B" run "$C" "${common[@]}" --out "$OUT/c10_dt004"
"$B" run "$C" "${common[@]}" --set time.dt=0.002 --out "$OUT/c10_dt002"
"$B" run "$C" "${common[@]}" --set time.dt=0.002 "${per_second[@]}" --out "$OUT/c10_dt002_ref"
"$B" run "$C" "${common[@]}" --set time.dt=0.001 --out "$OUT/c10_dt001"
"$B" run "$C" "${common[@]}" --set time.dt=0.001 "${per_second[@]}" --out "$OUT/c10_dt001_ref"
