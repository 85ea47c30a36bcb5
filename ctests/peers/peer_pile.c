/* Benchmark 4 of docs/peers.md: the paper's pile, set (a) at f = 0, shortened to the number of
 * insertions the LAMMPS reference used (reference/pile_a_lammps_series.txt, "# param
 * insertions"). magpile runs it with several seeds; the peer's single run must fall inside the
 * seed-to-seed scatter of each observable.
 *
 *   usage: peer_pile <reference dir> [seeds (default 3)] [snapshot file prefix]
 *
 * With a prefix, each seed's final state is written to <prefix>_<seed>.txt as "x y r" lines
 * (m), the format of reference/pile_a_lammps_final.txt, for the angle-of-repose analysis. */
#include "check.h"
#include "peer_ref.h"

#define MAXSEEDS 8
#define NQ 4

static const char *NAMES[] = {"grains in system at the end", "frozen on the bottom",
                              "outflow total", "step of the first outflow / 3000"};

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <reference dir> [seeds] [snapshot prefix]\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1];
    int seeds = argc > 2 ? atoi(argv[2]) : 3;
    if (seeds < 2 || seeds > MAXSEEDS) seeds = 3;
    const char *prefix = argc > 3 ? argv[3] : NULL;
    static peer_ref ref;
    ref_load(&ref, dir, "pile_a_lammps_series.txt");
    if (!ref.found) {
        printf("lammps: no reference file pile_a_lammps_series.txt, compared nothing\n");
        return check_done("peer_pile");
    }
    long insertions = (long)ref_param(dir, "pile_a_lammps_series.txt", "insertions");
    CHECK(insertions > 0 && ref.rows == insertions);
    double lq[NQ] = {ref.v[ref.rows - 1][1], ref.v[ref.rows - 1][2], ref.v[ref.rows - 1][3], -1};
    for (int i = 0; i < ref.rows; i++)
        if (ref.v[i][3] > 0) {
            lq[3] = ref.v[i][0] / 3000.0;
            break;
        }
    double mq[MAXSEEDS][NQ];
    for (int s = 0; s < seeds; s++) {
        magpile_config c;
        OK(magpile_config_paper(MAGPILE_SET_A, 0.0, &c));
        c.seed = 1 + (uint64_t)s;
        c.insertion_count = (uint64_t)insertions;
        magpile_sim *sim;
        OK(magpile_sim_create(&c, &sim));
        /* The same sampling as the LAMMPS driver: after step 1 + k * 3000. */
        OK(magpile_sim_step(sim, 1));
        mq[s][3] = -1;
        uint64_t n = 0, frozen = 0, out = 0;
        for (long k = 0; k < insertions; k++) {
            OK(magpile_sim_step(sim, 3000));
            OK(magpile_sim_get_outflow_total(sim, &out));
            if (out > 0 && mq[s][3] < 0) mq[s][3] = (double)(1 + 3000 * (k + 1)) / 3000.0;
        }
        OK(magpile_sim_get_particle_count(sim, &n));
        OK(magpile_sim_get_frozen_count(sim, &frozen));
        mq[s][0] = (double)n;
        mq[s][1] = (double)frozen;
        mq[s][2] = (double)out;
        if (prefix) {
            char path[1024];
            snprintf(path, sizeof path, "%s_%d.txt", prefix, s + 1);
            FILE *f = fopen(path, "w");
            static double pos[2 * 20000], dia[20000];
            size_t needed;
            if (f && n <= 20000) {
                OK(magpile_sim_get_positions(sim, pos, 2 * 20000, &needed));
                OK(magpile_sim_get_diameters(sim, dia, 20000, &needed));
                for (uint64_t i = 0; i < n; i++)
                    fprintf(f, "%.17g %.17g %.17g\n", pos[2 * i], pos[2 * i + 1], dia[i] / 2);
            }
            if (f) fclose(f);
        }
        magpile_sim_free(sim);
    }
    printf("benchmark 4: pile, set (a), f = 0, %ld insertions (the paper: 12000), %d magpile seeds\n",
           insertions, seeds);
    printf("%-34s | %-20s | %s\n", "quantity", "magpile mean +- sd", "lammps (one run)");
    for (int q = 0; q < NQ; q++) {
        double m = 0, v = 0;
        for (int s = 0; s < seeds; s++) m += mq[s][q] / seeds;
        for (int s = 0; s < seeds; s++) v += (mq[s][q] - m) * (mq[s][q] - m) / (seeds - 1);
        double sd = sqrt(v);
        printf("%-34s | %9.1f +- %-7.1f | %9.1f\n", NAMES[q], m, sd, lq[q]);
        /* One LAMMPS run against the scatter of magpile's seeds: the codes share the contact
         * law, walls, sticky bottom, insertion and removal rules; they differ in the slip
         * damping (constant vs proportional to the contact radius), LAMMPS's single damping
         * eta for all grain sizes, and the random streams. Those change which avalanches happen,
         * not their statistics: the LAMMPS value must lie within 3 sd (Student's t at 95 % for
         * 2 degrees of freedom is 4.3; 3 sd plus the sd of the mean covers it for 3 seeds) and
         * never beyond a floor of 3 grains for quantities that hardly scatter. */
        double tol = 3.0 * sd * sqrt(1.0 + 1.0 / seeds);
        if (tol < 3.0) tol = 3.0;
        CHECK(fabs(lq[q] - m) <= tol);
    }
    return check_done("peer_pile");
}
