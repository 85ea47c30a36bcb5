/* A pile of the paper's set (a) from C: prints particles in the system, outflow and an
 * avalanche-style event log every 50 insertions.
 *
 *   cargo build --release
 *   cc -O2 -Iinclude examples/pile.c target/release/libmagpile.a -lpthread -ldl -lm -o pile
 *   ./pile [force_ratio] [insertions]
 */
#include <stdio.h>
#include <stdlib.h>

#include "magpile.h"

static int fail(magpile_status s, const char *what) {
    char msg[512];
    magpile_last_error(msg, sizeof msg);
    fprintf(stderr, "%s: %s (%s)\n", what, magpile_status_string(s), msg);
    return 1;
}

int main(int argc, char **argv) {
    double f = argc > 1 ? atof(argv[1]) : 6.0;
    unsigned long insertions = argc > 2 ? strtoul(argv[2], NULL, 10) : 600;
    if (magpile_version_number() != MAGPILE_VERSION_NUMBER) {
        fprintf(stderr, "header %d and library %u disagree\n", MAGPILE_VERSION_NUMBER,
                magpile_version_number());
        return 1;
    }
    magpile_config cfg;
    magpile_status s = magpile_config_paper(MAGPILE_SET_A, f, &cfg, sizeof cfg);
    if (s != MAGPILE_OK) return fail(s, "config");
    cfg.insertion_count = insertions;
    magpile_sim *sim = NULL;
    if ((s = magpile_sim_create(&cfg, &sim)) != MAGPILE_OK) return fail(s, "create");

    unsigned long long left = 0;
    for (unsigned long k = 0; k < insertions / 50 + 1; k++) {
        if ((s = magpile_sim_step(sim, 50 * cfg.insertion_interval)) != MAGPILE_OK) {
            magpile_sim_free(sim);
            return fail(s, "step");
        }
        magpile_outflow_event events[256];
        size_t taken = 0, remaining = 0;
        do {
            magpile_sim_take_outflow(sim, events, 256, &taken, &remaining);
            left += taken;
        } while (remaining > 0);
        uint64_t n = 0;
        double t = 0;
        magpile_sim_get_particle_count(sim, &n);
        magpile_sim_get_time(sim, &t);
        printf("t = %6.2f s  particles %4llu  left %5llu\n", t, (unsigned long long)n, left);
    }
    magpile_sim_free(sim);
    return 0;
}
