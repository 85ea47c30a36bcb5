/* Benchmark 4, the avalanches: the paper's pile, set (a), f = 0, with LAMMPS's outflow events
 * (run_peers.py with PEERS_PILE_REMOVAL_EVERY=N: lammps/pile.py removes the grains that have
 * left every N steps and records each removal's step and count,
 * reference/pile_a_<case>_outflow.txt) read into magpile's own avalanche detector
 * (magpile_avalanches_from_events) beside the same detector on magpile's outflow events, for
 * several magpile seeds of the same pile.
 *
 *   usage: peer_avalanches <reference dir> [seeds (default 8)] [case (default lammps-gs-rm100)]
 *
 * Like with like:
 *   - magpile removes a grain at the end of the step it leaves; LAMMPS finds it at its next
 *     removal check, at steps 1 + j N (the first grain comes at the end of step 1, the fired
 *     insertions never wait). Each magpile event is moved to that check's step before the
 *     detection, so both codes' events lie on the same grid (N = 100: 0.5 ms, against the
 *     3000-step (15 ms) gap of the paper's avalanche definition).
 *   - the removal rule of the peers' scripts (beyond the cutoff right of the end or under the
 *     bottom, at any height: MAGPILE_REMOVAL_BEYOND_CUTOFF), as in peer_pile.c.
 *   - only avalanches that start after the first third of the run are counted: the pile first
 *     outflows after ~340-620 insertions (docs/peers.md) and magpile's set (a) pile at f = 0 is
 *     steady from insertion ~860 (runs/README.md); the grains in the system in the two halves
 *     of that window are printed for both codes, so a drift shows.
 *
 * Observables of one run, each over the avalanches of the window: their number, the mean size
 * (grains), the share of single-grain avalanches, the mean duration of those of two grains or
 * more (ms), and the average avalanche flow read as sum(s - 1)/sum(tau) over them (1/s,
 * magpile_avalanches_flow_ratio). The LAMMPS case "lammps-gs" shares magpile's contact law,
 * walls, sticky bottom, insertion and removal rules; it differs in the slip damping's
 * dependence on the contact radius (matched at a resting contact), its single damping eta for
 * all grain sizes and the random streams (docs/peers.md). So its run is compared two-sided
 * with the seed-to-seed scatter of magpile's runs: the mean of its k draws within
 * 3 sd sqrt(1/k + 1/seeds) of magpile's mean (sd: magpile's seeds; with k > 1, the pooled sd of
 * seeds and draws), the standard error of a difference of two means, as in peer_pile.c.
 *
 * Why 8 seeds: a run's avalanche statistics keep the character of its random base (the grains
 * frozen on the sticky bottom early on) for the whole run. In the paper-length magpile runs of
 * this pile (runs/paper-k10-v2/f0_seta_seed{1,2,3,4,13}, the same removal rule) the single-grain
 * share over steps 3-9 M was 0.343 0.356 0.339 0.312 0.441 and kept each seed's level over the
 * next 27 M steps (seed 13: 0.47-0.52, seed 4: 0.29-0.34): the seed-to-seed scatter is the
 * bases', not the counting noise of ~500 avalanches (binomial 0.021), and seeds 1-4 alone
 * understate it (0.015 against 0.049 with seed 13). The sd of 8 seeds is uncertain by ~27 %:
 * this catches gross disagreements only. */
#include "check.h"
#include "peer_ref.h"

#define MAXSEEDS 8
#define MAXDRAWS 8
#define MAXEVENTS 100000
#define MAXAVALANCHES 50000
#define NQ 5

static const char *NAMES[NQ] = {"avalanches in the window", "mean size (grains)",
                                "single-grain share", "mean duration, s >= 2 (ms)",
                                "flow sum(s-1)/sum(tau) (1/s)"};

static magpile_outflow_event events[MAXEVENTS];
static magpile_avalanche avalanches[MAXAVALANCHES];

/* The observables of the avalanches detected in `n` events that start at or after step
 * `from`; returns 0 if there was nothing to measure. */
