/* Benchmarks 1 and 2 of docs/peers.md: binary collisions in magpile against the committed
 * results of the peers (ctests/peers/reference/{collisions,oblique}_<peer>.txt).
 *
 *   usage: peer_collisions <reference dir>
 *
 * Every collision starts exactly as in the peers' scripts: grain 1 at x = 0 moving +v/2 and
 * grain 2 at x = D + 2.5 v dt moving -v/2, or one grain at x = D/2 + 2.5 v dt moving -v (and
 * +vt along the wall) into the wall at x = 0. D = 0.8 mm, dt = 5 us. The contact duration is
 * counted, as in run_peers.py, as the number of force evaluations that saw an overlap. */
#include "check.h"
#include "peer_ref.h"

#define D 0.8e-3

typedef struct {
    long steps;
    double restitution, vt_after, omega_after;
} outcome;

static outcome collide(double v, int wall, double vt, int friction) {
    magpile_config c;
    OK(magpile_config_empty(&c, sizeof c));
    c.left_wall = wall;
    if (!friction) c.friction_particle = c.friction_wall = 0.0;
    magpile_sim *sim;
    OK(magpile_sim_create(&c, &sim));
    double dt = c.time_step;
    if (wall) {
        OK(magpile_sim_add_particle(sim, D / 2 + 2.5 * v * dt, 0, -v, vt, 0, D, NULL));
    } else {
        OK(magpile_sim_add_particle(sim, 0, 0, v / 2, 0, 0, D, NULL));
        OK(magpile_sim_add_particle(sim, D + 2.5 * v * dt, 0, -v / 2, 0, 0, D, NULL));
    }
    outcome o = {0, 0, 0, 0};
    int touched = 0;
    for (long i = 0; i < 100000; i++) {
        size_t nc;
        OK(magpile_sim_step(sim, 1));
        OK(magpile_sim_get_contacts(sim, NULL, 0, &nc));
        if (nc > 0) {
            o.steps++;
            touched = 1;
        } else if (touched) {
            break;
        }
    }
    CHECK(touched);
    OK(magpile_sim_step(sim, 2));
    double vel[4], om[2];
    size_t needed;
    OK(magpile_sim_get_velocities(sim, vel, 4, &needed));
    OK(magpile_sim_get_angular_velocities(sim, om, 2, &needed));
    o.restitution = wall ? vel[0] / v : (vel[2] - vel[0]) / v;
    o.vt_after = vel[1];
    o.omega_after = om[0];
    magpile_sim_free(sim);
    return o;
}

static const char *PEERS[] = {"lammps", "liggghts", "yade"};
#define NPEERS (sizeof PEERS / sizeof PEERS[0])

static const double HERTZ_WALL_HALF_RADIUS = 1.148698354997035; /* 2^(1/5) */

