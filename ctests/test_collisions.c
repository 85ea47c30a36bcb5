/* Binary collisions through the C API, against analytic Hertz results.
 * Mean grain D = 0.8 mm, rho = 7500 kg/m^3: m = rho*pi*D^3/6.
 * Grain-grain: E* = E/(2(1-nu^2)), R* = D/4, m* = m/2. Grain-wall (same material): R* = D/2, m* = m.
 * Hertz: k = (4/3) E* sqrt(R*), delta_max = (5 m* v^2 / (4 k))^(2/5), t = 2.9432755 delta_max / v. */
#include "check.h"

#define D 0.8e-3
static const double PI = 3.14159265358979323846;

static double hertz_time(double e_star, double r_star, double m_star, double v) {
    double k = 4.0 / 3.0 * e_star * sqrt(r_star);
    double dmax = pow(1.25 * m_star * v * v / k, 0.4);
    return 2.9432755 * dmax / v;
}

typedef struct {
    double duration, restitution, vt_after, omega_after;
} outcome;

/* Grain 1 at the origin moving +x at v/2, grain 2 moving -x at v/2; or (wall != 0) one grain
 * moving into the left wall at v with tangential speed vt. Counts steps with a contact. */
static outcome collide(magpile_config c, double v, int wall, double vt) {
    magpile_sim *sim;
    c.left_wall = wall;
    OK(magpile_sim_create(&c, &sim));
    double dt = c.time_step;
    if (wall) {
        OK(magpile_sim_add_particle(sim, D / 2 + 2.5 * v * dt, 0, -v, vt, 0, D, NULL));
    } else {
        OK(magpile_sim_add_particle(sim, 0, 0, v / 2, 0, 0, D, NULL));
        OK(magpile_sim_add_particle(sim, D + 2.5 * v * dt, 0, -v / 2, 0, 0, D, NULL));
    }
    long in_contact = 0;
    int touched = 0;
    for (long i = 0; i < 200000; i++) {
        size_t nc;
        OK(magpile_sim_step(sim, 1));
        OK(magpile_sim_get_contacts(sim, NULL, 0, &nc));
        if (nc > 0) {
            in_contact++;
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
    outcome o;
    o.duration = in_contact * dt;
    o.restitution = wall ? vel[0] / v : (vel[2] - vel[0]) / v;
    o.vt_after = vel[1];
    o.omega_after = om[0];
    magpile_sim_free(sim);
    return o;
}

int main(void) {
    magpile_config elastic;
    OK(magpile_config_empty(&elastic, sizeof elastic));
    elastic.calibrate_damping = 0;
    elastic.damping_constant = 0.0;
    elastic.friction_particle = 0.0;
    elastic.friction_wall = 0.0;
    double e_star = elastic.youngs_modulus / (2 * (1 - elastic.poisson_ratio * elastic.poisson_ratio));
    double m = elastic.density * PI * D * D * D / 6;
    double speeds[] = {0.01, 0.1, 0.5, 1.0, 2.0};
    for (int i = 0; i < 5; i++) {
        double v = speeds[i];
        /* Contact counted in whole steps that can start and end anywhere inside a step:
         * within 2 steps of the analytic time. Elastic: speed kept to 1e-3 (2nd-order
         * integrator at 20-55 steps per contact). */
        outcome o = collide(elastic, v, 0, 0);
        CHECK_CLOSE(o.duration, hertz_time(e_star, D / 4, m / 2, v), 2 * elastic.time_step);
        CHECK_CLOSE(o.restitution, 1.0, 1e-3);
        o = collide(elastic, v, 1, 0);
        CHECK_CLOSE(o.duration, hertz_time(e_star, D / 2, m, v), 2 * elastic.time_step);
        CHECK_CLOSE(o.restitution, 1.0, 1e-3);
    }

    /* Default damping: restitution 0.86 at 0.5 m/s (leap-frog at 25 steps per contact
     * measured 0.8587 against the RK4-calibrated 0.86; 0.005 bounds it), falling with speed. */
    magpile_config damped;
    OK(magpile_config_empty(&damped, sizeof damped));
    CHECK_CLOSE(collide(damped, 0.5, 0, 0).restitution, 0.86, 0.005);
    double last = 1.0;
    for (int i = 0; i < 5; i++) {
        double e = collide(damped, speeds[i], 0, 0).restitution;
        CHECK(e < last);
        last = e;
    }
    /* The calibration function returns the A the library uses by default (the config holds
     * 0 while calibrate_damping is 1: the simulation tells the A in use). */
    double a, a_used;
    magpile_sim *probe = NULL;
    OK(magpile_sim_create(&damped, &probe));
    OK(magpile_sim_get_damping_constant(probe, &a_used));
    magpile_sim_free(probe);
    OK(magpile_contact_damping_for_restitution(0.86, 0.5, D, 7500, 1.5e7, 0.3, &a));
    CHECK_CLOSE(a, a_used, 1e-12 * a);
    FAILS_WITH(MAGPILE_INVALID_ARGUMENT,
               magpile_contact_damping_for_restitution(1.5, 0.5, D, 7500, 1.5e7, 0.3, &a));
    double e_check;
    OK(magpile_contact_restitution(4.0 / 3.0 * e_star * sqrt(D / 4), m / 2, a_used, 0.5,
                           &e_check));
    CHECK_CLOSE(e_check, 0.86, 1e-6);

    /* Oblique impact on the wall in the rolling regime: the sliding-only law brings the slip to
     * zero during contact and the sphere leaves rolling with vt' = 5/7 vt. gamma_t = 0.2 kg/s at
     * dt = 0.5 us makes the residual slip e^-35 of the initial one: 5/7 to 1e-3. */
    magpile_config fine = damped;
    fine.time_step = 5e-7;
    fine.tangential_viscosity = 0.2;
    outcome o = collide(fine, 0.5, 1, 0.05);
    CHECK_CLOSE(o.vt_after / 0.05, 5.0 / 7.0, 1e-3);
    CHECK_CLOSE(o.omega_after * D / 2, o.vt_after, 1e-3 * 0.05);
    /* Gross sliding: tangential impulse = mu times the normal one, to rounding. */
    o = collide(damped, 0.5, 1, 5.0);
    double dvt = 0.7 * (1 + o.restitution) * 0.5;
    CHECK_CLOSE(5.0 - o.vt_after, dvt, 1e-9 * dvt);
    CHECK_CLOSE(o.omega_after * D / 2, 2.5 * dvt, 1e-9 * dvt);

    return check_done("test_collisions");
}
