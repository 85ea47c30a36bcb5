/* Magnetic dipoles, momentum bookkeeping and the sticky bottom through the C API. */
#include "check.h"

#define D 0.8e-3
static const double PI = 3.14159265358979323846;

/* Force on grain 2 at (x2, y2) from grain 1 at the origin, both of diameter D, no contact. */
static void pair_force(double f, double x2, double y2, double out[4], double om[2]) {
    magpile_config c;
    magpile_sim *sim;
    size_t needed;
    OK(magpile_config_empty(&c, sizeof c));
    c.force_ratio = f;
    OK(magpile_sim_create(&c, &sim));
    OK(magpile_sim_add_particle(sim, 0, 0, 0, 0, 0, D, NULL));
    OK(magpile_sim_add_particle(sim, x2, y2, 0, 0, 0, D, NULL));
    OK(magpile_sim_step(sim, 1));
    OK(magpile_sim_get_forces(sim, out, 4, &needed));
    OK(magpile_sim_get_angular_velocities(sim, om, 2, &needed));
    magpile_sim_free(sim);
}

static double magnetic_energy(double f, double x2, double y2) {
    magpile_config c;
    magpile_sim *sim;
    magpile_energies e;
    OK(magpile_config_empty(&c, sizeof c));
    c.force_ratio = f;
    OK(magpile_sim_create(&c, &sim));
    OK(magpile_sim_add_particle(sim, 0, 0, 0, 0, 0, D, NULL));
    OK(magpile_sim_add_particle(sim, x2, y2, 0, 0, 0, D, NULL));
    OK(magpile_sim_get_energies(sim, &e));
    magpile_sim_free(sim);
    return e.magnetic;
}

int main(void) {
    double f = 6.0, F[4], om[2];
    double mg = 7500 * PI * D * D * D / 6 * 9.8;
    /* Head to tail at contact: attraction f m g; side by side: repulsion f m g / 2; Newton's
     * third law exactly; no torque. The closed form in double: relative error ~1e-15. */
    pair_force(f, 0, D, F, om);
    CHECK_CLOSE(F[3], -f * mg, 1e-12 * f * mg);
    CHECK_CLOSE(F[2], 0.0, 1e-12 * f * mg);
    CHECK(F[0] == -F[2] && F[1] == -F[3]);
    CHECK(om[0] == 0.0 && om[1] == 0.0);
    pair_force(f, D, 0, F, om);
    CHECK_CLOSE(F[2], 0.5 * f * mg, 1e-12 * f * mg);
    CHECK_CLOSE(F[3], 0.0, 1e-12 * f * mg);
    /* Beyond the 6.25 D cutoff nothing; f = 0 nothing. */
    pair_force(f, 6.3 * D, 0, F, om);
    CHECK(F[2] == 0.0 && F[3] == 0.0);
    pair_force(0.0, 0, D, F, om);
    CHECK(F[2] == 0.0 && F[3] == 0.0);
    /* Force = -grad U by central differences, h = 1 nm: truncation ~(h/r)^2, rounding
     * ~1e-16 U / h ~ 1e-7 F; 1e-5 bounds both. */
    double x = 1.1 * D, y = 0.4 * D, h = 1e-9;
    pair_force(f, x, y, F, om);
    double gx = -(magnetic_energy(f, x + h, y) - magnetic_energy(f, x - h, y)) / (2 * h);
    double gy = -(magnetic_energy(f, x, y + h) - magnetic_energy(f, x, y - h)) / (2 * h);
    double scale = hypot(F[2], F[3]);
    CHECK_CLOSE(F[2], gx, 1e-5 * scale);
    CHECK_CLOSE(F[3], gy, 1e-5 * scale);

    /* Momentum with walls off: a 5 x 5 cluster colliding, rubbing, attracting. Every pair force
     * is applied with opposite signs, so total momentum changes by rounding only (< 1e-10). */
    magpile_config c;
    magpile_sim *sim;
    OK(magpile_config_empty(&c, sizeof c));
    c.force_ratio = 6.0;
    OK(magpile_sim_create(&c, &sim));
    double p0x = 0, p0y = 0, pscale = 0;
    for (int i = 0; i < 5; i++) {
        for (int j = 0; j < 5; j++) {
            double vx = 0.1 * ((i * 7 + j * 3) % 5 - 2), vy = 0.1 * ((i * 2 + j * 5) % 5 - 2);
            double d = 0.7e-3 + 0.05e-3 * ((i + 2 * j) % 5);
            double m = 7500 * PI * d * d * d / 6;
            OK(magpile_sim_add_particle(sim, i * 1.0e-3, j * 1.0e-3, vx, vy, 50.0 * (i - j), d, NULL));
            p0x += m * vx;
            p0y += m * vy;
            pscale += m * hypot(vx, vy);
        }
    }
    OK(magpile_sim_step(sim, 20000));
    double v[50], dia[25];
    size_t needed;
    OK(magpile_sim_get_velocities(sim, v, 50, &needed));
    OK(magpile_sim_get_diameters(sim, dia, 25, &needed));
    double px = 0, py = 0;
    for (int i = 0; i < 25; i++) {
        double m = 7500 * PI * dia[i] * dia[i] * dia[i] / 6;
        px += m * v[2 * i];
        py += m * v[2 * i + 1];
    }
    CHECK_CLOSE(px, p0x, 1e-10 * pscale);
    CHECK_CLOSE(py, p0y, 1e-10 * pscale);
    magpile_sim_free(sim);

    /* Sticky bottom: a grain that touches it freezes and never moves by a single bit, even when
     * another grain lands on it. */
    OK(magpile_config_empty(&c, sizeof c));
    c.gravity = 9.8;
    c.bottom_mode = MAGPILE_BOTTOM_STICKY;
    OK(magpile_sim_create(&c, &sim));
    uint64_t id;
    OK(magpile_sim_add_particle(sim, 5e-3, D / 2 + 1e-6, 0, 0, 0, D, &id));
    OK(magpile_sim_step(sim, 2000));
    double p1[2], p2[2];
    OK(magpile_sim_get_particle(sim, id, p1, NULL, NULL, NULL, NULL, NULL));
    uint64_t frozen;
    OK(magpile_sim_get_frozen_count(sim, &frozen));
    CHECK(frozen == 1);
    OK(magpile_sim_add_particle(sim, 5e-3 + 0.3 * D, 3 * D, 0, 0, 0, D, NULL));
    OK(magpile_sim_step(sim, 50000));
    OK(magpile_sim_get_particle(sim, id, p2, NULL, NULL, NULL, NULL, NULL));
    CHECK(p1[0] == p2[0] && p1[1] == p2[1]);
    magpile_sim_free(sim);

    return check_done("test_dipoles");
}
