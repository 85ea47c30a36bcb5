#!/bin/sh
# Seed-to-seed spread for the multiple-time-step validation: the same runs as run.sh for
# seeds 2.. (k = 1 exact, k = 10). Usage: sh runs/mts/seeds.sh MAGPILE K SEED...
MAGPILE=$1; k=$2; shift 2
for seed in "$@"; do
  out=runs/mts/f6_seta_k${k}_seed${seed}
  [ -f "$out/summary.json" ] && continue
  "$MAGPILE" run --f 6 --set a --insertions 2000 --seed "$seed" \
    --param dipole_update=exact --param magnetic_refresh_interval=$k --param removal=beyond_cutoff --out "$out" --quiet
done