static int observe(size_t n, uint64_t gap, double dt, uint64_t from, double q[NQ]) {
    size_t na = 0;
    OK(magpile_avalanches_from_events(events, n, gap, dt, avalanches, MAXAVALANCHES, &na));
    CHECK(na <= MAXAVALANCHES);
    size_t first = 0;
    while (first < na && avalanches[first].start_step < from) first++;
    const magpile_avalanche *w = avalanches + first;
    size_t nw = na - first;
    if (nw < 2) return 0;
    double grains = 0, single = 0, duration = 0, multi = 0;
    for (size_t i = 0; i < nw; i++) {
        grains += (double)w[i].size;
        if (w[i].size == 1) single += 1;
        else {
            duration += w[i].duration_s;
            multi += 1;
        }
    }
    q[0] = (double)nw;
    q[1] = grains / (double)nw;
    q[2] = single / (double)nw;
    q[3] = multi > 0 ? 1e3 * duration / multi : NAN;
    double flow = NAN;
    OK(magpile_avalanches_flow_ratio(w, nw, MAGPILE_FLOW_GAPS, &flow, NULL));
    q[4] = flow;
    return 1;
}

/* Mean grains in the system over insertions [a, b) of a series (one value per insertion). */
static double mean_over(const double *series, long a, long b) {
    double m = 0;
    for (long i = a; i < b; i++) m += series[i] / (double)(b - a);
    return m;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <reference dir> [seeds] [case]\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1];
    int seeds = argc > 2 ? atoi(argv[2]) : 8;
    if (seeds < 2 || seeds > MAXSEEDS) seeds = 8;
    const char *peer = argc > 3 ? argv[3] : "lammps-gs-rm100";

    magpile_analysis_options opts;
    OK(magpile_analysis_options_default(&opts, sizeof opts));
    const uint64_t gap = opts.gap_threshold_steps; /* the paper's 3000 steps */

    /* The peer's draws: series (insertions, grains in the system) and outflow events. */
    static peer_ref ref;
    static double peer_grains[MAXDRAWS][REF_MAX_ROWS];
    double pq[MAXDRAWS][NQ];
    int draws = 0;
    long insertions = 0, every = 0, interval = 0;
    double dt = NAN;
    for (int d = 0; d < MAXDRAWS; d++) {
        char series[160], outflow[160], draw[16] = "";
        if (d > 0) snprintf(draw, sizeof draw, "_draw%d", d + 1);
        snprintf(series, sizeof series, "pile_a_%s%s_series.txt", peer, draw);
        snprintf(outflow, sizeof outflow, "pile_a_%s%s_outflow.txt", peer, draw);
        ref_load(&ref, dir, series);
        if (!ref.found) continue;
        long ins = (long)ref_param(dir, series, "insertions");
        long rm = (long)ref_param(dir, series, "removal_every");
        long iv = (long)ref_param(dir, series, "interval");
        double step = ref_param(dir, series, "dt");
        int usable = ins > 0 && ref.rows == ins && !ref.truncated && iv > 0 && rm >= 1 &&
                     rm <= iv && step > 0;
        CHECK(usable);
        if (!usable) continue;
        if (insertions && (ins != insertions || rm != every || iv != interval)) {
            printf("%s: %ld insertions every %ld steps, not %ld, %ld: skipped\n", series, ins, rm,
                   insertions, every);
            continue;
        }
        insertions = ins, every = rm, interval = iv, dt = step;
        for (long i = 0; i < ins; i++) peer_grains[draws][i] = ref.v[i][1];
        const double peer_total = ref.v[ins - 1][3]; /* outflow total at the end */
        ref_load(&ref, dir, outflow);
        CHECK(ref.found && !ref.truncated);
        size_t n = 0;
        for (int i = 0; i < ref.rows; i++) {
            CHECK(ref.cols[i] == 2 && ref.v[i][1] >= 1);
            for (long k = 0; k < (long)ref.v[i][1] && n < MAXEVENTS; k++)
                events[n++] = (magpile_outflow_event){.id = 0, .step = (uint64_t)ref.v[i][0]};
        }
        CHECK(n < MAXEVENTS);
        /* The events must add up to the series' outflow total: none lost. */
        CHECK((double)n == peer_total);
        /* The window: from the end of the first third of the insertions. */
        if (!observe(n, gap, dt, (uint64_t)(1 + (insertions / 3) * interval), pq[draws])) {
            printf("%s: fewer than 2 avalanches after insertion %ld: skipped\n", outflow,
                   insertions / 3);
            continue;
        }
        draws++;
    }
    if (!draws) {
        printf("peers: no reference file pile_a_%s_series.txt with outflow events, compared "
               "nothing\n",
               peer);
        return check_done("peer_avalanches");
    }
    const uint64_t from = (uint64_t)(1 + (insertions / 3) * interval);

    double mq[MAXSEEDS][NQ];
    static double mag_grains[MAXSEEDS][REF_MAX_ROWS];
    for (int s = 0; s < seeds; s++) {
        magpile_config c;
        OK(magpile_config_paper(MAGPILE_SET_A, 0.0, &c, sizeof c));
        c.seed = 1 + (uint64_t)s;
        c.insertion_count = (uint64_t)insertions;
        c.removal = MAGPILE_REMOVAL_BEYOND_CUTOFF;
        CHECK(c.time_step == dt && c.insertion_interval == (uint64_t)interval);
        magpile_sim *sim;
        OK(magpile_sim_create(&c, &sim));
        size_t n = 0;
        OK(magpile_sim_step(sim, 1));
        for (long k = 0; k < insertions; k++) {
            OK(magpile_sim_step(sim, (uint64_t)interval));
            uint64_t count;
            OK(magpile_sim_get_particle_count(sim, &count));
            mag_grains[s][k] = (double)count;
            size_t taken = 0, remaining = 0;
            do {
                OK(magpile_sim_take_outflow(sim, events + n, MAXEVENTS - n, &taken, &remaining));
                n += taken;
            } while (remaining > 0 && n < MAXEVENTS);
            CHECK(remaining == 0);
        }
        uint64_t total;
        OK(magpile_sim_get_outflow_total(sim, &total));
        CHECK(total == n);
        magpile_sim_free(sim);
        /* Onto LAMMPS's removal grid: the first check at or after the step it left. */
        for (size_t i = 0; i < n; i++) {
            uint64_t r = (events[i].step - 1) % (uint64_t)every;
            if (r) events[i].step += (uint64_t)every - r;
        }
        CHECK(observe(n, gap, dt, from, mq[s]));
    }

    printf("benchmark 4, avalanches: pile, set (a), f = 0, %ld insertions (the paper: 12000), "
           "removal checked every %ld steps, avalanches starting after insertion %ld; %d magpile "
           "seeds, %d %s draw(s)\n",
           insertions, every, insertions / 3, seeds, draws, peer);
    long a = insertions / 3, mid = (insertions / 3 + insertions) / 2;
    printf("grains in the system, mean over insertions %ld-%ld and %ld-%ld:\n", a, mid, mid,
           insertions);
    for (int s = 0; s < seeds; s++)
        printf("  magpile seed %d: %.1f, %.1f\n", s + 1, mean_over(mag_grains[s], a, mid),
               mean_over(mag_grains[s], mid, insertions));
    for (int d = 0; d < draws; d++)
        printf("  %s draw %d: %.1f, %.1f\n", peer, d + 1, mean_over(peer_grains[d], a, mid),
               mean_over(peer_grains[d], mid, insertions));

    printf("%-30s | %-22s | %s\n", "quantity", "magpile mean +- sd", peer);
    for (int q = 0; q < NQ; q++) {
        double m = 0, v = 0, pm = 0, pv = 0;
        for (int s = 0; s < seeds; s++) m += mq[s][q] / seeds;
        for (int s = 0; s < seeds; s++) v += (mq[s][q] - m) * (mq[s][q] - m) / (seeds - 1);
        for (int d = 0; d < draws; d++) pm += pq[d][q] / draws;
        for (int d = 0; d < draws && draws > 1; d++)
            pv += (pq[d][q] - pm) * (pq[d][q] - pm) / (draws - 1);
        double pooled = sqrt(((seeds - 1) * v + (draws - 1) * pv) / (seeds + draws - 2));
        double tol = 3.0 * pooled * sqrt(1.0 / draws + 1.0 / seeds);
        printf("%-30s | %10.4g +- %-8.3g | %10.4g\n", NAMES[q], m, sqrt(v), pm);
        printf("%-30s   magpile seeds:", "");
        for (int s = 0; s < seeds; s++) printf(" %.4g", mq[s][q]);
        printf("; %s draws:", peer);
        for (int d = 0; d < draws; d++) printf(" %.4g", pq[d][q]);
        printf("; difference %+.3g, tolerance %.3g\n", pm - m, tol);
        CHECK(isfinite(pm) && isfinite(m));
        CHECK(fabs(pm - m) <= tol);
    }
    return check_done("peer_avalanches");
}
