#!/bin/sh
# The paper's whole study in the paper's model (the default, exact dipole update, every pair
# every step): set (a), then (b), then (c), three seeds per point, 12 000
# insertions each, into study/paper/runs (names f<F>_set<S>_seed<N>). Every sweep skips the
# finished runs, resumes stopped ones from their checkpoints and leaves runs that another
# process is making, so two copies of this script (one per core) share the work:
#   MAGPILE=target/release/magpile sh study/paper/run.sh &
#   MAGPILE=target/release/magpile sh study/paper/run.sh &
# The long f = 0 runs of Fig. 3 (144 000 insertions, the paper's 36 simulated minutes):
#   MAGPILE=target/release/magpile sh study/paper/run.sh long
set -eu
MAGPILE=${MAGPILE:-target/release/magpile}
out=study/paper/runs
sweep() { "$MAGPILE" sweep --insertions 12000 --jobs 1 --out "$out" "$@"; }
if [ "${1:-}" = long ]; then
    "$MAGPILE" sweep --f 0 --sets a,b,c --seeds 1 --insertions 144000 --jobs 1 \
        --out study/paper/long
    exit
fi
sweep --sets a --f 0,2,4,6,8,10,14,18,25 --seeds 1,2,3
sweep --sets b --f 0,2,4,6,8,10,14,18,25 --seeds 1,2,3
sweep --sets c --f 0,2,4,6,8,10 --seeds 1,2,3
