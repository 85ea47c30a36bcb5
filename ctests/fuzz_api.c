/* A seeded fuzzer of the C API: random call sequences with hostile values (NaN, infinities,
 * zero, negative, huge and tiny numbers, wrong modes, NULL pointers, short buffers), each
 * sequence in a forked child (two at a time) so that a crash is one finding, not the end of
 * the run. Built
 * with -fsanitize=address,undefined by tests/ctests.rs.
 *
 *   fuzz_api FIRST_SEED COUNT
 *
 * A sequence fails on: any signal (crash, abort, sanitizer abort), a sanitizer report, a
 * MAGPILE_PANIC status (no input may make the library panic), an unknown status code, an OK
 * status with a non-finite output, a write past the capacity the call was given (buffers are
 * heap blocks of exactly that capacity, so ASan sees it), a hang (alarm). Exit status 0 if no
 * sequence failed; the counts are printed either way. */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
#include <math.h>
#include <signal.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include "magpile.h"

/* ---- counters shared with the children (one child at a time) ---- */
struct counts {
    unsigned long long calls;
    unsigned long long by_status[12]; /* 0..10, 11: unknown */
    unsigned long long steps;
    unsigned long long sims;
};
static struct counts *shared;

/* ---- the generator (splitmix64) ---- */
static uint64_t rng_state;
static uint64_t next_u64(void) {
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static unsigned pick(unsigned n) { return (unsigned)(next_u64() % n); }
static double uniform01(void) { return (next_u64() >> 11) * (1.0 / 9007199254740992.0); }
static int chance(unsigned percent) { return pick(100) < percent; }

static double hostile_double(void) {
    static const double special[] = {
        0.0,     -0.0,    1.0,     -1.0,     0.5,      2.0,   1e-300, 5e-324, -1e-300,
        1e300,   -1e300,  DBL_MAX, -DBL_MAX, 1e9,      1e12,  1e17,   1e-6,   1e-12,
        3.43e-6, 0.8e-3,  5e-6,    1e4,      1e-3,     100.0, 0.3,    -0.5,   0.99999,
    };
    switch (pick(6)) {
    case 0: return NAN;
    case 1: return pick(2) ? INFINITY : -INFINITY;
    case 2: return (pick(2) ? 1 : -1) * pow(10.0, (double)pick(601) - 300.0);
    default: return special[pick(sizeof special / sizeof special[0])];
    }
}
/* A value near `v` most of the time (so that sequences get past validation), hostile else. */
static double near(double v) {
    if (chance(15)) return hostile_double();
    if (chance(30)) return v * (0.5 + 1.5 * uniform01());
    return v;
}
static uint64_t hostile_u64(void) {
    static const uint64_t special[] = {0, 1, 2, 3, 7, 100, 3000, UINT64_MAX, UINT64_MAX - 1,
                                       1ull << 63, 1ull << 32, 0xFFFFFFFFull};
    return pick(3) ? special[pick(sizeof special / sizeof special[0])] : next_u64();
}
static int32_t hostile_i32(void) {
    static const int32_t special[] = {0, 1, 2, 3, -1, 4, 7, INT32_MIN, INT32_MAX};
    return pick(4) ? special[pick(sizeof special / sizeof special[0])] : (int32_t)next_u64();
}

/* ---- checking ---- */
static unsigned long long seq_seed;
#define FAIL(code, ...)                                                                     \
    do {                                                                                    \
        fprintf(stderr, "fuzz_api: sequence %llu: ", seq_seed);                            \
        fprintf(stderr, __VA_ARGS__);                                                       \
        fprintf(stderr, "\n");                                                              \
        fflush(stderr);                                                                     \
        _exit(code);                                                                        \
    } while (0)
enum { EXIT_PANIC = 10, EXIT_NONFINITE = 11, EXIT_UNKNOWN_STATUS = 12, EXIT_CHECK = 13 };

static int trace = 0; /* MAGPILE_FUZZ_TRACE set: every call and config mutation on stderr */
static magpile_status seen(magpile_status s, const char *what) {
    if (trace) fprintf(stderr, "  %s -> %d\n", what, (int)s);
    /* Two children run at once: the shared counters are updated atomically. */
    __atomic_add_fetch(&shared->calls, 1, __ATOMIC_RELAXED);
    if (s >= 0 && s <= 10)
        __atomic_add_fetch(&shared->by_status[s], 1, __ATOMIC_RELAXED);
    else {
        __atomic_add_fetch(&shared->by_status[11], 1, __ATOMIC_RELAXED);
        FAIL(EXIT_UNKNOWN_STATUS, "%s returned unknown status %d", what, (int)s);
    }
    if (s == MAGPILE_PANIC) {
        char msg[512];
        magpile_last_error(msg, sizeof msg);
        FAIL(EXIT_PANIC, "%s returned MAGPILE_PANIC: %s", what, msg);
    }
    return s;
}
#define CALL(call) seen((call), #call)

static int sim_failed;
static void check_finite(magpile_status s, double v, const char *what) {
    if (s == MAGPILE_OK && !sim_failed && !isfinite(v)) FAIL(EXIT_NONFINITE, "%s: OK with %g", what, v);
}
static void check_finite_n(magpile_status s, const double *v, size_t n, const char *what) {
    if (s != MAGPILE_OK || sim_failed) return;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) FAIL(EXIT_NONFINITE, "%s: OK with element %zu = %g", what, i, v[i]);
}

