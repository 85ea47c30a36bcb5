/* The queries a harness comparing codes needs (torques, contact stiffness, one grain's force
 * and torque, queries on a const handle) and the walls: rigid walls (wall_youngs_modulus =
 * INFINITY), grains placed exactly in contact, grains placed on the sticky bottom (frozen by
 * the first step: freezing them at once changed the static-pile benchmark against LAMMPS,
 * ctests/peers/peer_static.c, so it was not done). */
#include <string.h>

#include "check.h"

#define D 0.8e-3

/* Queries take a const handle: this compiles only if they do. */
static uint64_t count_of(const magpile_sim *sim) {
    uint64_t n = 0;
    size_t needed = 0;
    OK(magpile_sim_get_particle_count(sim, &n));
    OK(magpile_sim_get_torques(sim, NULL, 0, &needed));
    CHECK(needed == n);
    double p[2];
    uint64_t ids[8];
    OK(magpile_sim_get_ids(sim, ids, 8, &needed));
    if (n > 0) OK(magpile_sim_get_particle(sim, ids[0], p, NULL, NULL, NULL, NULL, NULL));
    return n;
}

int main(void) {
    magpile_config c;
    magpile_sim *sim = NULL;

    /* --- contact stiffness: k of F = k delta^(3/2) --- */
    OK(magpile_config_default(&c, sizeof c));
    double E = c.youngs_modulus, nu = c.poisson_ratio, k = 0;
    OK(magpile_contact_stiffness(&c, MAGPILE_CONTACT_PAIR, D, D, &k));
    CHECK_CLOSE(k, 4.0 / 3.0 * E / (2 * (1 - nu * nu)) * sqrt(D / 4), 1e-12 * k);
    OK(magpile_contact_stiffness(&c, MAGPILE_CONTACT_PAIR, 0.7e-3, 0.9e-3, &k));
    double rs = 0.35e-3 * 0.45e-3 / (0.35e-3 + 0.45e-3);
    CHECK_CLOSE(k, 4.0 / 3.0 * E / (2 * (1 - nu * nu)) * sqrt(rs), 1e-12 * k);
    double estar_w = 1.0 / ((1 - nu * nu) / E + (1 - c.wall_poisson_ratio * c.wall_poisson_ratio) /
                                                    c.wall_youngs_modulus);
    OK(magpile_contact_stiffness(&c, MAGPILE_CONTACT_WALL, D, 0.0, &k));
    CHECK_CLOSE(k, 4.0 / 3.0 * estar_w * sqrt(D / 2), 1e-12 * k);
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_contact_stiffness(&c, 7, D, D, &k));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_contact_stiffness(&c, MAGPILE_CONTACT_PAIR, D, -1, &k));
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_contact_stiffness(&c, MAGPILE_CONTACT_WALL, NAN, 0, &k));
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_contact_stiffness(NULL, MAGPILE_CONTACT_WALL, D, 0, &k));
    FAILS_WITH(MAGPILE_NULL_POINTER, magpile_contact_stiffness(&c, MAGPILE_CONTACT_WALL, D, 0, NULL));

    /* --- rigid walls: accepted, E* of the grain alone --- */
    c.wall_youngs_modulus = INFINITY;
    OK(magpile_contact_stiffness(&c, MAGPILE_CONTACT_WALL, D, 0.0, &k));
    CHECK_CLOSE(k, 4.0 / 3.0 * E / (1 - nu * nu) * sqrt(D / 2), 1e-12 * k);
    c.wall_youngs_modulus = -INFINITY;
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));
    c.wall_youngs_modulus = NAN;
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT, magpile_sim_create(&c, &sim));

    /* A grain dropped on a rigid elastic bottom bounces back, finite throughout. */
    OK(magpile_config_empty(&c, sizeof c));
    c.wall_youngs_modulus = INFINITY;
    c.bottom_mode = MAGPILE_BOTTOM_ELASTIC;
    c.gravity = 9.8;
    OK(magpile_sim_create(&c, &sim));
    uint64_t id = 0;
    OK(magpile_sim_add_particle(sim, 0.01, D / 2 + 1e-6, 0.0, -0.5, 0.0, D, &id));
    double p[2], v[2], f[2], om, tq;
    double lowest = 1.0;
    for (int i = 0; i < 400; i++) {
        OK(magpile_sim_step(sim, 1));
        OK(magpile_sim_get_particle(sim, id, p, v, &om, NULL, f, &tq));
        CHECK(isfinite(p[1]) && isfinite(v[1]) && isfinite(f[1]));
        if (p[1] < lowest) lowest = p[1];
    }
    CHECK(v[1] > 0.3 && lowest < D / 2 && lowest > D / 2 - 0.05 * D);
    magpile_sim_free(sim);

    /* --- torques: a spinning grain on a frictional bottom; friction opposes the spin --- */
    OK(magpile_config_empty(&c, sizeof c));
    c.bottom_mode = MAGPILE_BOTTOM_ELASTIC;
    c.gravity = 9.8;
    OK(magpile_sim_create(&c, &sim));
    OK(magpile_sim_add_particle(sim, 0.01, D / 2, 0.0, 0.0, 50.0, D, &id)); /* touching */
    OK(magpile_sim_step(sim, 200)); /* settles into the contact, still sliding */
    size_t needed = 0;
    double torques[4] = {0}, forces[8];
    OK(magpile_sim_get_torques(sim, torques, 4, &needed));
    CHECK(needed == 1);
    OK(magpile_sim_get_forces(sim, forces, 8, &needed));
    OK(magpile_sim_get_particle(sim, id, p, v, &om, NULL, f, &tq));
    CHECK(tq == torques[0] && f[0] == forces[0] && f[1] == forces[1]);
    /* counter-clockwise spin: the contact point slides to +x, friction pushes -x there, the
     * torque is clockwise (negative) and equals r x F_t = -r * |F_t| */
    CHECK(om > 0 && tq < 0.0 && f[0] < 0.0);
    CHECK_CLOSE(tq, p[1] * f[0], 1e-2 * fabs(tq)); /* arm: the height of the centre */
    FAILS_WITH(MAGPILE_BUFFER_TOO_SMALL, magpile_sim_get_torques(sim, torques, 0, &needed));
    CHECK(count_of(sim) == 1);
    magpile_sim_free(sim);

    /* --- placement in contact, and on the sticky bottom (frozen at once) --- */
    OK(magpile_config_default(&c, sizeof c));
    c.insertion_count = 0;
    OK(magpile_sim_create(&c, &sim));
    double r = D / 2;
    uint64_t a, b, w, top;
    OK(magpile_sim_add_particle(sim, 0.01, r, 0, 0, 0, D, &a));      /* on the sticky bottom */
    OK(magpile_sim_add_particle(sim, 0.01 + D, r, 0, 0, 0, D, &b));  /* touching a, too */
    OK(magpile_sim_add_particle(sim, r, 0.005, 0, 0, 0, D, &w));     /* touching the wall */
    OK(magpile_sim_add_particle(sim, 0.01, r + D, 0, 0, 0, D, &top)); /* on top of a */
    int32_t frozen[8];
    uint64_t ids[8];
    OK(magpile_sim_step(sim, 1)); /* the sticky bottom freezes what touches it, each step */
    OK(magpile_sim_get_frozen(sim, frozen, 8, &needed));
    OK(magpile_sim_get_ids(sim, ids, 8, &needed));
    for (size_t i = 0; i < needed; i++) CHECK(frozen[i] == (ids[i] == a || ids[i] == b));
    uint64_t nf = 0;
    OK(magpile_sim_get_frozen_count(sim, &nf));
    CHECK(nf == 2);
    /* beyond the tolerance: refused */
    FAILS_WITH(MAGPILE_OUTSIDE_BOX, magpile_sim_add_particle(sim, 0.99 * r, 0.008, 0, 0, 0, D, NULL));
    FAILS_WITH(MAGPILE_OUTSIDE_BOX, magpile_sim_add_particle(sim, 0.02, 0.99 * r, 0, 0, 0, D, NULL));
    FAILS_WITH(MAGPILE_OVERLAP, magpile_sim_add_particle(sim, 0.01, r + 1.99 * D, 0, 0, 0, D, NULL));
    OK(magpile_sim_step(sim, 100));
    magpile_sim_free(sim);

    return check_done("test_queries");
}
