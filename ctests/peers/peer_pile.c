/* Benchmark 4 of docs/peers.md: the paper's pile, set (a) or (b) at f = 0, or set (a) at f > 0,
 * shortened to the number of insertions the peer references used
 * (reference/pile_<set>_<peer>[-f<f>]_series.txt, "# param insertions"; the paper has 12000).
 * At f > 0 LAMMPS's dipole torque was removed every step (lammps/pile.py). magpile runs it with
 * several seeds; each peer run must fall inside the seed-to-seed scatter of each observable,
 * two-sided where the peer models the pile's contacts as magpile does, one-sided where a known
 * model difference pushes it one way:
 *
 *   lammps-gs  LAMMPS, slip damping (proportional to the contact radius) equal to magpile's
 *              gamma_t at a resting contact: two-sided;
 *   lammps     the same matched at the overlap of a 0.5 m/s impact (8 times smaller at rest):
 *              a weaker pile, one-sided;
 *   yade       (sets a and b, f = 0) Hertz-Mindlin with a tangential spring: static friction,
 *              which magpile lacks, holds a stronger pile, one-sided (set b: the gentle
 *              insertion of lammps/pile.py, emulated in yade/pile.py);
 *   liggghts   (sets a and b, f = 0) tangential no_history, slip damping ~12 times weaker
 *              than gamma_t at rest: a weaker pile, one-sided (set b: the same gentle
 *              insertion, emulated in liggghts/pile.in: the grains arrive at rest, so the
 *              pile is held by its resting contacts, where the slip damping is the ~12 times
 *              weaker one, against 4.4 times at a 0.5 m/s impact; the static heaps of
 *              benchmark 3 are flatter in LIGGGHTS for the same reason: the same direction).
 *
 * A peer case may have several runs, draws of the insertions with other random seeds
 * (run_peers.py's PEERS_PILE_DRAW=k: pile_<set>_<peer>[-f<f>]_draw<k>_series.txt beside draw 1's
 * file without the suffix); the mean of its draws is compared with magpile's mean.
 *
 *   usage: peer_pile <reference dir> [seeds (default 3)] [snapshot file prefix or -] [a|b] [f]
 *
 * With a prefix, each seed's final state is written to <prefix>_<seed>.txt as "x y r" lines
 * (m), the format of reference/pile_a_<peer>*_final.txt, for the angle-of-repose analysis, and
 * its counts after every insertion to <prefix>_<seed>_series.txt (step, grains in the system,
 * frozen, outflow total: the columns of the peers' _series.txt files), for the grains in the
 * system versus time in ctests/peers/report.py. */
#include "check.h"
#include "peer_ref.h"

