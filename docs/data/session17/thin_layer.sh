#!/bin/bash
# The wall shear of a boundary layer one to four spacings thick (session 17, docs/validation.md, "The wall
# shear of a thin layer"): the Poiseuille start-up of cases/poiseuille.ron at a fiftieth of its viscosity
# (nu = 0.002 m^2/s), where the layer at each wall is sqrt(nu t) thick while the core accelerates at F.
# usage: thin_layer.sh MPS_DRIVER OUT_DIR     then: python3 thin_layer.py OUT_DIR
set -e
B=$1; OUT=$2; C=$(dirname "$0")/../../../cases/poiseuille.ron
mkdir -p "$OUT"
for across in 20 40; do
  spacing=$(python3 -c "print(1.0 / $across)")
  # sqrt(nu t) = l0 / 2, l0, 2 l0 and 4 l0 at 20 across (twice as many spacings at 40 across)
  for model in NoSlip '{"NoSlipMirror":{"beta_max":6.0}}' '{"NoSlipMirror":{"beta_max":2.0}}'; do
    tag=$(echo "$model" | tr -dc 'a-zA-Z0-9.')_$across
    RAYON_NUM_THREADS=1 "$B" run "$C" --set viscosity=0.002 --set time.dt=0.01 --set time.end=20 \
      --set spacing=$spacing --set "setup.wall_model=$model" --set 'setup.sample_times=[0.3125,1.25,5.0]' \
      --set output.recording=false --quiet --force --out "$OUT/$tag"
  done
done
