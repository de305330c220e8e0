#!/bin/sh
# Copies a run folder's scene.ron, summary.json and forces.csv to OUT with forces.csv cut at time T (s), so
# `mps-driver analyse OUT` reads the run as if it had ended at T (to compare two runs over the same span).
# Usage: truncated.sh RUN_DIR T OUT
set -e
run=$1; t=$2; out=$3
mkdir -p "$out"
cp "$run/scene.ron" "$run/summary.json" "$out/"
awk -F, -v t="$t" 'NR == 1 || $1 + 0 <= t + 1e-9' "$run/forces.csv" > "$out/forces.csv"