/* A buffer of exactly `cap` elements of `size` bytes (a 1-byte block for 0: any write is
 * past it), or NULL. */
static void *buffer(size_t cap, size_t size, int allow_null) {
    if (allow_null && chance(10)) return NULL;
    return malloc(cap ? cap * size : 1);
}
/* A capacity around `needed`: 0, too small, exact, larger. */
static size_t capacity_for(size_t needed) {
    switch (pick(5)) {
    case 0: return 0;
    case 1: return needed ? needed - 1 : 0;
    case 2: return needed + pick(3);
    default: return needed;
    }
}

/* A struct size that does not claim more memory than `actual`: invalid values (0, 4, 12,
 * huge, not a multiple of 8) or a multiple of 8 up to `actual`. */
static uint64_t honest_size(size_t actual) {
    static const uint64_t invalid[] = {0, 4, 12, 7, UINT64_MAX, 1ull << 20, 1ull << 40};
    if (pick(2)) return invalid[pick(sizeof invalid / sizeof invalid[0])];
    return 8 * (1 + pick((unsigned)(actual / 8)));
}

/* ---- the config ---- */
#define DBL_FIELD(f) offsetof(magpile_config, f)
static const size_t double_fields[] = {
    DBL_FIELD(time_step), DBL_FIELD(gravity), DBL_FIELD(density), DBL_FIELD(diameter_min),
    DBL_FIELD(diameter_max), DBL_FIELD(youngs_modulus), DBL_FIELD(poisson_ratio),
    DBL_FIELD(wall_youngs_modulus), DBL_FIELD(wall_poisson_ratio), DBL_FIELD(damping_constant),
    DBL_FIELD(restitution), DBL_FIELD(restitution_speed), DBL_FIELD(friction_particle),
    DBL_FIELD(friction_wall), DBL_FIELD(tangential_viscosity), DBL_FIELD(force_ratio),
    DBL_FIELD(force_ratio_gravity), DBL_FIELD(magnetic_cutoff_diameters),
    DBL_FIELD(bottom_length_diameters), DBL_FIELD(impact_speed),
    DBL_FIELD(fired_clearance_diameters), DBL_FIELD(insertion_wall_gap_diameters),
    DBL_FIELD(insertion_rest_speed), DBL_FIELD(side_wall_fraction), DBL_FIELD(max_speed),
    DBL_FIELD(dipole_displacement_bound)};
static const size_t u64_fields[] = {DBL_FIELD(seed), DBL_FIELD(insertion_count),
                                    DBL_FIELD(insertion_interval),
                                    DBL_FIELD(magnetic_refresh_interval)};
