/* Issue #31, "The C API, hardened": each defect found by a hostile caller, one section each.
 * Every call here must return a status (never abort, never OK with a non-finite output).
 *   2. huge bins_per_decade: an allocation abort;
 *   3. a failure hidden as success (step count overflow, step 0 of a failed simulation);
 *   4. OK with NaN or inf outputs, poisson_ratio = -1 accepted;
 *   5. damping_constant silently ignored while calibrate_damping is 1;
 *   7. a grain far away (y = 1e20) makes the magnetic search quadratic: refused. */
#include <stdint.h>
#include <string.h>

#include "check.h"

static void last_error_contains(const char *needle) {
    char msg[512];
    magpile_last_error(msg, sizeof msg);
    if (!strstr(msg, needle)) {
        fprintf(stderr, "  last error \"%s\" does not mention \"%s\"\n", msg, needle);
        CHECK(0);
    }
}

static magpile_avalanche avalanche(uint64_t start, uint64_t size, uint64_t duration) {
    magpile_avalanche a;
    a.start_step = start;
    a.end_step = start + duration;
    a.size = size;
    a.duration_steps = duration;
    a.duration_s = duration * 5e-6;
    return a;
}

/* An unstable simulation: dt far too large for a 2 m/s collision. */
static magpile_sim *unstable_sim(int with_analysis) {
    magpile_config c;
    magpile_sim *sim = NULL;
    OK(magpile_config_empty(&c, sizeof c));
    c.time_step = 1e-4;
    OK(magpile_sim_create(&c, &sim));
    if (with_analysis) {
        magpile_analysis_options ao;
        OK(magpile_analysis_options_default(&ao, sizeof ao));
        OK(magpile_sim_enable_analysis(sim, &ao));
    }
    OK(magpile_sim_add_particle(sim, 0.0, 0.0, 2.0, 0.0, 0.0, 0.8e-3, NULL));
    OK(magpile_sim_add_particle(sim, 0.81e-3, 0.0, -2.0, 0.0, 0.0, 0.8e-3, NULL));
    FAILS_WITH(MAGPILE_UNSTABLE, magpile_sim_step(sim, 100));
    return sim;
}

