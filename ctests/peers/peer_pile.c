/* Benchmark 4 of docs/peers.md: the paper's pile, set (a) or (b) at f = 0, or set (a) at f > 0,
 * shortened to the number of insertions the LAMMPS references used
 * (reference/pile_<set>_lammps{-gs,}[-f<f>]_series.txt, "# param insertions"; the paper has
 * 12000). At f > 0 LAMMPS's dipole torque was removed every step (lammps/pile.py). magpile runs it with several seeds; each LAMMPS run must
 * fall inside the seed-to-seed scatter of each observable. The two LAMMPS runs differ only in
 * where its slip damping (proportional to the contact radius) equals magpile's constant
 * gamma_t: at a resting contact ("-gs", what a pile's friction mostly is) or at the overlap of a
 * 0.5 m/s impact (as in benchmark 2; 8 times smaller at rest).
 *
 *   usage: peer_pile <reference dir> [seeds (default 3)] [snapshot file prefix or -] [a|b] [f]
 *
 * With a prefix, each seed's final state is written to <prefix>_<seed>.txt as "x y r" lines
 * (m), the format of reference/pile_a_lammps*_final.txt, for the angle-of-repose analysis. */
#include "check.h"
#include "peer_ref.h"

#define MAXSEEDS 8
#define NQ 4
#define MAXN 20000

static const char *NAMES[] = {"grains in system at the end", "frozen on the bottom",
                              "outflow total", "insertion of the first outflow"};

/* Observables of one LAMMPS series (rows: step, in system, frozen, outflow total); returns the
 * number of insertions, 0 if the file is absent. */