static const size_t i32_fields[] = {
    DBL_FIELD(diameter_draws), DBL_FIELD(calibrate_damping), DBL_FIELD(left_wall),
    DBL_FIELD(bottom_mode), DBL_FIELD(removal), DBL_FIELD(insertion_mode),
    DBL_FIELD(dipole_update), DBL_FIELD(reserved0)};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static void make_config(magpile_config *c) {
    switch (pick(3)) {
    case 0: CALL(magpile_config_default(c, sizeof *c)); break;
    case 1: CALL(magpile_config_empty(c, sizeof *c)); break;
    default: {
        magpile_status s = CALL(magpile_config_paper(pick(4) ? (int32_t)pick(3) : hostile_i32(),
                                                     pick(3) ? 6.0 * uniform01() : hostile_double(),
                                                     c, sizeof *c));
        if (s != MAGPILE_OK) CALL(magpile_config_default(c, sizeof *c));
    }
    }
    /* Keep the runs short: a few grains, frequent insertions. */
    c->insertion_count = pick(30);
    c->insertion_interval = 50 + pick(3000);
    unsigned mutations = pick(4);
    for (unsigned m = 0; m < mutations; m++) {
        unsigned char *base = (unsigned char *)c;
        switch (pick(8)) {
        case 0: {
            size_t off = u64_fields[pick(COUNT(u64_fields))];
            uint64_t v = hostile_u64();
            if (off == DBL_FIELD(insertion_count) && v > 40) v = 40; /* runs stay short */
            memcpy(base + off, &v, sizeof v);
            if (trace) fprintf(stderr, "  config u64 at offset %zu = %llu\n", off, (unsigned long long)v);
            break;
        }
        case 1: {
            int32_t v = hostile_i32();
            size_t off = i32_fields[pick(COUNT(i32_fields))];
            memcpy(base + off, &v, sizeof v);
            if (trace) fprintf(stderr, "  config i32 at offset %zu = %d\n", off, (int)v);
            break;
        }
        case 2:
            /* Sizes that do not lie about the struct: invalid ones, or at most its size (a
             * larger valid-looking size would make the library read past our struct, which
             * is the caller's bug). */
            if (chance(20)) c->struct_size = honest_size(sizeof *c);
            break;
        default: {
            size_t off = double_fields[pick(COUNT(double_fields))];
            double v;
            memcpy(&v, base + off, sizeof v);
            v = near(v);
            if (chance(40)) v = hostile_double();
            memcpy(base + off, &v, sizeof v);
            if (trace) fprintf(stderr, "  config double at offset %zu = %g\n", off, v);
        }
        }
    }
}

/* ---- the sequence ---- */
static magpile_avalanche random_avalanche(void) {
    magpile_avalanche a;
    a.start_step = pick(10) ? pick(100000) : hostile_u64();
    a.size = pick(10) ? 1 + pick(50) : hostile_u64();
    a.duration_steps = pick(10) ? pick(5000) : hostile_u64();
    a.end_step = pick(10) ? a.start_step + a.duration_steps : hostile_u64();
    a.duration_s = pick(10) ? a.duration_steps * 5e-6 : hostile_double();
    return a;
}

