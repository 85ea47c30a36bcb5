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
    OK(magpile_config_empty(&c));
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

/* Tolerances per peer for the head-on collisions (contact steps, restitution), with the model
 * difference that sets them: */
typedef struct {
    const char *peer;
    long steps_tol;
    double e_tol;
} tolerance;

static const tolerance HEAD_ON[] = {
    /* LAMMPS pair granular "hertz" + "damping viscoelastic" + limit_damping is magpile's law
     * exactly (kn = 4/3 E*, eta = 2 E* A / m*). The integrators differ only in the velocity the
     * damping force sees: LAMMPS's velocity Verlet uses the half-step v(t - dt/2), magpile the
     * O(dt^2) estimate of v(t). The end of contact may move by one step; the restitution
     * difference grows with the step size relative to the contact (measured 2.2e-4 at 40 steps
     * per contact, 2.0e-3 at 19 steps: about (dt/t_c)^3), so 3e-3 bounds it at >= 19 steps. The
     * LAMMPS wall (fix wall/gran) has no limit_damping: its damped force may pull at the end of
     * a contact; that changes the restitution by the same order (measured at most 1.5e-3), so
     * the wall rows keep the same tolerance. */
    {"lammps", 1, 3e-3},
};

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <reference dir>\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1];
    static peer_ref r;

    /* The damping constant the peers were given is magpile's: same ODE, solved twice. */
    magpile_config c;
    OK(magpile_config_empty(&c));
    ref_load(&r, dir, "collisions_lammps.txt");
    CHECK(r.found);
    double a_ref = ref_param(dir, "collisions_lammps.txt", "A");
    CHECK_CLOSE(a_ref, c.damping_constant, 1e-6 * c.damping_constant);

    printf("benchmark 1: head-on collisions (D = 0.8 mm, dt = 5 us)\n");
    printf("%-9s %-5s %6s | %8s %11s | %8s %11s\n", "peer", "kind", "v", "steps", "e", "magpile",
           "e magpile");
    for (size_t p = 0; p < sizeof HEAD_ON / sizeof HEAD_ON[0]; p++) {
        char name[64];
        snprintf(name, sizeof name, "collisions_%s.txt", HEAD_ON[p].peer);
        ref_load(&r, dir, name);
        if (!r.found) {
            printf("%s: no reference file %s, skipped\n", HEAD_ON[p].peer, name);
            continue;
        }
        CHECK(r.rows == 10);
        for (int i = 0; i < r.rows; i++) {
            int wall = strcmp(r.kind[i], "wall") == 0;
            double v = r.v[i][1];
            outcome o = collide(v, wall, 0.0, 0);
            printf("%-9s %-5s %6.2f | %8.0f %11.6f | %8ld %11.6f\n", HEAD_ON[p].peer, r.kind[i], v,
                   r.v[i][2], r.v[i][3], o.steps, o.restitution);
            CHECK(labs(o.steps - (long)r.v[i][2]) <= HEAD_ON[p].steps_tol);
            CHECK_CLOSE(o.restitution, r.v[i][3], HEAD_ON[p].e_tol);
        }
    }

    printf("benchmark 2: oblique wall impacts, vn = 0.5 m/s, mu_wall = 0.7, gamma_t = 0.02 kg/s\n");
    printf("%-9s %6s | %10s %11s | %10s %11s\n", "peer", "vt", "vt'/vt", "omega R/vt", "magpile",
           "magpile");
    const char *obl[] = {"lammps"};
    for (size_t p = 0; p < sizeof obl / sizeof obl[0]; p++) {
        char name[64];
        snprintf(name, sizeof name, "oblique_%s.txt", obl[p]);
        ref_load(&r, dir, name);
        if (!r.found) {
            printf("%s: no reference file %s, skipped\n", obl[p], name);
            continue;
        }
        for (int i = 0; i < r.rows; i++) {
            double vt = r.v[i][2];
            outcome o = collide(0.5, 1, vt, 1);
            double ref_vt = r.v[i][5] / vt, ref_w = r.v[i][6] * D / 2 / vt;
            double mag_vt = o.vt_after / vt, mag_w = o.omega_after * D / 2 / vt;
            printf("%-9s %6.2f | %10.6f %11.6f | %10.6f %11.6f\n", obl[p], vt, ref_vt, ref_w,
                   mag_vt, mag_w);
            /* Both codes move the grain with the same impulses; the tangential one obeys
             * dvt = (2/5) R domega exactly in both (torque = R F_t): a consistency check of the
             * reference itself. */
            CHECK_CLOSE(1.0 - ref_vt, 0.4 * ref_w, 1e-9);
            CHECK_CLOSE(1.0 - mag_vt, 0.4 * mag_w, 1e-9);
            if (vt >= 3.0) {
                /* Gross sliding (mu (1+e) vn < (2/7) vt): the tangential impulse is mu times the
                 * normal one. magpile's Coulomb limit uses the clipped force, so it holds to
                 * rounding of the integration (1e-5). LAMMPS's wall limits friction by
                 * mu |F_n| of the unclipped force, so the pulling tail at the end of contact
                 * adds friction while it takes normal impulse away: measured +1.44e-3 of the
                 * impulse (the same tail lowers its restitution, benchmark 1); 2e-3 bounds it,
                 * and it is the whole of the difference between the two codes here. */
                double mu = 0.7, vn = 0.5;
                CHECK_CLOSE((1.0 - mag_vt) * vt / (mu * (1 + o.restitution) * vn), 1.0, 1e-5);
                CHECK_CLOSE((1.0 - ref_vt) * vt / (mu * (1 + r.v[i][4]) * vn), 1.0, 2e-3);
                CHECK_CLOSE((1.0 - mag_vt) / (1.0 - ref_vt), 1.0, 2e-3);
            } else {
                /* Rolling regime: the slip relaxes at lambda = 3.5 gamma_t / m = 3.5e4 /s, so
                 * e^(-lambda t_c) ~ 1 % of it survives the 145 us contact, and how much depends
                 * on the damping's history: constant gamma_t in magpile, gamma_t proportional to
                 * the contact radius a in LAMMPS (equal at the largest overlap). 1 % of vt in
                 * vt' and 2 % in omega R (2.5 times the same impulse) bound that. */
                CHECK_CLOSE(mag_vt, ref_vt, 0.01);
                CHECK_CLOSE(mag_w, ref_w, 0.02);
            }
        }
    }
    return check_done("peer_collisions");
}
