/* Benchmark 3 of docs/peers.md: a static pile. 120 grains fall from a grid onto a base of 51
 * grains (frozen on magpile's sticky bottom; never integrated in the peers) beside the left
 * wall and settle for 1 s. The four initial configurations are committed
 * (reference/static_initial_<k>.txt); the peers' final states are
 * reference/static_<peer>_<k>.txt (LAMMPS, LIGGGHTS, YADE).
 * Both final states go through the same statistics here: the dynamics is chaotic, so grain
 * positions cannot be compared one by one, only the distributions.
 *
 *   usage: peer_static <reference dir> */
#include "check.h"
#include "peer_ref.h"

#define NCONF 4
#define NSTEPS 200000
#define MAXG 256

typedef struct {
    double ycm, runout, coordination, force, wall_contacts, lost, speed;
} stats;
#define NQ 7

static const char *NAMES[] = {"centre of mass height (mm)", "runout max(x+r) (mm)",
                              "contacts per grain",         "mean normal force (uN)",
                              "grains on the left wall",    "grains off the base's end",
                              "max speed on the pile (m/s)"};

/* Statistics of the mobile grains (base[i] == 0) still on the pile (y > 0; the others rolled
 * off the base's end: counted, LAMMPS dropped them with the box). Normal force from the overlap
 * by the static Hertz law k delta^1.5, the same for both codes (damping is nil at rest). */
static stats measure(int n, const double *x, const double *y, const double *r, const int *base,
                     const double *vx, const double *vy) {
    stats s = {0, 0, 0, 0, 0, 120, 0};
    double e_star = 1.5e7 / (2 * (1 - 0.09));
    int mobile = 0, contacts = 0;
    for (int i = 0; i < n; i++) {
        if (base[i] || y[i] < 0) continue;
        mobile++;
        s.lost -= 1;
        s.ycm += y[i];
        if (x[i] + r[i] > s.runout) s.runout = x[i] + r[i];
        if (x[i] < r[i]) s.wall_contacts += 1;
        double v = hypot(vx[i], vy[i]);
        if (v > s.speed) s.speed = v;
        for (int j = 0; j < n; j++) {
            if (j == i || y[j] < 0) continue;
            double d = hypot(x[j] - x[i], y[j] - y[i]);
            double overlap = r[i] + r[j] - d;
            if (overlap <= 0) continue;
            s.coordination += 1;
            /* each mobile-mobile contact is seen twice, each mobile-base contact once: count
             * forces per contact */
            if (!base[j] && j < i) continue;
            double reff = r[i] * r[j] / (r[i] + r[j]);
            s.force += 4.0 / 3.0 * e_star * sqrt(reff) * pow(overlap, 1.5);
            contacts++;
        }
    }
    s.ycm = s.ycm / mobile * 1e3;
    s.runout *= 1e3;
    s.coordination /= mobile;
    s.force = contacts ? s.force / contacts * 1e6 : 0;
    return s;
}

static double field(const stats *s, int k) {
    const double *p = &s->ycm;
    return p[k];
}

/* Runs magpile on one initial configuration for 1 s: the benchmark's world (set (a)
 * materials, left wall, sticky bottom 51 grains long, no insertion, no removal), with slip
 * damping gamma_t (kg/s; 0 keeps the default). Returns the final state's statistics and sets
 * base[i] from the file. */