static void statistics_calls(void) {
    size_t n = pick(40);
    magpile_avalanche *av = malloc((n ? n : 1) * sizeof *av);
    for (size_t i = 0; i < n; i++) av[i] = random_avalanche();
    double bpd = pick(3) ? 1.0 + 9.0 * uniform01() : hostile_double();
    size_t needed = 0;
    size_t cap = pick(4) ? 64 : pick(3);
    magpile_histogram_bin *bins = buffer(cap, sizeof *bins, 1);
    magpile_status s;
    if (pick(2))
        s = CALL(magpile_avalanches_size_distribution(pick(20) ? av : NULL, n, bpd, bins, bins ? cap : 0,
                                           &needed));
    else
        s = CALL(magpile_avalanches_duration_distribution(pick(20) ? av : NULL, n, bpd, bins,
                                               bins ? cap : 0, &needed));
    if (s == MAGPILE_OK && bins) {
        for (size_t i = 0; i < needed; i++) {
            double v[5] = {bins[i].lower, bins[i].upper, bins[i].centre, bins[i].density,
                           bins[i].density_error};
            check_finite_n(s, v, 5, "histogram bin");
        }
        magpile_histogram_bin *out = malloc((needed ? needed : 1) * sizeof *out);
        double f = pick(3) ? 1.0 + 10.0 * uniform01() : hostile_double();
        double beta = pick(3) ? uniform01() * 2.0 : hostile_double();
        s = CALL(magpile_histogram_rescale(bins, needed, f, beta, out));
        for (size_t i = 0; s == MAGPILE_OK && i < needed; i++) {
            double v[5] = {out[i].lower, out[i].upper, out[i].centre, out[i].density,
                           out[i].density_error};
            check_finite_n(s, v, 5, "rescaled bin");
        }
        free(out);
    }
    free(bins);
    magpile_stretched_exponential fit;
    s = CALL(magpile_avalanches_fit_stretched_exponential(av, n, pick(5) ? (int32_t)pick(2) : hostile_i32(),
                                               bpd, &fit));
    double fv[7] = {fit.p0, fit.p0_error, fit.x0, fit.x0_error, fit.gamma, fit.gamma_error,
                    fit.chi2};
    check_finite_n(s, fv, 7, "stretched-exponential fit");
    double flow = 0, err = 0;
    s = CALL(magpile_avalanches_average_flow(av, n, pick(4) ? 2 : hostile_u64(), &flow, &err));
    check_finite(s, flow, "average flow");
    check_finite(s, err, "average flow error");
    s = CALL(magpile_avalanches_flow_ratio(av, n, pick(5) ? (int32_t)pick(2) : hostile_i32(), &flow,
                                          pick(2) ? &err : NULL));
    check_finite(s, flow, "flow ratio");
    cap = capacity_for(n);
    magpile_size_duration *sd = buffer(cap, sizeof *sd, 1);
    s = CALL(magpile_avalanches_mean_duration_per_size(av, n, sd, sd ? cap : 0, &needed));
    for (size_t i = 0; s == MAGPILE_OK && sd && i < needed; i++) {
        double v[2] = {sd[i].mean_duration_s, sd[i].std_error_s};
        check_finite_n(s, v, 2, "mean duration per size");
    }
    free(sd);
    /* Events to avalanches. */
    size_t ne = pick(30);
    magpile_outflow_event *ev = malloc((ne ? ne : 1) * sizeof *ev);
    uint64_t step = 0;
    for (size_t i = 0; i < ne; i++) {
        step += pick(10) ? pick(5000) : hostile_u64();
        ev[i].id = i;
        ev[i].step = step;
    }
    cap = capacity_for(ne);
    magpile_avalanche *out = buffer(cap, sizeof *out, 1);
    s = CALL(magpile_avalanches_from_events(ev, ne, pick(5) ? 3000 : hostile_u64(),
                                            pick(5) ? 5e-6 : hostile_double(), out,
                                            out ? cap : 0, &needed));
    for (size_t i = 0; s == MAGPILE_OK && out && i < needed; i++)
        check_finite(s, out[i].duration_s, "avalanche duration");
    free(out);
    free(ev);
    free(av);
}

static void function_calls(void) {
    double out = 0;
    magpile_status s;
    s = CALL(magpile_contact_restitution(near(1e4), near(1e-6), near(3.43e-6), near(0.5), &out));
    check_finite(s, out, "magpile_contact_restitution");
    s = CALL(magpile_contact_damping_for_restitution(near(0.86), near(0.5), near(0.8e-3), near(7500),
                                             near(1.5e7), near(0.3), pick(20) ? &out : NULL));
    check_finite(s, out, "magpile_contact_damping_for_restitution");
    magpile_config c;
    make_config(&c);
    s = CALL(magpile_contact_stiffness(&c, pick(5) ? (int32_t)pick(2) : hostile_i32(),
                                       near(0.8e-3), near(0.8e-3), &out));
    check_finite(s, out, "magpile_contact_stiffness");
    /* The surface analysis of a random snapshot. */
    size_t n = pick(60);
    double *xyr = malloc((n ? 3 * n : 1) * sizeof *xyr);
    int32_t *fr = malloc((n ? n : 1) * sizeof *fr);
    for (size_t i = 0; i < n; i++) {
        xyr[3 * i] = near(0.8e-3 * (0.5 + pick(20)));
        xyr[3 * i + 1] = near(0.8e-3 * (0.5 + pick(10)));
        xyr[3 * i + 2] = near(0.4e-3);
        fr[i] = pick(20) ? (int32_t)(pick(5) == 0) : hostile_i32();
    }
    size_t cap_b = capacity_for(n), cap_s = capacity_for(n / 2), nb = 0, ns = 0;
    uint64_t *b = buffer(cap_b, sizeof *b, 1), *sf = buffer(cap_s, sizeof *sf, 1);
    double angle = 0, rough = 0;
    s = CALL(magpile_surface_analyze(xyr, n, pick(2) ? fr : NULL, near(0.041), near(0.64e-6),
                                     pick(5) ? (int32_t)pick(2) : hostile_i32(),
                                     pick(5) ? (int32_t)pick(2) : hostile_i32(), b, b ? cap_b : 0,
                                     &nb, sf, sf ? cap_s : 0, &ns, &angle, &rough));
    check_finite(s, angle, "surface angle");
    check_finite(s, rough, "surface roughness");
    free(b);
    free(sf);
    free(xyr);
    free(fr);
}