static void head_on(const char *dir, const char *peer) {
    static peer_ref r;
    char name[64];
    snprintf(name, sizeof name, "collisions_%s.txt", peer);
    ref_load(&r, dir, name);
    if (!r.found) {
        printf("%s: no reference file %s, skipped\n", peer, name);
        return;
    }
    CHECK(r.rows == 10);
    double e_min = 1, e_max = 0;
    for (int i = 0; i < r.rows; i++) {
        int wall = strcmp(r.kind[i], "wall") == 0;
        double v = r.v[i][1];
        long ref_steps = (long)r.v[i][2];
        double ref_e = r.v[i][3];
        outcome o = collide(v, wall, 0.0, 0);
        printf("%-9s %-5s %5.2f | %6ld %9.6f | %6ld %9.6f\n", peer, r.kind[i], v, ref_steps, ref_e,
               o.steps, o.restitution);
        if (ref_e < e_min) e_min = ref_e;
        if (ref_e > e_max) e_max = ref_e;
        if (strcmp(peer, "lammps") == 0) {
            /* pair granular "hertz" + "damping viscoelastic" + limit_damping is magpile's law
             * exactly (kn = 4/3 E*, eta = 2 E* A / m*). The integrators differ only in the
             * velocity the damping force sees: velocity Verlet uses the half-step v(t - dt/2),
             * magpile the O(dt^2) estimate of v(t). The end of contact may move by one step;
             * the restitution difference grows with the step relative to the contact (measured
             * 2.2e-4 at 40 steps per contact, 2.0e-3 at 19 steps, about (dt/t_c)^3), so 3e-3
             * bounds it at >= 19 steps. The LAMMPS wall (fix wall/gran) has no limit_damping:
             * its force may pull at the end of a contact, which moves the restitution by the
             * same order (measured at most 1.5e-3), so the wall rows keep the tolerance. */
            CHECK(labs(o.steps - ref_steps) <= 1);
            CHECK_CLOSE(o.restitution, ref_e, 3e-3);
        } else {
            /* LIGGGHTS's hertz and YADE's Hertz-Mindlin have magpile's elastic law (same E*,
             * R*, m*) but a damping c sqrt(m* k_n) ~ delta^(1/4) instead of Kuwabara-Kono's
             * delta^(1/2): it changes only the restitution phase, by less than one step at
             * e ~ 0.86 (measured <= 1). YADE's wall contact uses R* = R/2 (the wall counts as a
             * sphere of the grain's radius), and the Hertz time scales as R*^(-1/5): its wall
             * contacts last 2^(1/5) times magpile's, to a step. */
            double expect = (double)o.steps;
            if (wall && strcmp(peer, "yade") == 0) expect *= HERTZ_WALL_HALF_RADIUS;
            CHECK(fabs(ref_steps - expect) <= 1.0 + 1e-9);
            if (!wall && v == 0.5) {
                /* Their damping is derived from the typed restitution (0.86, magpile's value at
                 * this calibration point, two mean grains at 0.5 m/s), so only here can the
                 * restitutions agree: each misses 0.86 by its integration error at 25 steps per
                 * contact (measured magpile -1.3e-3, LIGGGHTS +3.2e-3, YADE -0.9e-3). */
                CHECK_CLOSE(o.restitution, ref_e, 5e-3);
            }
        }
    }
    if (strcmp(peer, "lammps") != 0) {
        /* The peer's restitution does not depend on speed (its model is built for that),
         * magpile's falls with v^(1/5) (checked in ctests/test_collisions.c). The spread of the
         * peer's values is its integration error only: measured < 1e-3. */
        CHECK(e_max - e_min < 1e-3);
    }
}

