/* ABI evolution both ways (the rule at magpile_config in magpile.h).
 *
 * Built against `magpile_old.h`: a copy of today's magpile.h whose magpile_config lacks its
 * last fields (from dipole_displacement_bound on) and whose magpile_analysis_options lacks
 * `use_paper_alpha` and `mode` (tests/ctests.rs writes it), i.e. a program compiled against
 * an older header. The structs live in heap blocks of exactly their (old) size, so valgrind
 * and AddressSanitizer see any read or write past them. Then a newer header is simulated:
 * a struct longer than the library's, accepted when the extra bytes are zero and refused
 * with a message otherwise. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "magpile_old.h"

#define OK(call)                                                                          \
    do {                                                                                  \
        magpile_status s_ = (call);                                                       \
        if (s_ != MAGPILE_OK) {                                                           \
            char m_[512];                                                                 \
            magpile_last_error(m_, sizeof m_);                                            \
            fprintf(stderr, "%s:%d: %s failed: %d (%s)\n", __FILE__, __LINE__, #call,     \
                    (int)s_, m_);                                                         \
            exit(1);                                                                      \
        }                                                                                 \
    } while (0)
#define CHECK(cond)                                                                       \
    do {                                                                                  \
        if (!(cond)) {                                                                    \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);      \
            failures++;                                                                   \
        }                                                                                 \
    } while (0)

#include <stdio.h>

static int failures = 0;

int main(void) {
    /* The old struct: the library must read and write exactly sizeof(magpile_config) bytes. */
    size_t old_size = sizeof(magpile_config);
    CHECK(old_size % 8 == 0);
    magpile_config *c = malloc(old_size);
    OK(magpile_config_default(c, old_size));
    CHECK(c->struct_size == old_size);
    CHECK(c->time_step == 5e-6 && c->insertion_count == 12000);
    c->insertion_count = 3;
    c->force_ratio = 2.0;
    magpile_sim *sim = NULL;
    OK(magpile_sim_create(c, &sim));
    OK(magpile_sim_step(sim, 6001));
    uint64_t n = 0;
    OK(magpile_sim_get_particle_count(sim, &n));
    CHECK(n == 3);
    /* Written back: also exactly the old size. */
    magpile_config *back = malloc(old_size);
    OK(magpile_sim_get_config(sim, back, old_size));
    CHECK(back->struct_size == old_size && back->force_ratio == 2.0 && back->insertion_count == 3);
    free(back);
    magpile_sim_free(sim);

    OK(magpile_config_empty(c, old_size));
    OK(magpile_config_paper(MAGPILE_SET_C, 3.0, c, old_size));
    CHECK(c->side_wall_fraction == 0.04 && c->force_ratio == 3.0);
    OK(magpile_sim_create(c, &sim));
    magpile_sim_free(sim);

    /* The old analysis options, likewise. */
    magpile_analysis_options *ao = malloc(sizeof *ao);
    OK(magpile_config_empty(c, old_size));
    OK(magpile_sim_create(c, &sim));
    OK(magpile_analysis_options_default(ao, sizeof *ao));
    CHECK(ao->struct_size == sizeof *ao && ao->sample_interval == 500);
    OK(magpile_sim_enable_analysis(sim, ao));
    OK(magpile_sim_add_particle(sim, 0.0, 0.0, 0.0, 0.0, 0.0, 0.8e-3, NULL));
    OK(magpile_sim_step(sim, 1000));
    magpile_analysis_summary sum;
    OK(magpile_sim_get_analysis(sim, &sum));
    CHECK(sum.samples == 2);
    magpile_sim_free(sim);
    free(ao);

    /* A struct from a newer header: 16 more bytes. Zero: accepted; non-zero: refused. */
    size_t new_size = 2 * 8 + 8 * ((old_size + 64 + 7) / 8);
    unsigned char *big = malloc(new_size);
    memset(big, 0xAB, new_size);
    OK(magpile_config_default((magpile_config *)big, new_size));
    CHECK(((magpile_config *)big)->struct_size == new_size);
    for (size_t k = old_size + 64; k < new_size; k++) CHECK(big[k] == 0); /* zeroed */
    OK(magpile_sim_create((magpile_config *)big, &sim));
    magpile_sim_free(sim);
    big[new_size - 1] = 1;
    sim = (magpile_sim *)1;
    CHECK(magpile_sim_create((magpile_config *)big, &sim) == MAGPILE_INVALID_ARGUMENT);
    CHECK(sim == NULL);
    char msg[512];
    magpile_last_error(msg, sizeof msg);
    CHECK(strstr(msg, "must be zero") != NULL);
    free(big);

    /* Sizes that no header has: refused, nothing written. */
    uint64_t small[2]; /* the struct_size and seed fields only */
    memset(small, 0x5A, sizeof small);
    CHECK(magpile_config_default((magpile_config *)small, 4) == MAGPILE_INVALID_ARGUMENT);
    CHECK(magpile_config_default((magpile_config *)small, 12) == MAGPILE_INVALID_ARGUMENT);
    CHECK(small[0] == 0x5A5A5A5A5A5A5A5Aull);
    OK(magpile_config_default((magpile_config *)small, 16)); /* struct_size and seed only */
    CHECK(small[0] == 16);
    OK(magpile_sim_create((magpile_config *)small, &sim)); /* everything else: defaults */
    magpile_sim_free(sim);
    small[0] = 1u << 20;
    CHECK(magpile_sim_create((magpile_config *)small, &sim) == MAGPILE_INVALID_ARGUMENT);

    free(c);
    if (failures) {
        fprintf(stderr, "test_abi_skew: %d check(s) failed\n", failures);
        return 1;
    }
    printf("test_abi_skew: all checks passed (old magpile_config: %zu bytes)\n", old_size);
    return 0;
}