/* Set once a step reported MAGPILE_UNSTABLE: the state queries then report the state at the
 * failure, which may hold non-finite values (documented), so their outputs are not checked. */
static void query_calls(const magpile_sim *sim) {
    size_t needed = 0;
    uint64_t n = 0;
    magpile_status s = CALL(magpile_sim_get_particle_count(sim, &n));
    if (s != MAGPILE_OK) return;
    double t = 0;
    check_finite(CALL(magpile_sim_get_time(sim, &t)), t, "time");
    check_finite(CALL(magpile_sim_get_damping_constant(sim, &t)), t, "damping constant");
    check_finite(CALL(magpile_sim_get_mean_diameter(sim, &t)), t, "mean diameter");
    check_finite(CALL(magpile_sim_get_bottom_length(sim, &t)), t, "bottom length");
    magpile_energies e;
    s = CALL(magpile_sim_get_energies(sim, &e));
    double ev[4] = {e.kinetic, e.gravitational, e.elastic, e.magnetic};
    check_finite_n(s, ev, 4, "energies");
    magpile_insertion_stats st;
    CALL(magpile_sim_get_insertion_stats(sim, &st));
    magpile_config back;
    CALL(magpile_sim_get_config(sim, &back, pick(10) ? sizeof back : (size_t)honest_size(sizeof back)));
    /* The per-grain arrays, with capacities around the needed length. */
    for (int which = 0; which < 6; which++) {
        size_t per = (which == 0 || which == 1 || which == 4) ? 2 : 1;
        size_t cap = capacity_for(per * n);
        double *buf = buffer(cap, sizeof *buf, 1);
        size_t c = buf ? cap : (pick(5) ? 0 : cap);
        switch (which) {
        case 0: s = CALL(magpile_sim_get_positions(sim, buf, c, &needed)); break;
        case 1: s = CALL(magpile_sim_get_velocities(sim, buf, c, &needed)); break;
        case 2: s = CALL(magpile_sim_get_angular_velocities(sim, buf, c, &needed)); break;
        case 3: s = CALL(magpile_sim_get_diameters(sim, buf, c, &needed)); break;
        case 4: s = CALL(magpile_sim_get_forces(sim, buf, c, &needed)); break;
        default: s = CALL(magpile_sim_get_torques(sim, buf, c, &needed)); break;
        }
        if (buf) check_finite_n(s, buf, needed, "per-grain array");
        free(buf);
    }
    size_t cap = capacity_for(n);
    uint64_t *ids = buffer(cap, sizeof *ids, 1);
    s = CALL(magpile_sim_get_ids(sim, ids, ids ? cap : 0, &needed));
    if (s == MAGPILE_OK && ids && needed > 0) {
        double p[2], v[2], f[2], om, d, tq;
        s = CALL(magpile_sim_get_particle(sim, ids[pick((unsigned)needed)], p, v, &om, &d, f, &tq));
        double all[9] = {p[0], p[1], v[0], v[1], om, d, f[0], f[1], tq};
        check_finite_n(s, all, 9, "magpile_sim_get_particle");
    }
    CALL(magpile_sim_get_particle(sim, hostile_u64(), NULL, NULL, NULL, NULL, NULL, NULL));
    free(ids);
    int32_t *fz = buffer(cap, sizeof *fz, 1);
    CALL(magpile_sim_get_frozen(sim, fz, fz ? cap : 0, &needed));
    free(fz);
    CALL(magpile_sim_get_contacts(sim, NULL, 0, &needed));
    size_t cc = capacity_for(needed);
    magpile_contact *con = buffer(cc, sizeof *con, 1);
    s = CALL(magpile_sim_get_contacts(sim, con, con ? cc : 0, &needed));
    for (size_t i = 0; s == MAGPILE_OK && con && i < needed; i++) {
        double v[2] = {con[i].normal_force, con[i].tangential_force};
        check_finite_n(s, v, 2, "contact");
    }
    free(con);
}