static stats run_magpile(const peer_ref *init, double gamma_t, int *base) {
    static double x[MAXG], y[MAXG], r[MAXG], vx[MAXG], vy[MAXG];
    int n = init->rows;
    magpile_config c;
    OK(magpile_config_empty(&c, sizeof c));
    c.gravity = 9.8;
    c.left_wall = 1;
    c.bottom_mode = MAGPILE_BOTTOM_STICKY;
    c.bottom_length_diameters = 51.0; /* 40.8 mm: the base's length */
    if (gamma_t > 0) c.tangential_viscosity = gamma_t;
    magpile_sim *sim;
    OK(magpile_sim_create(&c, &sim));
    for (int i = 0; i < n; i++) {
        base[i] = (int)init->v[i][3];
        OK(magpile_sim_add_particle(sim, init->v[i][0], init->v[i][1], 0, 0, 0, init->v[i][2],
                                    NULL));
    }
    OK(magpile_sim_step(sim, NSTEPS));
    uint64_t count, frozen;
    OK(magpile_sim_get_particle_count(sim, &count));
    OK(magpile_sim_get_frozen_count(sim, &frozen));
    /* The base is frozen at once; no falling grain reaches the bottom through it. */
    CHECK(count == (uint64_t)n);
    CHECK(frozen == 51);
    static double pos[2 * MAXG], vel[2 * MAXG], dia[MAXG];
    static uint64_t ids[MAXG];
    size_t needed;
    OK(magpile_sim_get_positions(sim, pos, 2 * MAXG, &needed));
    OK(magpile_sim_get_velocities(sim, vel, 2 * MAXG, &needed));
    OK(magpile_sim_get_diameters(sim, dia, MAXG, &needed));
    OK(magpile_sim_get_ids(sim, ids, MAXG, &needed));
    /* ids are handed out in insertion order; order the arrays by id. */
    uint64_t id0 = ids[0];
    for (int i = 0; i < n; i++)
        if (ids[i] < id0) id0 = ids[i];
    for (int i = 0; i < n; i++) {
        int j = (int)(ids[i] - id0);
        x[j] = pos[2 * i];
        y[j] = pos[2 * i + 1];
        vx[j] = vel[2 * i];
        vy[j] = vel[2 * i + 1];
        r[j] = dia[i] / 2;
    }
    magpile_sim_free(sim);
    return measure(n, x, y, r, base, vx, vy);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <reference dir>\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1];
    static peer_ref init, ref;
    static int base[MAXG];
    static double x[MAXG], y[MAXG], r[MAXG], vx[MAXG], vy[MAXG];
    stats mag[NCONF], mag_weak[NCONF];
    for (int k = 0; k < NCONF; k++) {
        char name[64];
        snprintf(name, sizeof name, "static_initial_%d.txt", k);
        ref_load(&init, dir, name);
        CHECK(init.found);
        if (!init.found) return check_done("peer_static");
        CHECK(init.rows == 171 && init.rows <= MAXG);
        mag[k] = run_magpile(&init, 0.0, base);
        /* The slip damping LAMMPS's linear_nohistory has at a resting contact of this benchmark
         * (x fitted to the 0.5 m/s impact overlap: 8 times weaker at a contact pressed by five
         * grain weights, ctests/peers/run_peers.py lammps_xgt_static). */
        mag_weak[k] = run_magpile(&init, 0.02 / 8, base);
    }
    /* Why magpile's heaps still move at 1 s when the peers' are at rest (docs/peers.md,
     * benchmark 3; examples/static_creep.rs): with sliding friction only, a contact that carries
     * a tangential force F_t must slip at F_t/gamma_t, so a heap creeps until its grains rest on
     * normal forces alone, and the creep takes longer the larger gamma_t. With magpile's
     * gamma_t = 0.02 kg/s the four heaps come to rest between 1.5 and 3 s; with the 8 times
     * weaker slip damping LAMMPS has at resting contacts, every one is at rest (below 1 nm/s;
     * the peers reach 1e-13 m/s) at 1 s, as LAMMPS's are. */
    printf("magpile, gamma_t = 0.0025 kg/s (LAMMPS's slip damping at rest): max speed at 1 s:");
    for (int k = 0; k < NCONF; k++) {
        printf(" %.2g", mag_weak[k].speed);
        CHECK(mag_weak[k].speed < 1e-9);
    }
    printf(" m/s\n");

    const char *peers[] = {"lammps", "liggghts", "yade"};
    for (size_t p = 0; p < sizeof peers / sizeof peers[0]; p++) {
        stats ps[NCONF];
        int have = 1;
        for (int k = 0; k < NCONF && have; k++) {
            char name[64];
            snprintf(name, sizeof name, "static_initial_%d.txt", k);
            ref_load(&init, dir, name);
            snprintf(name, sizeof name, "static_%s_%d.txt", peers[p], k);
            ref_load(&ref, dir, name);
            if (!ref.found) {
                have = 0;
                break;
            }
            /* Rows are (id from 1, x, y, r, vx, vy) of the grains left in the peer's box. */
            static int pbase[MAXG];
            int m = 0;
            for (int i = 0; i < ref.rows && m < MAXG; i++, m++) {
                int id = (int)ref.v[i][0];
                CHECK(id >= 1 && id <= init.rows);
                pbase[m] = (int)init.v[id - 1][3];
                x[m] = ref.v[i][1];
                y[m] = ref.v[i][2];
                r[m] = ref.v[i][3];
                vx[m] = ref.v[i][4];
                vy[m] = ref.v[i][5];
            }
            ps[k] = measure(m, x, y, r, pbase, vx, vy);
        }
        if (!have) {
            printf("%s: no reference files static_%s_<k>.txt, skipped\n", peers[p], peers[p]);
            continue;
        }
        printf("benchmark 3: static pile, %d configurations of 120 grains on a 51-grain base, 1 s\n",
               NCONF);
        printf("%-28s | %-22s | %s mean +- se\n", "quantity", "magpile mean +- se", peers[p]);
        for (int q = 0; q < NQ; q++) {
            double mm = 0, ml = 0, vm = 0, vl = 0;
            for (int k = 0; k < NCONF; k++) {
                mm += field(&mag[k], q) / NCONF;
                ml += field(&ps[k], q) / NCONF;
            }
            for (int k = 0; k < NCONF; k++) {
                vm += pow(field(&mag[k], q) - mm, 2) / (NCONF - 1);
                vl += pow(field(&ps[k], q) - ml, 2) / (NCONF - 1);
            }
            double sm = sqrt(vm / NCONF), sl = sqrt(vl / NCONF);
            printf("%-28s | %10.4g +- %-8.2g | %10.4g +- %-8.2g\n", NAMES[q], mm, sm, ml, sl);
            if (q == NQ - 1) {
                /* Both (nearly) at rest. magpile's heaps still creep at up to ~5e-4 m/s after
                 * 1 s where the peers' are still to 1e-12: its slip damping at resting contacts
                 * is 8 times LAMMPS's, so the creep lasts longer (checked above with LAMMPS's
                 * value; docs/peers.md, benchmark 3). 1e-3 m/s, 1 % of the fall speed over one
                 * diameter, bounds "nearly at rest" here. */
                CHECK(mm < 1e-3);
                CHECK(ml < 1e-3);
                continue;
            }
            /* Same elastic law and walls; the codes differ only in dynamic terms (LAMMPS: slip
             * damping proportional to the contact radius instead of constant, one damping eta
             * for all sizes; LIGGGHTS: also a different normal damping and a 4x weaker slip
             * damping), which decide which of the many static states is reached. The means
             * must agree within three standard errors of their difference (4 configurations
             * each). */
            if (strcmp(peers[p], "yade") == 0 && (q == 2 || q == 5)) {
                /* YADE's Mindlin tangential spring is static friction, which magpile's sliding
                 * law lacks (there every tangential load slips, slowly). Static friction holds
                 * looser packings (frictional discs can be stable down to 3 contacts per grain,
                 * sliding-only ones creep towards more) and stops grains rolling along the
                 * base: both must come out lower in YADE, not equal (measured 3.26 against
                 * 3.52 contacts, 1.5 against 4.5 grains off the end). */
                CHECK(ml < mm);
                continue;
            }
            CHECK(fabs(mm - ml) <= 3 * sqrt(sm * sm + sl * sl) + 1e-12);
        }
    }
    return check_done("peer_static");
}
