/* The measurement layer through the C API: surface analysis of an external snapshot,
 * avalanches from an event stream, distributions, the stretched-exponential fit, the
 * average flow, the scaling collapse, and a simulation measuring itself. */
#include <string.h>

#include "check.h"

#define D 0.8e-3

/* A deterministic uniform generator in (0, 1) (64-bit LCG, top 53 bits). */
static unsigned long long lcg_state = 12345;
static double uniform01(void) {
    lcg_state = lcg_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return ((lcg_state >> 11) + 0.5) / 9007199254740992.0;
}

/* A triangular-lattice heap (rows D apart horizontally, sqrt(3)/2 D vertically) under the line
 * y = h - x tan(theta), on a bottom of length L. Returns the number of disks. */
static size_t lattice_heap(double *xyr, int32_t *frozen, size_t cap, double L, double h,
                           double theta_deg) {
    double t = tan(theta_deg * 3.14159265358979323846 / 180.0), dy = sqrt(3.0) / 2 * D;
    size_t n = 0;
    for (int row = 0; row < 200; row++) {
        double y = D / 2 + row * dy;
        for (int col = 0; col < 200; col++) {
            double x = (row % 2 ? D : D / 2) + col * D;
            if (x > L - D / 2 || y > h - x * t) break;
            if (n == cap) return n;
            /* 0.1 % larger radii: exactly touching disks put every contact edge of the alpha
             * shape at alpha = 0, a degenerate case; real piles overlap slightly. */
            xyr[3 * n] = x;
            xyr[3 * n + 1] = y;
            xyr[3 * n + 2] = 0.5005 * D;
            frozen[n] = row == 0;
            n++;
        }
    }
    return n;
}