#define MAXSEEDS 8
#define MAXDRAWS 8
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
    /* The peer runs, with the direction a known model difference moves them: +1 a weaker pile
     * than magpile's, -1 a stronger one, 0 none expected (two-sided). */
    enum { NRUNS = 4 };
    static const char *PEER[NRUNS] = {"lammps-gs", "lammps", "yade", "liggghts"};
    static const char *LABEL[NRUNS] = {"lammps gamma@rest", "lammps gamma@impact", "yade",
                                       "liggghts"};
    static const int EXPECT[NRUNS] = {0, +1, -1, +1};
    /* lq[w][d]: draw d + 1 of peer case w; have[w]: how many draws were found. */
    static double lq[NRUNS][MAXDRAWS][NQ];
    int have[NRUNS] = {0};
    long insertions = 0;
    for (int w = 0; w < NRUNS; w++) {
        for (int d = 0; d < MAXDRAWS; d++) {
            char file[128];
            if (d == 0)
                snprintf(file, sizeof file, "pile_%c_%s%s_series.txt", set, PEER[w], fsuffix);
            else
                snprintf(file, sizeof file, "pile_%c_%s%s_draw%d_series.txt", set, PEER[w],
                         fsuffix, d + 1);
            long ins = load_series(dir, file, lq[w][have[w]]);
            if (ins == 0) continue;
            if (insertions && ins != insertions) {
                printf("%s: %ld insertions, not %ld: skipped\n", file, ins, insertions);
                continue;
            }
            insertions = ins;
            have[w]++;
        }
    }
    if (!insertions) {
        printf("peers: no reference file pile_%c_<peer>%s_series.txt, compared nothing\n", set,
               fsuffix);
        return check_done("peer_pile");
    }

    double mq[MAXSEEDS][NQ];
    for (int s = 0; s < seeds; s++) {
        magpile_config c;
        OK(magpile_config_paper(set == 'a' ? MAGPILE_SET_A : MAGPILE_SET_B, force_ratio, &c, sizeof c));
        c.seed = 1 + (uint64_t)s;
        c.insertion_count = (uint64_t)insertions;
        /* The peers' scripts remove grains by the removal sentence read word for word (right
         * of the end or under the bottom, beyond the cutoff from the corner, at any height):
         * compare like with like (docs/peers.md). */
        c.removal = MAGPILE_REMOVAL_BEYOND_CUTOFF;
        magpile_sim *sim;
        OK(magpile_sim_create(&c, &sim));
        /* The LAMMPS driver's sampling: after step 1 + k * 3000, just before insertion k + 1
         * (a gentle insertion may come late, the schedule stays). */
        OK(magpile_sim_step(sim, 1));
        mq[s][3] = -1;
        uint64_t n = 0, frozen = 0, out = 0;
        FILE *series = NULL;
        if (prefix) {
            char path[1024];
            snprintf(path, sizeof path, "%s_%d_series.txt", prefix, s + 1);
            series = fopen(path, "w");
            CHECK(series != NULL);
            if (series)
                fprintf(series, "# magpile seed %d, set (%c), f = %g\n"
                                "# columns: step grains_in_system frozen outflow_total\n",
                        s + 1, set, force_ratio);
        }
        for (long k = 0; k < insertions; k++) {
            OK(magpile_sim_step(sim, 3000));
            OK(magpile_sim_get_outflow_total(sim, &out));
            if (out > 0 && mq[s][3] < 0) mq[s][3] = (double)(k + 1);
            if (series) {
                OK(magpile_sim_get_particle_count(sim, &n));
                OK(magpile_sim_get_frozen_count(sim, &frozen));
                fprintf(series, "%ld %llu %llu %llu\n", 1 + 3000 * (k + 1), (unsigned long long)n,
                        (unsigned long long)frozen, (unsigned long long)out);
            }
        }
        if (series) CHECK(fclose(series) == 0);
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
    printf("%-31s | %-19s", "quantity", "magpile mean +- sd");
    for (int w = 0; w < NRUNS; w++)
        if (have[w]) printf(" | %19s", LABEL[w]);
    printf("\n%-31s | %-19s", "", "");
    for (int w = 0; w < NRUNS; w++)
        if (have[w]) {
            char label[32];
            snprintf(label, sizeof label, have[w] > 1 ? "mean of %d draws" : "%d draw", have[w]);
            printf(" | %19s", label);
        }
    printf("\n");
    for (int q = 0; q < NQ; q++) {
        double m = 0, v = 0;
        for (int s = 0; s < seeds; s++) m += mq[s][q] / seeds;
        for (int s = 0; s < seeds; s++) v += (mq[s][q] - m) * (mq[s][q] - m) / (seeds - 1);
        double sd = sqrt(v);
        /* Each peer case: the mean and sd of its draws. */
        double pm[NRUNS] = {0}, psd[NRUNS] = {0};
        for (int w = 0; w < NRUNS; w++) {
            for (int d = 0; d < have[w]; d++) pm[w] += lq[w][d][q] / have[w];
            for (int d = 0; d < have[w] && have[w] > 1; d++)
                psd[w] += (lq[w][d][q] - pm[w]) * (lq[w][d][q] - pm[w]) / (have[w] - 1);
            psd[w] = sqrt(psd[w]);
        }
        printf("%-31s | %8.1f +- %-7.1f", NAMES[q], m, sd);
        for (int w = 0; w < NRUNS; w++)
            if (have[w]) printf(" | %19.1f", pm[w]);
        printf("\n%-31s   magpile seeds:", "");
        for (int s = 0; s < seeds; s++) printf(" %.0f", mq[s][q]);
        for (int w = 0; w < NRUNS; w++) {
            if (have[w] < 2) continue;
            printf("; %s draws:", PEER[w]);
            for (int d = 0; d < have[w]; d++) printf(" %.0f", lq[w][d][q]);
            printf(" (sd %.1f)", psd[w]);
        }
        printf("\n");
        /* A peer's runs against the scatter of magpile's seeds. LAMMPS shares the contact law,
         * walls, sticky bottom, insertion and removal rules (and at f > 0 the dipole forces,
         * with LAMMPS's dipole torque removed); it differs in the slip damping's dependence on
         * the contact radius, its single damping eta for all grain sizes, and the random
         * streams. YADE and LIGGGHTS share the geometry, the rules, the grains inserted (the
         * draws of LAMMPS's run) and the elastic law, not the damping or friction laws
         * (docs/peers.md). The mean of the peer's k draws must lie within 3 standard errors
         * of the difference of two means, 3 sd sqrt(1/k + 1/seeds) (one draw: the 3 sd
         * sqrt(1 + 1/seeds) of a single run), with a floor of 3 grains for quantities that
         * hardly scatter. sd is magpile's seeds' sd; with two or more draws, the pooled sd of
         * seeds and draws (the same scatter if the codes agree, which is what is tested). The
         * sd of n runs is itself uncertain by about 1/sqrt(2(n - 1)): ~32 % with the 6 seeds
         * that tests/peers.rs uses, so this catches gross disagreements only; more draws
         * narrow it as 1/sqrt(k). docs/peers.md reads the numbers. */
        double tolw[NRUNS];
        for (int w = 0; w < NRUNS; w++) {
            double s_pool = sd;
            if (have[w] > 1)
                s_pool = sqrt(((seeds - 1) * sd * sd + (have[w] - 1) * psd[w] * psd[w]) /
                              (seeds + have[w] - 2));
            tolw[w] = have[w] ? 3.0 * s_pool * sqrt(1.0 / have[w] + 1.0 / seeds) : 0.0;
            if (tolw[w] < 3.0) tolw[w] = 3.0;
        }
        /* The first outflow (q = 3, -1 = none yet) is a number only where every run had one:
         * a short f > 0 pile may end before it spills (a mean of -1s and insertion numbers
         * means nothing). Then it is only printed; a peer run that spilled more than 3 grains
         * where no magpile seed did (or the reverse) still fails, through the outflow total. */
        int comparable = 1;
        if (q == 3) {
            for (int s = 0; s < seeds; s++)
                if (mq[s][3] < 0) comparable = 0;
            for (int w = 0; w < NRUNS; w++)
                for (int d = 0; d < have[w]; d++)
                    if (lq[w][d][3] < 0) comparable = 0;
            if (!comparable) printf("%-31s   (not compared: some run had no outflow)\n", "");
        }
        /* A weaker pile holds fewer grains and spills more and earlier (WEAKER[q]: the sign of
         * the change; the random base, 0, is compared two-sided for every run). A run expected
         * weaker (EXPECT +1) may lie any distance on the weaker side, but no more than the
         * tolerance on the stronger side; a run expected stronger (-1) the reverse. */
        static const int WEAKER[NQ] = {-1, 0, +1, -1};
        for (int w = 0; w < NRUNS; w++) {
            if (!have[w] || !comparable) continue;
            int dir = WEAKER[q] * EXPECT[w]; /* expected sign of (peer - magpile), 0: none */
            double dev = pm[w] - m, tol = tolw[w];
            int ok = dir < 0 ? dev <= tol : dir > 0 ? -dev <= tol : fabs(dev) <= tol;
            if (!ok)
                printf("%-31s   %s: %+.1f from magpile's mean, tolerance %.1f (%s)\n", "", PEER[w],
                       dev, tol,
                       dir < 0   ? "one-sided, expected lower"
                       : dir > 0 ? "one-sided, expected higher"
                                 : "two-sided");
            CHECK(ok);
        }
    }
    return check_done("peer_pile");
}
