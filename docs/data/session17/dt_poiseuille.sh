#!/bin/bash
# A smaller time step (session 17, docs/validation.md, "A smaller time step"): the Poiseuille start-up of
# cases/poiseuille.ron (NoSlip plates, 20 across, to 4 s) at its step 0.005 s and at 1/2, 1/5, 1/10 and 1/20
# of it, with the seed paper's source (Density 0.2) and the cylinder's scheme (Mixed 0.05, dummy pressure,
# corrective matrix), each per step and with the relaxation given for 0.005 s (reference_dt).
# usage: dt_poiseuille.sh MPS_DRIVER OUT_DIR     then: python3 dt_poiseuille.py OUT_DIR
set -e
B=$1; OUT=$2; C=$(dirname "$0")/../../../cases/poiseuille.ron
mkdir -p "$OUT"
for dt in 0.005 0.0025 0.001 0.0005 0.00025; do
  for scheme in paper paper_per_second cylinder cylinder_per_second; do
    case $scheme in
      paper) X=();;
      paper_per_second) X=(--set 'pressure.source=Density(relaxation: 0.2, reference_dt: Some(0.005))');;
      cylinder) X=(--set 'pressure.source=Mixed(relaxation: 0.05)' --set pressure.dummy_pressure=true
                   --set pressure.corrected_gradient=true);;
      cylinder_per_second) X=(--set 'pressure.source=Mixed(relaxation: 0.05, reference_dt: Some(0.005))'
                   --set pressure.dummy_pressure=true --set pressure.corrected_gradient=true);;
    esac
    RAYON_NUM_THREADS=1 "$B" run "$C" --set time.dt=$dt --set time.end=4 --set output.recording=false \
      "${X[@]}" --quiet --force --out "$OUT/${scheme}_dt$dt" > /dev/null
  done
done