int main(void) {
    /* --- surface analysis of an external snapshot --- */
    static double xyr[3 * 4000];
    static int32_t frozen[4000];
    double L = 51.25 * D;
    size_t n = lattice_heap(xyr, frozen, 4000, L, 20 * D, 25.0);
    CHECK(n > 300);
    uint64_t boundary[4000], surface[4000];
    size_t nb = 0, ns = 0;
    double angle = 0, rough = 0;
    OK(magpile_surface_analyze(xyr, n, frozen, L, 0, 1, MAGPILE_ALPHA_GENERAL, boundary, 4000,
                               &nb, surface, 4000, &ns, &angle, &rough));
    /* A lattice cut along a 25 degree line has a stair-step surface: its centres lie within
     * one row spacing of the cut, which over the ~45 D long fit bounds the angle error by
     * about atan(0.87 D / 45 D) ~ 1.1 degrees; 2 degrees leaves margin. Roughness of a stair
     * is a fraction of a row height: below 0.5 D. */
    CHECK_CLOSE(angle, 25.0, 2.0);
    CHECK(rough > 0.0 && rough < 0.5);
    CHECK(nb > ns && ns > 20);
    for (size_t i = 0; i < ns; i++) CHECK(surface[i] < n && frozen[surface[i]] == 0);
    /* Size queries and bad input. */
    OK(magpile_surface_analyze(xyr, n, frozen, L, 0, 1, 0, NULL, 0, &nb, NULL, 0, &ns, NULL, NULL));
    FAILS_WITH(MAGPILE_BUFFER_TOO_SMALL,
               magpile_surface_analyze(xyr, n, frozen, L, 0, 1, 0, boundary, 3, &nb, NULL, 0, &ns,
                                       NULL, NULL));
    xyr[2] = NAN;
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_surface_analyze(xyr, n, frozen, L, 0, 1, 0, NULL, 0, &nb, NULL, 0, &ns,
                                       NULL, NULL));
    xyr[2] = 0.5005 * D;
    frozen[0] = 2;
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_surface_analyze(xyr, n, frozen, L, 0, 1, 0, NULL, 0, &nb, NULL, 0, &ns,
                                       NULL, NULL));
    frozen[0] = 1;
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_surface_analyze(xyr, n, frozen, L, -1.0, 0, 0, NULL, 0, &nb, NULL, 0, &ns,
                                       NULL, NULL));
    /* Three disks in a row: no surface to fit, but a clear status. */
    double row[9] = {1e-3, 5e-3, D / 2, 2e-3, 5e-3, D / 2, 3e-3, 5e-3, D / 2};
    FAILS_WITH(MAGPILE_NO_DATA,
               magpile_surface_analyze(row, 3, NULL, L, 0, 1, 0, NULL, 0, &nb, NULL, 0, &ns, NULL,
                                       NULL));

    /* --- avalanches from an event stream: gap < 3000 joins, a gap of exactly 3000 splits --- */
    magpile_outflow_event ev[5] = {{1, 10}, {2, 20}, {3, 3019}, {4, 6019}, {5, 6019}};
    magpile_avalanche av[8];
    size_t na = 0;
    OK(magpile_avalanches_from_events(ev, 5, 3000, 5e-6, av, 8, &na));
    CHECK(na == 2);
    CHECK(av[0].size == 3 && av[0].start_step == 10 && av[0].duration_steps == 3009);
    CHECK_CLOSE(av[0].duration_s, 3009 * 5e-6, 1e-15);
    CHECK(av[1].size == 2 && av[1].duration_steps == 0);
    magpile_outflow_event unsorted[2] = {{1, 50}, {2, 10}};
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_avalanches_from_events(unsorted, 2, 3000, 5e-6, av, 8, &na));

    /* --- durations drawn from P(t) ~ exp(-(t/t0)^g): the fit recovers g --- */
    enum { M = 20000 };
    static magpile_avalanche synth[M];
    double g_true = 0.43, t0 = 0.01;
    for (int i = 0; i < M; i++) {
        /* Rejection sampling of the density P(t) ~ exp(-(t/t0)^g) (the fitted form) from a
         * log-uniform proposal on t0*[1e-3, 1e3]: accept with probability t exp(-(t/t0)^g) /
         * bound, bound = 2 t0 > max of t exp(-(t/t0)^g) (0.69 t0 at g = 0.43). The truncated
         * tails carry < 1e-5 of the probability. */
        for (;;) {
            double t = t0 * pow(10.0, -3.0 + 6.0 * uniform01());
            if (uniform01() * 2.0 * t0 < t * exp(-pow(t / t0, g_true))) {
                synth[i].start_step = (uint64_t)i * 100000;
                synth[i].duration_steps = (uint64_t)(t / 5e-6);
                synth[i].end_step = synth[i].start_step + synth[i].duration_steps;
                synth[i].size = 1 + synth[i].duration_steps / 1000;
                synth[i].duration_s = t;
                break;
            }
        }
    }
    magpile_stretched_exponential fit;
    OK(magpile_avalanches_fit_stretched_exponential(synth, M, 1, 5.0, &fit));
    printf("fit: gamma = %.4f +- %.4f, x0 = %.4g +- %.2g\n", fit.gamma, fit.gamma_error, fit.x0,
           fit.x0_error);
    /* A correct maximum-likelihood fit lands within 3 of its standard errors of the truth
     * (99.7 %); the sample is fixed (deterministic generator), so this cannot flake. */
    CHECK(fit.gamma_error > 0 && fit.gamma_error < 0.05);
    CHECK_CLOSE(fit.gamma, g_true, 3 * fit.gamma_error);
    CHECK_CLOSE(fit.x0, t0, 3 * fit.x0_error);
    magpile_histogram_bin bins[64];
    size_t nbins = 0;
    OK(magpile_avalanches_duration_distribution(synth, M, 5.0, bins, 64, &nbins));
    double integral = 0;
    for (size_t i = 0; i < nbins; i++) integral += bins[i].density * (bins[i].upper - bins[i].lower);
    CHECK_CLOSE(integral, 1.0, 1e-9); /* normalized over the binned range */
    OK(magpile_avalanches_size_distribution(synth, M, 5.0, NULL, 0, &nbins));
    CHECK(nbins > 3);

    /* --- scaling collapse: x / f^beta, P * f^beta --- */
    magpile_histogram_bin scaled[64];
    OK(magpile_avalanches_duration_distribution(synth, M, 5.0, bins, 64, &nbins));
    OK(magpile_histogram_rescale(bins, nbins, 4.0, 0.5, scaled));
    for (size_t i = 0; i < nbins; i++) {
        CHECK_CLOSE(scaled[i].centre, bins[i].centre / 2.0, 1e-12 * bins[i].centre);
        CHECK_CLOSE(scaled[i].density, bins[i].density * 2.0, 1e-12 * bins[i].density + 1e-300);
    }
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_histogram_rescale(bins, nbins, -1.0, 1.0, scaled));

    /* --- average flow: durations exactly (s - 1)/182 s give 182 particles/s --- */
    magpile_avalanche flow_av[50];
    for (int i = 0; i < 50; i++) {
        uint64_t s = 2 + i;
        double tau = (double)(s - 1) / 182.0;
        flow_av[i].size = s;
        flow_av[i].start_step = (uint64_t)i * 1000000;
        flow_av[i].duration_steps = (uint64_t)(tau / 5e-6 + 0.5);
        flow_av[i].end_step = flow_av[i].start_step + flow_av[i].duration_steps;
        flow_av[i].duration_s = tau;
    }
    double flow = 0, flow_err = 0;
    OK(magpile_avalanches_average_flow(flow_av, 50, 2, &flow, &flow_err));
    CHECK_CLOSE(flow, 182.0, 1e-9 * 182.0);
    magpile_size_duration sd[64];
    size_t nsd = 0;
    OK(magpile_avalanches_mean_duration_per_size(flow_av, 50, sd, 64, &nsd));
    CHECK(nsd == 50 && sd[0].size == 2 && sd[0].avalanches == 1);
    CHECK_CLOSE(sd[0].mean_duration_s, 1.0 / 182.0, 1e-15);
    /* The ratio readings on the same avalanches: Σ(s − 1)/Στ = 182 exactly (every duration is
       (s − 1)/182 s), with a standard error of rounding size; Σs/Στ = 182·Σs/Σ(s − 1) =
       182·1325/1275 for the sizes 2..51. */
    double ratio = 0, ratio_err = -1;
    OK(magpile_avalanches_flow_ratio(flow_av, 50, MAGPILE_FLOW_GAPS, &ratio, &ratio_err));
    CHECK_CLOSE(ratio, 182.0, 1e-9 * 182.0);
    CHECK(ratio_err >= 0 && ratio_err < 1e-9 * 182.0);
    OK(magpile_avalanches_flow_ratio(flow_av, 50, MAGPILE_FLOW_GRAINS, &ratio, NULL));
    CHECK_CLOSE(ratio, 182.0 * 1325.0 / 1275.0, 1e-9 * 182.0);
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_avalanches_flow_ratio(flow_av, 50, 2, &ratio, NULL));
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_avalanches_flow_ratio(flow_av, 50, MAGPILE_FLOW_GAPS, NULL, NULL));
    ratio = -1;
    FAILS_WITH(MAGPILE_NO_DATA, magpile_avalanches_flow_ratio(flow_av, 1, MAGPILE_FLOW_GAPS, &ratio, NULL));
    CHECK(ratio == -1); /* nothing written */
    flow_av[3].end_step = 0; /* inconsistent input is refused, not used */
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_avalanches_flow_ratio(flow_av, 50, MAGPILE_FLOW_GAPS, &ratio, NULL));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_avalanches_average_flow(flow_av, 50, 2, &flow, NULL));

    /* --- a simulation measuring itself: a 20 D bottom at f = 0 --- */
    magpile_config c;
    magpile_sim *sim;
    OK(magpile_config_paper(MAGPILE_SET_A, 0.0, &c, sizeof c));
    c.bottom_length_diameters = 20.0;
    c.insertion_count = 300;
    OK(magpile_sim_create(&c, &sim));
    magpile_analysis_summary sum;
    FAILS_WITH(MAGPILE_NO_DATA, magpile_sim_get_analysis(sim, &sum));
    magpile_analysis_options ao;
    OK(magpile_analysis_options_default(&ao, sizeof ao));
    CHECK(ao.sample_interval == 500 && ao.gap_threshold_steps == 3000 && ao.use_paper_alpha == 1);
    OK(magpile_sim_enable_analysis(sim, &ao));
    OK(magpile_sim_step(sim, 300 * 3000));
    OK(magpile_sim_get_analysis(sim, &sum));
    CHECK(sum.samples == 300 * 3000 / 500);
    CHECK(sum.surface_samples > 0 && sum.surface_samples <= sum.samples);
    CHECK(sum.last_angle_of_repose_deg > 5 && sum.last_angle_of_repose_deg < 45);
    size_t nav = 0;
    OK(magpile_sim_get_avalanches(sim, NULL, 0, &nav));
    magpile_avalanche *sim_av = malloc((nav + 1) * sizeof *sim_av);
    OK(magpile_sim_get_avalanches(sim, sim_av, nav, &nav));
    uint64_t in_avalanches = 0, total = 0, pending = 0;
    for (size_t i = 0; i < nav; i++) in_avalanches += sim_av[i].size;
    OK(magpile_sim_get_outflow_total(sim, &total));
    OK(magpile_sim_get_outflow_pending(sim, &pending));
    CHECK(pending == total); /* the analysis reads the queue without taking from it */
    CHECK(total > 20 && in_avalanches <= total && in_avalanches + 200 >= total);
    uint64_t ids[512];
    size_t nids = 0;
    double a_now = 0;
    OK(magpile_sim_get_surface(sim, ids, 512, &nids, &a_now, NULL));
    CHECK(nids >= 3);
    for (size_t i = 0; i < nids; i++) OK(magpile_sim_get_particle(sim, ids[i], NULL, NULL, NULL, NULL, NULL, NULL));
    printf("pile: %llu samples, angle now %.1f deg, %zu avalanches, %llu left\n",
           (unsigned long long)sum.samples, a_now, nav, (unsigned long long)total);
    ao.mode = 9;
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_enable_analysis(sim, &ao));
    free(sim_av);
    magpile_sim_free(sim);
    return check_done("test_measure");
}
