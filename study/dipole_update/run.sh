#!/bin/sh
# The paper's set (a) at full length, three seeds, in the bounded (default) and the exact
# dipole update, at f = 6 and f = 14. MAGPILE is the release binary (cargo build --release).
# Each sweep skips finished runs and resumes stopped ones from their checkpoints.
#   sh study/dipole_update/run.sh bounded 6     # or: exact 6, bounded 14, exact 14
set -eu
MAGPILE=${MAGPILE:-target/release/magpile}
mode=$1
f=$2
out=study/dipole_update/$mode
"$MAGPILE" sweep --f "$f" --sets a --seeds 1,2,3 --insertions 12000 --jobs 1 \
    --param dipole_update="$mode" --out "$out"