/* argv[1], if given, runs only that section (2, 3, 4, 5 or 7). */
int main(int argc, char **argv) {
    int only = argc > 1 ? atoi(argv[1]) : 0;
#define SECTION(k) if (only == 0 || only == (k))
    magpile_avalanche av[40];
    for (int i = 0; i < 40; i++) av[i] = avalanche(10000u * i, 1 + (i * 7) % 13, 300 * (i % 9));
    magpile_histogram_bin bins[64];
    size_t needed = 0;
    magpile_stretched_exponential fit;

    /* --- 2. bins_per_decade from 1e9 to 1e17 aborted the host (allocation failure) --- */
    const double huge[] = {1e9, 1e12, 1e17, 1e300};
    SECTION(2) for (size_t k = 0; k < sizeof huge / sizeof huge[0]; k++) {
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_avalanches_size_distribution(av, 3, huge[k], bins, 64, &needed));
        last_error_contains("bins_per_decade");
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_avalanches_duration_distribution(av, 40, huge[k], bins, 64, &needed));
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_avalanches_fit_stretched_exponential(av, 40, 0, huge[k], &fit));
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_avalanches_fit_stretched_exponential(av, 40, 1, huge[k], &fit));
    }
    /* ... and the ordinary range still works. */
    SECTION(2) OK(magpile_avalanches_size_distribution(av, 40, 5.0, bins, 64, &needed));

    /* --- 3. failures hidden as success --- */
    SECTION(3) {
        /* With the analysis on, a step count that overflows the step counter wrapped the end
         * step and returned OK having done nothing. */
        magpile_config c;
        magpile_sim *sim = NULL;
        OK(magpile_config_empty(&c, sizeof c));
        OK(magpile_sim_create(&c, &sim));
        magpile_analysis_options ao;
        OK(magpile_analysis_options_default(&ao, sizeof ao));
        OK(magpile_sim_enable_analysis(sim, &ao));
        OK(magpile_sim_add_particle(sim, 0.0, 0.0, 0.0, 0.0, 0.0, 0.8e-3, NULL));
        OK(magpile_sim_step(sim, 10));
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_step(sim, UINT64_MAX));
        last_error_contains("steps");
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_step(sim, UINT64_MAX - 5));
        uint64_t count = 0;
        OK(magpile_sim_get_step_count(sim, &count));
        CHECK(count == 10);
        OK(magpile_sim_step(sim, 0)); /* a healthy simulation: 0 steps is fine */
        magpile_sim_free(sim);
    }
    SECTION(3) for (int with_analysis = 0; with_analysis < 2; with_analysis++) {
        /* An unstable simulation refuses every step request, also 0 and UINT64_MAX steps. */
        magpile_sim *sim = unstable_sim(with_analysis);
        FAILS_WITH(MAGPILE_UNSTABLE, magpile_sim_step(sim, 0));
        FAILS_WITH(MAGPILE_UNSTABLE, magpile_sim_step(sim, 1));
        FAILS_WITH(MAGPILE_UNSTABLE, magpile_sim_step(sim, UINT64_MAX));
        magpile_sim_free(sim);
    }

    /* --- 4. OK with NaN or inf --- */
    double e = 0.0;
    SECTION(4) {
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_contact_restitution(1e4, 1e-6, 3.43e-6, 1e300, &e));
    CHECK(e == 0.0);
    const double speeds[] = {1e30, 1e100, 1e200};
    for (size_t k = 0; k < sizeof speeds / sizeof speeds[0]; k++) {
        magpile_status s = magpile_contact_restitution(1e4, 1e-6, 3.43e-6, speeds[k], &e);
        CHECK(s == MAGPILE_INVALID_ARGUMENT || (s == MAGPILE_OK && isfinite(e)));
    }
    OK(magpile_contact_restitution(1e4, 1e-6, 3.43e-6, 0.5, &e));
    CHECK(isfinite(e) && e > 0.0 && e <= 1.0);

    OK(magpile_avalanches_size_distribution(av, 40, 5.0, bins, 64, &needed));
    magpile_histogram_bin scaled[64];
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_histogram_rescale(bins, needed, 6.0, 1e6, scaled));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_histogram_rescale(bins, needed, 6.0, -1e6, scaled));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_histogram_rescale(bins, needed, 1e-300, 2.0, scaled));
    OK(magpile_histogram_rescale(bins, needed, 6.0, 1.0, scaled));
    for (size_t i = 0; i < needed; i++)
        CHECK(isfinite(scaled[i].lower) && isfinite(scaled[i].upper) &&
              isfinite(scaled[i].centre) && isfinite(scaled[i].density));

    /* A tiny bins_per_decade gave an infinite bin edge. */
    const double tiny[] = {1e-6, 1e-3, 1e-300};
    for (size_t k = 0; k < sizeof tiny / sizeof tiny[0]; k++) {
        magpile_status s = magpile_avalanches_size_distribution(av, 40, tiny[k], bins, 64, &needed);
        CHECK(s == MAGPILE_INVALID_ARGUMENT);
        s = magpile_avalanches_duration_distribution(av, 40, tiny[k], bins, 64, &needed);
        CHECK(s == MAGPILE_INVALID_ARGUMENT);
    }

    }
    /* poisson_ratio = -1 makes E* infinite: refused by name, not "reduce time_step" later. */
    SECTION(4) {
        magpile_config c;
        magpile_sim *sim = (magpile_sim *)1;
        OK(magpile_config_default(&c, sizeof c));
        c.poisson_ratio = -1.0;
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));
        CHECK(sim == NULL);
        last_error_contains("poisson_ratio");
        OK(magpile_config_default(&c, sizeof c));
        c.wall_poisson_ratio = -1.0;
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));
        last_error_contains("wall_poisson_ratio");
        OK(magpile_config_default(&c, sizeof c));
        c.poisson_ratio = -0.999; /* auxetic but finite: fine */
        OK(magpile_sim_create(&c, &sim));
        magpile_sim_free(sim);
        double a = 0;
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_contact_damping_for_restitution(0.86, 0.5, 0.8e-3, 7500, 1.5e7, -1.0, &a));
    }

    /* Found by the fuzzer: the average flow of avalanches with sizes near 2^64 was OK with a
     * NaN error. */
    SECTION(4) {
        magpile_avalanche big[4];
        for (int i = 0; i < 4; i++) big[i] = avalanche(1000u * i, UINT64_MAX / (2 + i), 1 + i);
        double flow = 0, err = 0;
        magpile_status s = magpile_avalanches_average_flow(big, 4, 2, &flow, &err);
        CHECK(s != MAGPILE_OK || (isfinite(flow) && isfinite(err)));
    }

    /* Found by the fuzzer: 2^31 - 1 diameter draws made every insertion take seconds. */
    SECTION(4) {
        magpile_config c;
        magpile_sim *sim = NULL;
        OK(magpile_config_default(&c, sizeof c));
        c.diameter_draws = INT32_MAX;
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));
        last_error_contains("diameter_draws");
        /* ... and 1e300 for f made the dipole energies infinite. */
        OK(magpile_config_default(&c, sizeof c));
        c.force_ratio = 1e300;
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));
        c.force_ratio = 2.0;
        OK(magpile_sim_create(&c, &sim));
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_set_force_ratio(sim, 1e300));
        /* a grain faster than max_speed, a diameter far from the mean: refused */
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_sim_add_particle(sim, 0.01, 0.01, 0, -1e300, 0, 0.8e-3, NULL));
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_sim_add_particle(sim, 0.01, 0.01, 0, 0, 1e300, 0.8e-3, NULL));
        FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
                   magpile_sim_add_particle(sim, 0.01, 0.01, 0, 0, 0, 1e-300, NULL));
        magpile_sim_free(sim);
    }

    /* --- 5. damping_constant silently ignored --- */
    SECTION(5) {
        magpile_config c;
        magpile_sim *sim = NULL;
        double a = 0;
        for (int empty = 0; empty < 2; empty++) {
            if (empty)
                OK(magpile_config_empty(&c, sizeof c));
            else
                OK(magpile_config_default(&c, sizeof c));
            CHECK(c.calibrate_damping == 1);
            CHECK(c.damping_constant == 0.0); /* unused while calibrating: written as 0 */
            c.damping_constant = 1e-6;        /* set, but calibrate_damping left at 1 */
            FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));
            last_error_contains("calibrate_damping");
            c.calibrate_damping = 0;
            OK(magpile_sim_create(&c, &sim));
            OK(magpile_sim_get_damping_constant(sim, &a));
            CHECK(a == 1e-6);
            /* The configuration in use round-trips: A explicit, as used. */
            magpile_config back;
            OK(magpile_sim_get_config(sim, &back, sizeof back));
            CHECK(back.calibrate_damping == 0 && back.damping_constant == 1e-6);
            magpile_sim_free(sim);
        }
        /* A calibrated simulation reports the calibrated A, explicit, and re-creates as is. */
        OK(magpile_config_default(&c, sizeof c));
        OK(magpile_sim_create(&c, &sim));
        magpile_config back;
        OK(magpile_sim_get_config(sim, &back, sizeof back));
        OK(magpile_sim_get_damping_constant(sim, &a));
        CHECK(back.calibrate_damping == 0 && back.damping_constant == a && a > 0.0);
        magpile_sim *again = NULL;
        OK(magpile_sim_create(&back, &again));
        double a2 = 0;
        OK(magpile_sim_get_damping_constant(again, &a2));
        CHECK(a2 == a);
        magpile_sim_free(again);
        magpile_sim_free(sim);
    }

    /* --- 7. a grain far away: outside the stated domain, refused --- */
    SECTION(7) {
        magpile_config c;
        magpile_sim *sim = NULL;
        OK(magpile_config_empty(&c, sizeof c));
        c.force_ratio = 6.0;
        OK(magpile_sim_create(&c, &sim));
        double d = 0;
        OK(magpile_sim_get_mean_diameter(sim, &d));
        uint64_t id = 77;
        FAILS_WITH(MAGPILE_OUTSIDE_BOX, magpile_sim_add_particle(sim, 0.0, 1e20, 0, 0, 0, d, &id));
        last_error_contains("domain");
        FAILS_WITH(MAGPILE_OUTSIDE_BOX, magpile_sim_add_particle(sim, -1e20, 0, 0, 0, 0, d, &id));
        double edge = MAGPILE_DOMAIN_DIAMETERS * d;
        FAILS_WITH(MAGPILE_OUTSIDE_BOX,
                   magpile_sim_add_particle(sim, 0.0, 1.001 * edge, 0, 0, 0, d, &id));
        CHECK(id == 77);
        OK(magpile_sim_add_particle(sim, 0.0, 0.999 * edge, 0, 0, 0, d, &id));
        OK(magpile_sim_add_particle(sim, -0.999 * edge, 0.0, 0, 0, 0, d, &id));
        OK(magpile_sim_step(sim, 10));
        magpile_sim_free(sim);
    }

    return check_done("test_hardening");
}