static long load_series(const char *dir, const char *file, double q[NQ]) {
    static peer_ref ref;
    ref_load(&ref, dir, file);
    if (!ref.found || ref.rows == 0) return 0;
    long ins = (long)ref_param(dir, file, "insertions");
    CHECK(ins > 0 && ref.rows == ins);
    q[0] = ref.v[ref.rows - 1][1];
    q[1] = ref.v[ref.rows - 1][2];
    q[2] = ref.v[ref.rows - 1][3];
    q[3] = -1;
    for (int i = 0; i < ref.rows; i++)
        if (ref.v[i][3] > 0) {
            q[3] = (double)(i + 1);
            break;
        }
    return ins;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <reference dir> [seeds] [snapshot prefix]\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1];
    int seeds = argc > 2 ? atoi(argv[2]) : 3;
    if (seeds < 2 || seeds > MAXSEEDS) seeds = 3;
    const char *prefix = argc > 3 && strcmp(argv[3], "-") != 0 ? argv[3] : NULL;
    char set = argc > 4 ? argv[4][0] : 'a';
    if (set != 'a' && set != 'b') set = 'a';
    double force_ratio = argc > 5 ? atof(argv[5]) : 0.0;
    if (!(force_ratio >= 0.0)) force_ratio = 0.0;
    char fsuffix[32] = "";
    if (force_ratio > 0.0) snprintf(fsuffix, sizeof fsuffix, "-f%g", force_ratio);
    char variants[2][96];
    snprintf(variants[0], sizeof variants[0], "pile_%c_lammps-gs%s_series.txt", set, fsuffix);
    snprintf(variants[1], sizeof variants[1], "pile_%c_lammps%s_series.txt", set, fsuffix);

    double lq[2][NQ];
    int have[2] = {0, 0};
    long insertions = 0;
    for (int w = 0; w < 2; w++) {
        long ins = load_series(dir, variants[w], lq[w]);
        if (ins == 0) continue;
        if (insertions && ins != insertions) {
            printf("%s: %ld insertions, not %ld: skipped\n", variants[w], ins, insertions);
            continue;
        }
        insertions = ins;
        have[w] = 1;
    }
    if (!insertions) {
        printf("lammps: no reference file pile_%c_lammps*%s_series.txt, compared nothing\n", set,
               fsuffix);
        return check_done("peer_pile");
    }

    double mq[MAXSEEDS][NQ];
    for (int s = 0; s < seeds; s++) {
        magpile_config c;
        OK(magpile_config_paper(set == 'a' ? MAGPILE_SET_A : MAGPILE_SET_B, force_ratio, &c));
        c.seed = 1 + (uint64_t)s;
        c.insertion_count = (uint64_t)insertions;
        magpile_sim *sim;
        OK(magpile_sim_create(&c, &sim));
        /* The LAMMPS driver's sampling: after step 1 + k * 3000, just before insertion k + 1
         * (a gentle insertion may come late, the schedule stays). */
        OK(magpile_sim_step(sim, 1));
        mq[s][3] = -1;
        uint64_t n = 0, frozen = 0, out = 0;
        for (long k = 0; k < insertions; k++) {
            OK(magpile_sim_step(sim, 3000));
            OK(magpile_sim_get_outflow_total(sim, &out));
            if (out > 0 && mq[s][3] < 0) mq[s][3] = (double)(k + 1);
        }
        OK(magpile_sim_get_particle_count(sim, &n));
        OK(magpile_sim_get_frozen_count(sim, &frozen));
        mq[s][0] = (double)n;
        mq[s][1] = (double)frozen;
        mq[s][2] = (double)out;
        if (prefix && n <= MAXN) {
            char path[1024];
            snprintf(path, sizeof path, "%s_%d.txt", prefix, s + 1);
            FILE *f = fopen(path, "w");
            static double pos[2 * MAXN], dia[MAXN];
            size_t needed;
            OK(magpile_sim_get_positions(sim, pos, 2 * MAXN, &needed));
            OK(magpile_sim_get_diameters(sim, dia, MAXN, &needed));
            if (f) {
                for (uint64_t i = 0; i < n; i++)
                    fprintf(f, "%.17g %.17g %.17g\n", pos[2 * i], pos[2 * i + 1], dia[i] / 2);
                fclose(f);
            }
        }
        magpile_sim_free(sim);
    }

    printf("benchmark 4: pile, set (%c), f = %g, %ld insertions (the paper: 12000), %d magpile "
           "seeds\n",
           set, force_ratio, insertions, seeds);
    printf("%-31s | %-19s | %-17s | %s\n", "quantity", "magpile mean +- sd", "lammps gamma@rest",
           "lammps gamma@impact");
    for (int q = 0; q < NQ; q++) {
        double m = 0, v = 0;
        for (int s = 0; s < seeds; s++) m += mq[s][q] / seeds;
        for (int s = 0; s < seeds; s++) v += (mq[s][q] - m) * (mq[s][q] - m) / (seeds - 1);
        double sd = sqrt(v);
        printf("%-31s | %8.1f +- %-7.1f | %17.1f | %17.1f\n", NAMES[q], m, sd,
               have[0] ? lq[0][q] : NAN, have[1] ? lq[1][q] : NAN);
        /* One LAMMPS run against the scatter of magpile's seeds: the codes share the contact
         * law, walls, sticky bottom, insertion and removal rules (and at f > 0 the dipole
         * forces, with LAMMPS's dipole torque removed); they differ in the slip
         * damping's dependence on the contact radius, LAMMPS's single damping eta for all grain
         * sizes, and the random streams. The LAMMPS value must lie within 3 sd of magpile's
         * mean (times sqrt(1 + 1/seeds) for the mean's own error), with a floor of 3 grains for
         * quantities that hardly scatter. The sd of n seeds is itself uncertain by about
         * 1/sqrt(2(n - 1)): ~50 % with 3 seeds, ~32 % with the 6 that tests/peers.rs uses, so
         * this catches gross disagreements only; docs/peers.md reads the numbers. */
        double tol = 3.0 * sd * sqrt(1.0 + 1.0 / seeds);
        if (tol < 3.0) tol = 3.0;
        /* The first outflow (q = 3, -1 = none yet) is a number only where every run had one:
         * a short f > 0 pile may end before it spills (a mean of -1s and insertion numbers
         * means nothing). Then it is only printed; a LAMMPS run that spilled more than 3 grains
         * where no magpile seed did (or the reverse) still fails, through the outflow total. */
        int comparable = 1;
        if (q == 3) {
            for (int s = 0; s < seeds; s++)
                if (mq[s][3] < 0) comparable = 0;
            for (int w = 0; w < 2; w++)
                if (have[w] && lq[w][3] < 0) comparable = 0;
            if (!comparable) printf("%-31s   (not compared: some run had no outflow)\n", "");
        }
        /* The run matched at rest (w = 0) models the pile's resting contacts as magpile does:
         * two-sided. The run matched at impact (w = 1) has 8 times less slip damping at rest,
         * a known model deviation that makes a weaker pile (docs/peers.md, benchmark 4): it is
         * checked one-sided, not stronger than magpile's by more than the tolerance (grains
         * in the system and the first outflow not later/higher, the outflow total not lower;
         * the random base, two-sided). */
        static const int WEAKER[NQ] = {-1, 0, +1, -1};
        if (have[0] && comparable) CHECK(fabs(lq[0][q] - m) <= tol);
        if (have[1] && comparable) {
            if (WEAKER[q] < 0) CHECK(lq[1][q] - m <= tol);
            if (WEAKER[q] > 0) CHECK(m - lq[1][q] <= tol);
            if (WEAKER[q] == 0) CHECK(fabs(lq[1][q] - m) <= tol);
        }
    }
    return check_done("peer_pile");
}
