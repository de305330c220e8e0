#!/bin/bash
# Two more realisations of the wall-acceleration A/B: the same elastic cylinder (paper tunnel, D/dp 10,
# m* 3.183, U* 4.47, 30 s) with the 1 s transverse push shortened to 0.8 s or lengthened to 1.2 s.
cd /work/runs21
for dur in 0.8 1.2; do
  for b in 1fa9621 8dd86e6; do
    RAYON_NUM_THREADS=1 nice /work/pinned/mps-driver-$b run viv_def_paper.ron --out ab_p${dur}_$b \
      --set time.end=30.0 --set output.recording=false --set setup.perturbation.duration=$dur > ab_p${dur}_$b.log 2>&1 &
  done
  wait
done