static void oblique(const char *dir, const char *peer) {
    static peer_ref r;
    char name[64];
    snprintf(name, sizeof name, "oblique_%s.txt", peer);
    ref_load(&r, dir, name);
    if (!r.found) {
        printf("%s: no reference file %s, skipped\n", peer, name);
        return;
    }
    CHECK(r.rows == 8);
    const double mu = 0.7, vn = 0.5;
    for (int i = 0; i < r.rows; i++) {
        double vt = r.v[i][2];
        outcome o = collide(vn, 1, vt, 1);
        double ref_vt = r.v[i][5] / vt, ref_w = r.v[i][6] * D / 2 / vt;
        double mag_vt = o.vt_after / vt, mag_w = o.omega_after * D / 2 / vt;
        printf("%-9s %5.2f | %9.6f %9.6f | %9.6f %9.6f\n", peer, vt, ref_vt, ref_w, mag_vt, mag_w);
        /* magpile and LAMMPS apply the friction at the lever arm R on a wall, so the tangential
         * impulse obeys dvt = (2/5) R domega exactly (a consistency check of the reference);
         * LIGGGHTS and YADE use the distance to the contact point R - delta (2-4 % shorter). */
        CHECK_CLOSE(1.0 - mag_vt, 0.4 * mag_w, 1e-9);
        if (strcmp(peer, "lammps") == 0) CHECK_CLOSE(1.0 - ref_vt, 0.4 * ref_w, 1e-9);
        /* LIGGGHTS's no_history slip damping 2 sqrt(5/6) |beta| sqrt(8 G* a m*) is only
         * ~0.0045 kg/s at the largest overlap (a = sqrt(R delta) = 98 um, G* = 1.7 MPa,
         * beta = -0.048 for e = 0.86): it reaches mu F_n (~0.018 N at the peak) only for slips
         * above ~4 m/s, so only its vt = 5 m/s row slides throughout. */
        double sliding_from = strcmp(peer, "liggghts") == 0 ? 5.0 : 3.0;
        if (vt >= sliding_from) {
            /* Gross sliding (mu (1+e) vn < (2/7) vt): the tangential impulse is mu times the
             * normal one, whatever the slip law. magpile limits friction by mu times the
             * clipped force: it holds to the integration's rounding (1e-5). The peers hold it to
             * 2e-3: LAMMPS's wall limits friction by mu |F_n| of the unclipped force, so the
             * pulling tail at the end of contact adds friction while it takes normal impulse
             * away (measured +1.44e-3); LIGGGHTS and YADE measured < 1e-4. This also checks
             * that every peer used mu_wall = 0.7, not the grains' 0.5 (YADE mixes to the
             * smaller value unless told per pair). */
            CHECK_CLOSE((1.0 - mag_vt) * vt / (mu * (1 + o.restitution) * vn), 1.0, 1e-5);
            CHECK_CLOSE((1.0 - ref_vt) * vt / (mu * (1 + r.v[i][4]) * vn), 1.0, 2e-3);
        } else if (strcmp(peer, "lammps") == 0) {
            /* Rolling regime: the slip relaxes at lambda = 3.5 gamma_t / m = 3.5e4 /s, so
             * e^(-lambda t_c) ~ 1 % of it survives the 145 us contact, and how much depends on
             * the damping's history: constant gamma_t in magpile, gamma_t proportional to the
             * contact radius in LAMMPS (equal at the largest overlap). 1 % of vt in vt' and 2 %
             * in omega R (2.5 times the same impulse) bound that. LIGGGHTS's no_history damping
             * (from e and G*) and YADE's Mindlin spring are other slip laws: printed, not
             * compared (docs/peers.md). */
            CHECK_CLOSE(mag_vt, ref_vt, 0.01);
            CHECK_CLOSE(mag_w, ref_w, 0.02);
        }
    }
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <reference dir>\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1];

    /* The damping constant LAMMPS was given is magpile's: the same ODE, solved twice. */
    magpile_config c;
    OK(magpile_config_empty(&c, sizeof c));
    magpile_sim *probe = NULL; /* the config holds 0 while calibrating: the simulation's A */
    double a_used = 0;
    OK(magpile_sim_create(&c, &probe));
    OK(magpile_sim_get_damping_constant(probe, &a_used));
    magpile_sim_free(probe);
    double a_ref = ref_param(dir, "collisions_lammps.txt", "A");
    CHECK_CLOSE(a_ref, a_used, 1e-6 * a_used);

    printf("benchmark 1: head-on collisions (D = 0.8 mm, dt = 5 us)\n");
    printf("%-9s %-5s %5s | %6s %9s | %6s %9s\n", "peer", "kind", "v", "steps", "e", "magpile",
           "e magpile");
    for (size_t p = 0; p < NPEERS; p++) head_on(dir, PEERS[p]);

    printf("benchmark 2: oblique wall impacts, vn = 0.5 m/s, mu_wall = 0.7, gamma_t = 0.02 kg/s\n");
    printf("%-9s %5s | %9s %9s | %9s %9s\n", "peer", "vt", "vt'/vt", "wR/vt", "magpile", "magpile");
    for (size_t p = 0; p < NPEERS; p++) oblique(dir, PEERS[p]);
    return check_done("peer_collisions");
}
