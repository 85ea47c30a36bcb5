/* The C API's error model and conventions: status codes and texts, last-error messages,
 * version check, validation of every input, buffer sizes, NULL handles, instability. */
#include <string.h>

#include "check.h"

static void last_error_contains(const char *needle) {
    char msg[512];
    size_t n = magpile_last_error(msg, sizeof msg);
    CHECK(n == strlen(msg));
    if (!strstr(msg, needle)) {
        fprintf(stderr, "  last error \"%s\" does not mention \"%s\"\n", msg, needle);
        CHECK(0);
    }
}

static void refused_config(const char *field, magpile_config c) {
    magpile_sim *sim = (magpile_sim *)1; /* must be overwritten with NULL */
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));
    CHECK(sim == NULL);
    last_error_contains(field);
}

int main(void) {
    /* Version: header and library agree. */
    CHECK(magpile_version_number() == MAGPILE_VERSION_NUMBER);
    CHECK(MAGPILE_VERSION_NUMBER ==
          MAGPILE_VERSION_MAJOR * 10000 + MAGPILE_VERSION_MINOR * 100 + MAGPILE_VERSION_PATCH);
    CHECK(strlen(magpile_version()) >= 5);

    /* Status texts: static, one per code, a generic one for unknown codes. */
    CHECK(strcmp(magpile_status_string(MAGPILE_OK), "ok") == 0);
    CHECK(strcmp(magpile_status_string(MAGPILE_BUFFER_TOO_SMALL), "buffer too small") == 0);
    CHECK(strcmp(magpile_status_string(12345), "unknown status code") == 0);

    magpile_config def;
    OK(magpile_config_default(&def, sizeof def));
    CHECK(def.struct_size == sizeof(magpile_config));
    CHECK(def.time_step == 5e-6 && def.insertion_interval == 3000 && def.insertion_count == 12000);
    CHECK(def.calibrate_damping == 1 && def.damping_constant == 0.0); /* unused: 0 */

    /* Every invalid input is refused with a message naming it. */
    magpile_config c = def;
    c.time_step = 0.0;
    refused_config("time_step", c);
    c = def;
    c.time_step = NAN;
    refused_config("time_step", c);
    c = def;
    c.force_ratio = -1.0;
    refused_config("force_ratio", c);
    c = def;
    c.diameter_min = 1e-3;
    c.diameter_max = 0.5e-3;
    refused_config("diameter range", c);
    c = def;
    c.density = INFINITY;
    refused_config("density", c);
    c = def;
    c.struct_size = 12; /* no header has it: not a multiple of 8 */
    refused_config("struct_size", c);
    c = def;
    c.struct_size = 0;
    refused_config("struct_size", c);
    c = def;
    c.bottom_mode = 7;
    refused_config("bottom_mode", c);
    c = def;
    c.left_wall = 2;
    refused_config("left_wall", c);
    CHECK(def.magnetic_refresh_interval == 1); /* the paper's model: dipoles every step */
    c = def;
    c.magnetic_refresh_interval = 0;
    refused_config("magnetic_refresh_interval", c);
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_config_paper(5, 0.0, &c, sizeof c));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_config_paper(MAGPILE_SET_A, -3.0, &c, sizeof c));

    /* NULL pointers. */
    magpile_sim *sim = NULL;
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_sim_create(NULL, &sim));
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_sim_create(&def, NULL));
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_sim_step(NULL, 10));
    last_error_contains("sim");
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_config_default(NULL, sizeof(magpile_config)));
    magpile_sim_free(NULL); /* harmless */

    /* The last-error buffer: full length returned, truncated copy NUL-terminated. */
    size_t full = magpile_last_error(NULL, 0);
    char tiny[4] = {'x', 'x', 'x', 'x'};
    CHECK(magpile_last_error(tiny, sizeof tiny) == full);
    CHECK(tiny[3] == '\0' && strlen(tiny) == 3);

    /* A valid world and its particles. */
    OK(magpile_config_paper(MAGPILE_SET_A, 0.0, &c, sizeof c));
    OK(magpile_sim_create(&c, &sim));
    uint64_t id = 99;
    FAILS_WITH(MAGPILE_OUTSIDE_BOX, magpile_sim_add_particle(sim, 0.0, 0.01, 0, 0, 0, 0.8e-3, &id));
    FAILS_WITH(MAGPILE_OUTSIDE_BOX, magpile_sim_add_particle(sim, 0.01, 0.0, 0, 0, 0, 0.8e-3, &id));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_sim_add_particle(sim, NAN, 0.01, 0, 0, 0, 0.8e-3, &id));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_sim_add_particle(sim, 0.01, 0.01, 0, 0, 0, -1e-3, &id));
    CHECK(id == 99); /* untouched on failure */
    OK(magpile_sim_add_particle(sim, 0.01, 0.01, 0, 0, 0, 0.8e-3, &id));
    CHECK(id == 0);
    FAILS_WITH(MAGPILE_OVERLAP, magpile_sim_add_particle(sim, 0.0105, 0.01, 0, 0, 0, 0.8e-3, &id));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_set_force_ratio(sim, -1.0));
    FAILS_WITH(MAGPILE_NOT_FOUND, magpile_sim_get_particle(sim, 12345, NULL, NULL, NULL, NULL, NULL, NULL));

    /* Buffers: size query, too small (nothing written), exact. */
    OK(magpile_sim_step(sim, 3001)); /* two insertions: at the first step and at 3000 */
    uint64_t n = 0;
    OK(magpile_sim_get_particle_count(sim, &n));
    CHECK(n == 3);
    size_t needed = 0;
    OK(magpile_sim_get_positions(sim, NULL, 0, &needed));
    CHECK(needed == 2 * n);
    double pos[6] = {-1, -1, -1, -1, -1, -1};
    FAILS_WITH(MAGPILE_BUFFER_TOO_SMALL, magpile_sim_get_positions(sim, pos, 5, &needed));
    CHECK(needed == 6 && pos[0] == -1.0);
    last_error_contains("6 elements needed");
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_sim_get_positions(sim, NULL, 6, &needed));
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_sim_get_positions(sim, pos, 6, NULL));
    OK(magpile_sim_get_positions(sim, pos, 6, &needed));
    uint64_t ids[3];
    OK(magpile_sim_get_ids(sim, ids, 3, &needed));
    for (int i = 0; i < 3; i++) {
        double p[2], v[2], om, d;
        OK(magpile_sim_get_particle(sim, ids[i], p, v, &om, &d, NULL, NULL));
        CHECK(p[0] == pos[2 * i] && p[1] == pos[2 * i + 1]);
        CHECK(d > 0.7e-3 && d < 0.9e-3);
    }
    magpile_insertion_stats st;
    OK(magpile_sim_get_insertion_stats(sim, &st));
    CHECK(st.inserted == 2);
    magpile_sim_free(sim);

    /* Instability: dt far too large for the contact; reported, then steps refused. */
    OK(magpile_config_empty(&c, sizeof c));
    c.time_step = 1e-4;
    OK(magpile_sim_create(&c, &sim));
    OK(magpile_sim_add_particle(sim, 0.0, 0.0, 2.0, 0.0, 0.0, 0.8e-3, NULL));
    OK(magpile_sim_add_particle(sim, 0.81e-3, 0.0, -2.0, 0.0, 0.0, 0.8e-3, NULL));
    FAILS_WITH(MAGPILE_UNSTABLE, magpile_sim_step(sim, 100));
    last_error_contains("overlap");
    uint64_t steps_before, steps_after;
    OK(magpile_sim_get_step_count(sim, &steps_before));
    FAILS_WITH(MAGPILE_UNSTABLE, magpile_sim_step(sim, 1));
    OK(magpile_sim_get_step_count(sim, &steps_after));
    CHECK(steps_before == steps_after);
    magpile_sim_free(sim);

    return check_done("test_api");
}
