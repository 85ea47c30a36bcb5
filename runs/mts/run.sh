#!/bin/sh
# Multiple-time-step validation (issue #6): the paper's set (a) at f = 6, shortened to 2000
# insertions (6 M steps), seed 1, magnetic forces refreshed every k steps; k = 1 is the exact
# model. Regenerate with:  sh runs/mts/run.sh [path/to/magpile]   (from the repository root)
MAGPILE=${1:-target/release/magpile}
for k in 10 20 50 5 100 1; do
  out=runs/mts/f6_seta_k${k}_seed1
  [ -f "$out/summary.json" ] && continue
  "$MAGPILE" run --f 6 --set a --insertions 2000 --seed 1 \
    --param dipole_update=exact --param magnetic_refresh_interval=$k --param removal=beyond_cutoff --out "$out" --quiet
done