static void run_sequence(void) {
    magpile_config c;
    make_config(&c);
    magpile_sim *sim = NULL;
    magpile_status s = CALL(magpile_sim_create(pick(30) ? &c : NULL, pick(30) ? &sim : NULL));
    if (s != MAGPILE_OK) {
        if (sim != NULL) FAIL(EXIT_CHECK, "magpile_sim_create failed but wrote a handle");
        char tiny[8];
        size_t len = magpile_last_error(tiny, pick(9));
        (void)len;
        /* Without a simulation: the free functions. */
        statistics_calls();
        function_calls();
        return;
    }
    __atomic_add_fetch(&shared->sims, 1, __ATOMIC_RELAXED);
    double d = 0.8e-3;
    CALL(magpile_sim_get_mean_diameter(sim, &d));
    uint64_t done = 0;
    unsigned ops = 5 + pick(25);
    for (unsigned op = 0; op < ops; op++) {
        switch (pick(10)) {
        case 0:
        case 1: {
            double x = near(d * (0.5 + pick(30))), y = near(d * (0.5 + pick(15)));
            double vx = near(0.0), vy = near(-0.1), om = near(0.0), dd = near(d);
            if (trace) fprintf(stderr, "  add (%g, %g) v (%g, %g) omega %g d %g\n", x, y, vx, vy, om, dd);
            CALL(magpile_sim_add_particle(sim, x, y, vx, vy, om, dd, pick(2) ? &done : NULL));
            break;
        }
        case 2:
        case 3:
        case 4: {
            uint64_t before = 0, after = 0;
            CALL(magpile_sim_get_step_count(sim, &before));
            /* A huge count only where it overflows the step counter (must be refused): any
             * other huge count is a legitimately long run. */
            uint64_t k = pick(400);
            if (before > 0 && chance(5)) k = UINT64_MAX - pick((unsigned)(before < 1000 ? before : 1000));
            if (CALL(magpile_sim_step(sim, k)) == MAGPILE_UNSTABLE) sim_failed = 1;
            CALL(magpile_sim_get_step_count(sim, &after));
            __atomic_add_fetch(&shared->steps, after - before, __ATOMIC_RELAXED);
            done += after - before;
            break;
        }
        case 5: CALL(magpile_sim_set_force_ratio(sim, pick(3) ? 6.0 * uniform01() : hostile_double())); break;
        case 6: {
            magpile_analysis_options ao;
            CALL(magpile_analysis_options_default(&ao, pick(10) ? sizeof ao
                                                                : (size_t)honest_size(sizeof ao)));
            if (chance(40)) ao.sample_interval = hostile_u64() % 100000;
            if (chance(20)) ao.gap_threshold_steps = hostile_u64();
            if (chance(20)) ao.alpha = hostile_double();
            if (chance(20)) ao.use_paper_alpha = hostile_i32();
            if (chance(20)) ao.mode = hostile_i32();
            if (chance(5)) ao.struct_size = honest_size(sizeof ao);
            CALL(magpile_sim_enable_analysis(sim, &ao));
            break;
        }
        case 7: {
            magpile_analysis_summary sum;
            CALL(magpile_sim_get_analysis(sim, &sum));
            size_t needed = 0;
            double angle = 0, rough = 0;
            magpile_status st = CALL(magpile_sim_get_surface(sim, NULL, 0, &needed, &angle, &rough));
            check_finite(st, angle, "sim surface angle");
            CALL(magpile_sim_get_avalanches(sim, NULL, 0, &needed));
            size_t cap = capacity_for(needed);
            magpile_avalanche *av = buffer(cap, sizeof *av, 1);
            CALL(magpile_sim_get_avalanches(sim, av, av ? cap : 0, &needed));
            free(av);
            break;
        }
        case 8: {
            size_t cap = pick(4), taken = 0, remaining = 0;
            magpile_outflow_event *ev = buffer(cap, sizeof *ev, 1);
            CALL(magpile_sim_take_outflow(sim, ev, ev ? cap : 0, pick(10) ? &taken : NULL,
                                          pick(2) ? &remaining : NULL));
            free(ev);
            break;
        }
        default: query_calls(sim); break;
        }
    }
    magpile_sim_free(sim);
    sim_failed = 0;
    if (chance(30)) statistics_calls();
    if (chance(20)) function_calls();
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: fuzz_api FIRST_SEED COUNT\n");
        return 2;
    }
    unsigned long long first = strtoull(argv[1], NULL, 10), count = strtoull(argv[2], NULL, 10);
    shared = mmap(NULL, sizeof *shared, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (shared == MAP_FAILED) return 2;
    memset(shared, 0, sizeof *shared);
    trace = getenv("MAGPILE_FUZZ_TRACE") != NULL;
    unsigned long long failed = 0, signalled = 0, panics = 0, nonfinite = 0, sanitizer = 0,
                       other = 0;
    /* JOBS children at a time (the machine's 2 cores), each one sequence. */
    enum { JOBS = 2 };
    pid_t pids[JOBS] = {0};
    unsigned long long seeds[JOBS] = {0};
    unsigned long long launched = 0;
    int running = 0;
    while (launched < count || running > 0) {
        if (running < JOBS && launched < count) {
            seq_seed = first + launched++;
            fflush(stdout);
            fflush(stderr);
            pid_t pid = fork();
            if (pid < 0) {
                perror("fork");
                return 2;
            }
            if (pid == 0) {
                alarm(60); /* a hang is a finding too */
                rng_state = seq_seed * 0x2545F4914F6CDD1Dull + 1;
                run_sequence();
                _exit(0);
            }
            for (int j = 0; j < JOBS; j++)
                if (pids[j] == 0) {
                    pids[j] = pid;
                    seeds[j] = seq_seed;
                    break;
                }
            running++;
            continue;
        }
        int status = 0;
        pid_t done = wait(&status);
        if (done < 0) {
            perror("wait");
            return 2;
        }
        unsigned long long seed = 0;
        for (int j = 0; j < JOBS; j++)
            if (pids[j] == done) {
                pids[j] = 0;
                seed = seeds[j];
            }
        running--;
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0) continue;
        failed++;
        if (WIFSIGNALED(status)) {
            signalled++;
            fprintf(stderr, "fuzz_api: sequence %llu: killed by signal %d\n", seed,
                    WTERMSIG(status));
        } else {
            int code = WEXITSTATUS(status);
            if (code == EXIT_PANIC)
                panics++;
            else if (code == EXIT_NONFINITE)
                nonfinite++;
            else if (code == 86 || code == 87)
                sanitizer++;
            else
                other++;
            if (code == 86 || code == 87)
                fprintf(stderr, "fuzz_api: sequence %llu: sanitizer report (exit %d)\n", seed,
                        code);
        }
    }
    printf("fuzz_api: %llu sequences from seed %llu, %llu calls, %llu simulations, %llu steps\n",
           count, first, shared->calls, shared->sims, shared->steps);
    printf("fuzz_api: statuses:");
    for (int s = 0; s < 12; s++) printf(" %d:%llu", s, shared->by_status[s]);
    printf("\n");
    printf("fuzz_api: %llu failed (signal %llu, sanitizer %llu, panic %llu, non-finite %llu, "
           "other %llu)\n",
           failed, signalled, sanitizer, panics, nonfinite, other);
    return failed ? 1 : 0;
}
