/* Threads: four simulations in four threads at once, each bit-identical to the same
 * simulation run alone (separate simulations share no state), and the last-error message is
 * per thread. */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <string.h>

#include "check.h"

#define RUNS 4
#define STEPS 60000

struct run {
    int index;
    size_t n;
    double state[4 * 2000]; /* positions then velocities */
    uint64_t steps;
    char error[256];
    int failed;
};

static void simulate(struct run *r) {
    magpile_config c;
    magpile_sim *sim = NULL;
    r->failed = 1;
    /* Four different runs: sets a, b, c and a at another f, each its own seed. */
    if (magpile_config_paper(r->index % 3, 2.0 * r->index, &c, sizeof c) != MAGPILE_OK) return;
    c.seed = 100 + r->index;
    c.insertion_interval = 1000;
    c.bottom_length_diameters = 12;
    if (magpile_sim_create(&c, &sim) != MAGPILE_OK) return;
    if (magpile_sim_step(sim, STEPS) != MAGPILE_OK) return;
    size_t needed = 0;
    if (magpile_sim_get_positions(sim, r->state, 4000, &needed) != MAGPILE_OK) return;
    r->n = needed;
    if (magpile_sim_get_velocities(sim, r->state + needed, 4000, &needed) != MAGPILE_OK) return;
    magpile_sim_get_step_count(sim, &r->steps);
    /* An error of this thread's own, with its own message. */
    char want[64];
    snprintf(want, sizeof want, "%d", 12345 + r->index);
    magpile_sim_get_particle(sim, 12345 + r->index, NULL, NULL, NULL, NULL, NULL, NULL);
    magpile_last_error(r->error, sizeof r->error);
    r->failed = strstr(r->error, want) == NULL;
    magpile_sim_free(sim);
}

static void *thread_main(void *arg) {
    simulate(arg);
    return NULL;
}

int main(void) {
    static struct run alone[RUNS], together[RUNS];
    for (int i = 0; i < RUNS; i++) {
        alone[i].index = together[i].index = i;
        simulate(&alone[i]);
        CHECK(!alone[i].failed);
        CHECK(alone[i].n > 2 * 20);
    }
    pthread_t t[RUNS];
    for (int i = 0; i < RUNS; i++) CHECK(pthread_create(&t[i], NULL, thread_main, &together[i]) == 0);
    for (int i = 0; i < RUNS; i++) pthread_join(t[i], NULL);
    for (int i = 0; i < RUNS; i++) {
        CHECK(!together[i].failed);
        CHECK(together[i].steps == STEPS && together[i].n == alone[i].n);
        /* bit for bit */
        CHECK(memcmp(together[i].state, alone[i].state, 2 * alone[i].n * sizeof(double)) == 0);
        printf("run %d: %zu grains, identical alone and in a thread\n", i, alone[i].n / 2);
    }
    /* The runs differ from each other (the comparison above is not trivially true). */
    CHECK(memcmp(alone[0].state, alone[1].state, 2 * sizeof(double)) != 0);
    return check_done("test_threads");
}
