/* Benchmark 5 of docs/peers.md: the force between two fixed vertical point dipoles (the
 * paper's Eq. 1) in magpile against LAMMPS's lj/cut/dipole/cut (reference/dipoles_lammps.txt):
 * f = 1, two mean grains (D = 0.8 mm), grain 1 at the origin and grain 2 at distance r from it
 * at angle theta from the vertical, r from 1.01 D to 6 D (all inside the 6.25 D cutoff). Also
 * checks that LAMMPS's dipole torque is the one lammps/pile.py removes in the f > 0 pile.
 *
 *   usage: peer_dipoles <reference dir> */
#include "check.h"
#include "peer_ref.h"

#define D 0.8e-3

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <reference dir>\n", argv[0]);
        return 2;
    }
    static peer_ref r;
    ref_load(&r, argv[1], "dipoles_lammps.txt");
    if (!r.found) {
        printf("lammps: no reference file dipoles_lammps.txt, compared nothing\n");
        return check_done("peer_dipoles");
    }
    CHECK(r.rows == 20);
    /* LAMMPS's moment and its Coulomb constant, for the torque check below. */
    double p = ref_param(argv[1], "dipoles_lammps.txt", "lammps_moment_p");
    double qqr2e = ref_param(argv[1], "dipoles_lammps.txt", "qqr2e");
    CHECK(p > 0 && qqr2e > 0);
    printf("benchmark 5: two dipoles, f = 1, force and torque on grain 2\n");
    printf("%6s %7s | %12s %12s %11s | %12s %12s %9s\n", "r/D", "theta", "fx lammps", "fy lammps",
           "tz lammps", "fx magpile", "fy magpile", "spin");
    for (int i = 0; i < r.rows; i++) {
        magpile_config c;
        OK(magpile_config_empty(&c, sizeof c));
        c.force_ratio = 1.0;
        magpile_sim *sim;
        OK(magpile_sim_create(&c, &sim));
        uint64_t id1, id2;
        OK(magpile_sim_add_particle(sim, 0, 0, 0, 0, 0, D, &id1));
        OK(magpile_sim_add_particle(sim, r.v[i][2], r.v[i][3], 0, 0, 0, D, &id2));
        OK(magpile_sim_step(sim, 1));
        double f[4], om[2];
        uint64_t ids[2];
        size_t needed;
        OK(magpile_sim_get_forces(sim, f, 4, &needed));
        OK(magpile_sim_get_angular_velocities(sim, om, 2, &needed));
        OK(magpile_sim_get_ids(sim, ids, 2, &needed));
        int k = ids[0] == id2 ? 0 : 1;
        double fx = f[2 * k], fy = f[2 * k + 1];
        printf("%6.2f %7.2f | %12.5e %12.5e %11.3e | %12.5e %12.5e %9.1e\n", r.v[i][0], r.v[i][1],
               r.v[i][4], r.v[i][5], r.v[i][6], fx, fy, om[k]);
        /* The same algebra in both codes (LAMMPS's electric moment was scaled by
         * sqrt((mu0/4pi) / qqr2e) with LAMMPS's own qqr2e, which cancels exactly): equal to
         * rounding, 1e-9 of the force's size. */
        double scale = hypot(r.v[i][4], r.v[i][5]);
        CHECK_CLOSE(fx, r.v[i][4], 1e-9 * scale);
        CHECK_CLOSE(fy, r.v[i][5], 1e-9 * scale);
        /* magpile's dipoles exert no torque (the paper decouples moment and rotation);
         * LAMMPS's do (printed: up to 3.6e-9 N m at contact, the size of a contact's friction
         * torque mu F_n R ~ 4e-9 N m, so a LAMMPS pile at f > 0 would spin its grains). */
        CHECK(om[0] == 0.0 && om[1] == 0.0);
        /* The f > 0 LAMMPS pile (lammps/pile.py) removes LAMMPS's dipole torque by subtracting
         * -3 qqr2e p_i p_j dx dy / r^5 (dx, dy = x_i - x_j) from every grain of every pair
         * within the cutoff. That is right only if it is LAMMPS's torque: here it must equal
         * the torque LAMMPS wrote, to rounding (1e-9 of the pair's torque scale 3 qqr2e p^2/r^3;
         * a sign or factor error would be off by the whole scale). */
        double x2 = r.v[i][2], y2 = r.v[i][3], r2 = x2 * x2 + y2 * y2;
        double tz = -3.0 * qqr2e * p * p * x2 * y2 / (r2 * r2 * sqrt(r2));
        CHECK_CLOSE(tz, r.v[i][6], 1e-9 * 3.0 * qqr2e * p * p / (r2 * sqrt(r2)));
        magpile_sim_free(sim);
    }
    return check_done("peer_dipoles");
}
