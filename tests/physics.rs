//! Physics of the engine, checked against analytic results through the public Rust API.
//!
//! Mean grain: D̄ = 0.8 mm, m = ρπD̄³/6 = 2.0106e-6 kg. Grain–grain contact: E* = E/(2(1−ν²)),
//! R* = D̄/4, m* = m/2; grain–wall contact: E* = E/(2(1−ν²)) too (same material), R* = D̄/2, m* = m.
//! The Hertz contact of two mean grains at 0.5 m/s lasts ≈ 1.24e-4 s ≈ 25 steps of 5 µs.

use magpile::interactions::hertz;
use magpile::{BottomMode, Config, DipoleUpdate, Error, ParticleSpec, World};

const D: f64 = 0.8e-3;

fn grain(x: f64, y: f64, vx: f64, vy: f64) -> ParticleSpec {
    ParticleSpec {
        x,
        y,
        vx,
        vy,
        omega: 0.0,
        diameter: D,
    }
}

fn mass() -> f64 {
    Config::default().mass_of(D)
}

fn k_pair(c: &Config) -> f64 {
    hertz::stiffness(
        c.particle_modulus(),
        hertz::effective_radius(D / 2.0, D / 2.0),
    )
}

fn k_wall(c: &Config) -> f64 {
    hertz::stiffness(c.wall_modulus(), D / 2.0)
}

/// Outcome of one collision run: contact duration (s, counted in whole steps during which the
/// force evaluation saw a contact) and the ratio of outgoing to incoming normal speed.
struct Collision {
    duration: f64,
    restitution: f64,
}

/// Steps `w` one at a time until its first contact (of any kind) has opened again, and
/// returns how many steps there was a contact. Fails if nothing touches within 200 000 steps.
fn steps_in_contact(w: &mut World) -> u64 {
    let (mut in_contact, mut touched) = (0u64, false);
    for _ in 0..200_000 {
        w.step(1).unwrap();
        if !w.contacts().is_empty() {
            in_contact += 1;
            touched = true;
        } else if touched {
            return in_contact;
        }
    }
    panic!("no contact opened within 200 000 steps (touched: {touched})");
}

/// Two mean grains approaching head-on along x with relative speed `v`, no gravity, no walls.
fn head_on(cfg: Config, v: f64) -> Collision {
    let dt = cfg.time_step;
    let mut w = World::new(cfg).unwrap();
    // Start 2 steps of travel apart so the first contact happens after a few steps.
    let gap = 2.5 * v * dt;
    w.add_particle(grain(0.0, 0.0, 0.5 * v, 0.0)).unwrap();
    w.add_particle(grain(D + gap, 0.0, -0.5 * v, 0.0)).unwrap();
    let in_contact = steps_in_contact(&mut w);
    w.step(2).unwrap();
    let (vx, _) = w.velocities();
    let rel = vx[1] - vx[0];
    Collision {
        duration: in_contact as f64 * dt,
        restitution: rel / v,
    }
}

/// One mean grain moving into the left wall with speed `v`.
fn on_wall(cfg: Config, v: f64) -> Collision {
    let dt = cfg.time_step;
    let mut w = World::new(Config {
        left_wall: true,
        ..cfg
    })
    .unwrap();
    w.add_particle(grain(D / 2.0 + 2.5 * v * dt, 0.0, -v, 0.0))
        .unwrap();
    let in_contact = steps_in_contact(&mut w);
    w.step(2).unwrap();
    Collision {
        duration: in_contact as f64 * dt,
        restitution: w.velocities().0[0] / v,
    }
}

fn elastic() -> Config {
    Config {
        damping_constant: Some(0.0),
        friction_particle: 0.0,
        friction_wall: 0.0,
        ..Config::empty()
    }
}

const SPEEDS: [f64; 6] = [0.01, 0.05, 0.1, 0.5, 1.0, 2.0];

#[test]
fn elastic_contact_duration_matches_hertz() {
    for &v in &SPEEDS {
        let c = elastic();
        let t_pair = hertz::contact_time(k_pair(&c), mass() / 2.0, v);
        let t_wall = hertz::contact_time(k_wall(&c), mass(), v);
        // At dt = 5 µs the duration is counted in whole steps, and contact can start and end
        // anywhere inside a step: the count is within 2 steps of the analytic time.
        let got = head_on(c.clone(), v);
        eprintln!("v = {v}: pair {} vs {t_pair} s", got.duration);
        assert!(
            (got.duration - t_pair).abs() <= 2.0 * c.time_step,
            "pair v={v}: {} vs {t_pair}",
            got.duration
        );
        let got = on_wall(c.clone(), v);
        assert!(
            (got.duration - t_wall).abs() <= 2.0 * c.time_step,
            "wall v={v}: {} vs {t_wall}",
            got.duration
        );
        // Elastic: the grains leave with the speed they came with, to the integrator's
        // second order: at ~20–55 steps per contact the relative error is below 1e-3.
        let got = head_on(c.clone(), v);
        assert!(
            (got.restitution - 1.0).abs() < 1e-3,
            "v={v} e={}",
            got.restitution
        );
    }
    // At dt = 0.05 µs (2000+ steps per contact) the step quantization is 0.1 % of the time:
    // the measured duration agrees with the analytic one to 0.3 %.
    let c = Config {
        time_step: 5e-8,
        ..elastic()
    };
    let t = hertz::contact_time(k_pair(&c), mass() / 2.0, 0.5);
    let got = head_on(c, 0.5).duration;
    assert!((got / t - 1.0).abs() < 3e-3, "{got} vs {t}");
}

#[test]
fn default_damping_gives_restitution_086_at_half_a_metre_per_second() {
    let c = Config::empty();
    // The calibration solves the contact ODE with RK4; the engine integrates it with leap-frog
    // at 25 steps per contact, whose O(dt²) error in e is measured here at 0.0013 (0.8587).
    // 0.005 bounds it with margin; at dt = 0.25 µs the engine must reproduce 0.86 to 1e-3.
    let e = head_on(c.clone(), 0.5).restitution;
    eprintln!("restitution at dt = 5 us: {e}");
    assert!((e - 0.86).abs() < 0.005, "e = {e}");
    let fine = head_on(
        Config {
            time_step: 2.5e-7,
            ..c.clone()
        },
        0.5,
    )
    .restitution;
    assert!((fine - 0.86).abs() < 1e-3, "fine e = {fine}");
}

#[test]
fn restitution_falls_with_impact_speed_as_kuwabara_kono_predicts() {
    let c = Config::empty();
    let a = World::new(c.clone()).unwrap().damping_constant();
    let mut last = 1.0;
    for &v in &SPEEDS {
        let e = head_on(
            Config {
                time_step: 5e-7,
                ..c.clone()
            },
            v,
        )
        .restitution;
        // Viscoelastic Hertz contact: e falls monotonically with speed.
        assert!(e < last, "e({v}) = {e} not below {last}");
        last = e;
        // And follows the contact ODE solved independently by RK4 (2e-3: leap-frog at 10x the
        // paper's resolution, error O(dt²) measured below 1e-3).
        let reference = hertz::restitution(k_pair(&c), mass() / 2.0, a, v);
        assert!((e - reference).abs() < 2e-3, "v={v}: {e} vs {reference}");
    }
    // Wall: same law with the wall's stiffness and the grain's full mass.
    let e_wall = on_wall(
        Config {
            time_step: 5e-7,
            ..c.clone()
        },
        0.5,
    )
    .restitution;
    let reference = hertz::restitution(k_wall(&c), mass(), a, 0.5);
    assert!((e_wall - reference).abs() < 2e-3, "{e_wall} vs {reference}");
}

/// Largest relative error of the total energy during an elastic frictionless collision.
fn energy_error(dt: f64) -> f64 {
    let mut w = World::new(Config {
        time_step: dt,
        ..elastic()
    })
    .unwrap();
    w.add_particle(grain(0.0, 0.0, 0.25, 0.0)).unwrap();
    w.add_particle(grain(D + 1e-6, 0.0, -0.25, 0.0)).unwrap();
    let e0 = w.energies().total();
    let mut worst: f64 = 0.0;
    let steps = (4e-4 / dt) as u64;
    for _ in 0..steps {
        w.step(1).unwrap();
        worst = worst.max((w.energies().total() / e0 - 1.0).abs());
    }
    worst
}

#[test]
fn energy_is_conserved_to_second_order_in_an_elastic_collision() {
    let coarse = energy_error(5e-6);
    let fine = energy_error(2.5e-6);
    // Leap-frog is second order: halving dt divides the energy error by ≈ 4; a first-order
    // scheme would give 2. Accept 3..5.5 (the maximum over a step grid fluctuates a little).
    let ratio = coarse / fine;
    eprintln!("max energy error: {coarse} at 5 us, {fine} at 2.5 us");
    assert!(coarse < 0.05, "coarse error {coarse}");
    assert!(
        (3.0..5.5).contains(&ratio),
        "ratio {ratio} ({coarse} / {fine})"
    );
}

/// A grain hits the left wall at normal speed `vn` with tangential speed `vt` (upwards) and no
/// spin. Returns (vt after, ω after, vn after).
fn oblique(cfg: Config, vn: f64, vt: f64) -> (f64, f64, f64) {
    let dt = cfg.time_step;
    let mut w = World::new(Config {
        left_wall: true,
        ..cfg
    })
    .unwrap();
    w.add_particle(grain(D / 2.0 + 2.5 * vn * dt, 0.0, -vn, vt))
        .unwrap();
    let mut touched = false;
    for _ in 0..100_000 {
        w.step(1).unwrap();
        if !w.contacts().is_empty() {
            touched = true;
        } else if touched {
            break;
        }
    }
    w.step(2).unwrap();
    let s = w.particles()[0];
    (s.vy, s.omega, s.vx)
}

#[test]
fn oblique_impact_slides_or_rolls() {
    let c = Config::empty();
    let (mu, r) = (c.friction_wall, D / 2.0);
    let vn = 0.5;
    // Gross sliding (vt/vn ≫ 3.5 μ(1+e)): friction stays μFn throughout, so the tangential
    // impulse is μ times the normal one: Δvt = μ(1+e)vn and the spin is Δω = −5Δvt/(2R)
    // (slip must stay positive: vt − 3.5μ(1+e)vn > 0).
    let vt = 5.0;
    let (vt2, om, vn2) = oblique(c.clone(), vn, vt);
    let e = vn2 / vn;
    let dvt = mu * (1.0 + e) * vn;
    eprintln!("sliding: dvt {} vs {dvt}, omega R {} ", vt - vt2, om * r);
    // Tolerance 1 %: the viscous regularization acts only while γ|u| < μFn, i.e. in the first
    // and last few nanoseconds when Fn is tiny, which changes the impulse by < 0.1 %.
    assert!(
        ((vt - vt2) / dvt - 1.0).abs() < 0.01,
        "{} vs {dvt}",
        vt - vt2
    );
    // Spin: the wall (x = 0) touches the grain at offset (−R, 0) from its centre; friction on
    // the grain is (0, −Ft), so the torque is (−R)(−Ft) = R·Ft > 0 and I·Δω = R·m·Δvt, i.e.
    // ω R = (5/2) Δvt, counter-clockwise (the sense of rolling up the wall).
    assert!(om > 0.0);
    assert!(
        ((om * r) / (2.5 * dvt) - 1.0).abs() < 1e-9,
        "ω R = {} vs {}",
        om * r,
        2.5 * dvt
    );

    // Rolling: small vt, the slip is brought to zero during contact and the grain leaves
    // rolling: vt' = 5/7 vt for a sphere (no static spring, no rolling friction). The
    // regularization lets the slip decay as exp(−3.5 γ t / m); with γ = 0.2 kg/s (stable at
    // dt = 0.5 µs) over the ≈ 1e-4 s contact that is e^-35: 5/7 to 1e-3.
    let fine = Config {
        time_step: 5e-7,
        tangential_viscosity: 0.2,
        ..c.clone()
    };
    let vt = 0.05;
    let (vt2, om, _) = oblique(fine, vn, vt);
    eprintln!("rolling: vt'/vt = {}, omega R = {}", vt2 / vt, om * r);
    assert!((vt2 / vt - 5.0 / 7.0).abs() < 1e-3, "vt'/vt = {}", vt2 / vt);
    // Rolling without slip on the wall: the contact point's velocity vy + ω R... vanishes.
    assert!(
        (vt2.abs() - (om * r).abs()).abs() < 1e-3 * vt,
        "{vt2} vs {}",
        om * r
    );
}

#[test]
fn two_dipoles_at_contact() {
    let f = 6.0;
    let c = Config {
        force_ratio: f,
        ..Config::empty()
    };
    let mg = mass() * c.force_ratio_gravity;
    let probe = |x2: f64, y2: f64| {
        let mut w = World::new(c.clone()).unwrap();
        w.add_particle(grain(0.0, 0.0, 0.0, 0.0)).unwrap();
        w.add_particle(grain(x2, y2, 0.0, 0.0)).unwrap();
        w.step(1).unwrap();
        let s = w.particles();
        assert_eq!(w.contacts().len(), 0, "touching, not overlapping");
        // No torque: the dipoles are fixed and the paper decouples them from rotation.
        assert_eq!(s[0].omega, 0.0);
        assert_eq!(s[1].omega, 0.0);
        // Newton's third law, exactly (the pair force is applied with opposite signs).
        assert_eq!(s[0].fx, -s[1].fx);
        assert_eq!(s[0].fy, -s[1].fy);
        (s[1].fx, s[1].fy)
    };
    // Head to tail at contact (distance D̄): attraction f·m·g. Exact formula evaluated in f64:
    // relative error ~1e-15; 1e-12 leaves room for the different operation order.
    let (fx, fy) = probe(0.0, D);
    assert!(fx.abs() < 1e-12 * mg);
    assert!((fy / (-f * mg) - 1.0).abs() < 1e-12, "{fy} vs {}", -f * mg);
    // Side by side: repulsion of half that.
    let (fx, fy) = probe(D, 0.0);
    assert!(fy.abs() < 1e-12 * mg);
    assert!((fx / (0.5 * f * mg) - 1.0).abs() < 1e-12, "{fx}");
    // Beyond the cutoff 6.25 D̄: nothing.
    let (fx, fy) = probe(6.3 * D, 0.0);
    assert_eq!((fx, fy), (0.0, 0.0));
}

#[test]
fn the_multiple_time_step_mode_holds_the_magnetic_force_for_k_steps() {
    // Two grains head to tail 3 D apart, no gravity: they attract and start to move.
    let k = 10;
    let c = Config {
        force_ratio: 25.0,
        gravity: 0.0,
        magnetic_refresh_interval: k,
        dipole_update: DipoleUpdate::Exact,
        ..Config::empty()
    };
    let mut exact = World::new(Config {
        magnetic_refresh_interval: 1,
        ..c.clone()
    })
    .unwrap();
    let mut held = World::new(c).unwrap();
    for w in [&mut exact, &mut held] {
        w.add_particle(grain(0.0, 0.0, 0.0, 0.0)).unwrap();
        w.add_particle(grain(0.0, 3.0 * D, 0.0, 0.0)).unwrap();
    }
    let force = |w: &World| (w.particles()[1].fx, w.particles()[1].fy);
    exact.step(1).unwrap();
    held.step(1).unwrap();
    // The first step evaluates the forces: the same bits as the exact mode.
    let first = force(&held);
    assert_eq!(first, force(&exact));
    assert!(first.1 < 0.0, "attraction");
    for _ in 1..k {
        exact.step(1).unwrap();
        held.step(1).unwrap();
        // Held: the same bits for k steps, while the exact force grows as the grains close in.
        assert_eq!(force(&held), first);
        assert!(force(&exact).1 < first.1);
    }
    // Step k + 1 evaluates again, at the positions of that step.
    exact.step(1).unwrap();
    held.step(1).unwrap();
    let again = force(&held);
    assert!(again.1 < first.1);
    // The held forces lag by at most k steps: the refreshed force is within the exact
    // force's change over those steps (here ~1e-4 relative) of the exact one.
    let exact_now = force(&exact).1;
    assert!(
        ((again.1 - exact_now) / exact_now).abs() < 1e-3,
        "{again:?} {exact_now}"
    );
}

#[test]
fn binary_collisions_and_two_dipole_forces_are_unchanged_by_multiple_time_steps() {
    // The two-dipole probe measures the force at the first step, which every mode evaluates.
    let f = 6.0;
    let mg = mass() * Config::default().force_ratio_gravity;
    for k in [2, 10, 50] {
        let c = Config {
            force_ratio: f,
            magnetic_refresh_interval: k,
            dipole_update: DipoleUpdate::Exact,
            ..Config::empty()
        };
        let mut w = World::new(c).unwrap();
        w.add_particle(grain(0.0, 0.0, 0.0, 0.0)).unwrap();
        w.add_particle(grain(0.0, D, 0.0, 0.0)).unwrap();
        w.step(1).unwrap();
        let fy = w.particles()[1].fy;
        // As in `two_dipoles_at_contact`: f·m·g to rounding.
        assert!((fy / (-f * mg) - 1.0).abs() < 1e-12, "k = {k}: {fy}");
    }
    // Head-on collisions of two magnetized grains side by side (repelling with f·m·g/2 at
    // contact, ~1 % of the Hertz force at 0.5 m/s). Holding the magnetic force for k = 10
    // steps (50 µs, while the gap closes by 3 % of D) changes it by ~12 %, so the
    // restitution by ~1e-3 of itself at most, and the contact duration (25 steps) not at all
    // within a step.
    for v in [0.1, 0.5, 1.0] {
        let magnetized = |k| Config {
            force_ratio: f,
            magnetic_refresh_interval: k,
            dipole_update: DipoleUpdate::Exact,
            ..elastic()
        };
        let exact = head_on(magnetized(1), v);
        let held = head_on(magnetized(10), v);
        let dt = Config::default().time_step;
        assert!(
            (exact.duration - held.duration).abs() <= 1.01 * dt,
            "v = {v}: {} vs {}",
            exact.duration,
            held.duration
        );
        assert!(
            (exact.restitution - held.restitution).abs() < 1e-3 * exact.restitution,
            "v = {v}: {} vs {}",
            exact.restitution,
            held.restitution
        );
    }
}

/// The bounded dipole update along a flowing pile: a short bottom (12 D̄) fed every 500 steps
/// for 10⁶ steps, so that avalanches run off its end all along (grains added, frozen and
/// removed, the layout rebuilt, references moved). Every 20 000 steps, halfway between two
/// insertions (an insertion makes the next step evaluate every sum afresh): each grain's
/// magnetic force is within the stated bound of the exact model's at the current positions,
/// and the running sums equal a full evaluation at the references to rounding (no drift).
#[test]
fn the_bounded_dipole_update_stays_within_its_bound_along_a_flowing_pile() {
    let cfg = Config {
        bottom_length_diameters: 12.0,
        insertion_interval: 500,
        insertion_count: 10_000,
        ..Config::paper(magpile::PaperSet::A, 6.0)
    };
    assert_eq!(cfg.dipole_update, DipoleUpdate::Bounded, "the default mode");
    let bound = cfg.dipole_displacement_bound;
    let cutoff = cfg.magnetic_cutoff();
    let m = magpile::interactions::dipole::magnetization_from_force_ratio(
        cfg.force_ratio,
        cfg.density,
        cfg.force_ratio_gravity,
        cfg.mean_diameter(),
    );
    let (rho, g) = (cfg.density, cfg.gravity);
    let (cfg_f, d_mean) = (cfg.force_ratio, cfg.mean_diameter());
    let mut w = World::new(cfg).unwrap();
    let (mut worst_mg, mut worst_ratio, mut worst_drift) = (0.0f64, 0.0f64, 0.0f64);
    let mut compared = 0;
    for block in 0..50 {
        w.step(if block == 0 { 20_250 } else { 20_000 }).unwrap();
        let [ux, uy, ex, ey] = w.dipole_force_check();
        let (x, y, r) = (w.x(), w.y(), w.radii());
        let n = x.len();
        // The scaled moments q = √(3μ₀/4π)·S of the engine's pair law.
        let q: Vec<f64> = r
            .iter()
            .map(|&r| {
                let s = magpile::interactions::dipole::dipole_moment(m, 2.0 * r);
                magpile::interactions::dipole::scaled_moment(s)
            })
            .collect();
        // The bound per grain (see `kernels::bounded`'s test): |∇F|·2δ ≤ 16 δ q₁q₂/(r − 2δ)⁵
        // for every pair within cutoff + 2δ, and the whole force 2 q₁q₂/(cutoff − 2δ)⁴ for a
        // pair within 2δ of the cutoff; and Σ|F_ij| for the rounding.
        let (mut allow, mut abs) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for j in i + 1..n {
                let d = (x[j] - x[i]).hypot(y[j] - y[i]);
                if d >= cutoff + 2.0 * bound {
                    continue;
                }
                let qq = q[i] * q[j];
                let mut e = 16.0 * bound * qq / (d - 2.0 * bound).powi(5);
                if (d - cutoff).abs() <= 2.0 * bound {
                    e += 2.0 * qq / (cutoff - 2.0 * bound).powi(4);
                }
                let f = if d < cutoff {
                    2.0 * qq / d.powi(4)
                } else {
                    0.0
                };
                for k in [i, j] {
                    allow[k] += e;
                    abs[k] += f;
                }
            }
        }
        // The head-to-tail attraction of two mean grains at contact, f m g (N): the scale of
        // the largest pair forces a grain's sum has held.
        let contact = cfg_f * rho * std::f64::consts::PI * d_mean.powi(3) / 6.0 * g;
        for i in 0..n {
            let err = (ux[i] - ex[i]).hypot(uy[i] - ey[i]);
            // The bound, plus the rounding of two summation orders (1e-12 of Σ|F_ij|), and of
            // the forces of pairs that have since left the cutoff (1e-12 of a contact force:
            // a sum of a few such terms, each removed again, leaves ~1e-16 of them).
            assert!(
                err <= allow[i] + 1e-12 * (abs[i] + contact),
                "step {}: grain {i}: error {err} N, bound {} N",
                w.step_count(),
                allow[i]
            );
            let mg = rho * std::f64::consts::PI * (2.0 * r[i]).powi(3) / 6.0 * g;
            worst_mg = worst_mg.max(err / mg);
            if allow[i] > 0.0 {
                worst_ratio = worst_ratio.max(err / allow[i]);
            }
        }
        let [sx, sy, fx, fy] = w.dipole_sum_drift();
        compared += usize::from(!sx.is_empty());
        for i in 0..sx.len() {
            let d = (sx[i] - fx[i]).abs().max((sy[i] - fy[i]).abs());
            worst_drift = worst_drift.max(d / (abs[i] + contact));
        }
        // At most 10 000 updates since the last full evaluation, each a few roundings of
        // 1e-16 of the grain's Σ|F_ij| (or of the contact force, for pairs since gone): 2e-12
        // even if they all had one sign.
        assert!(worst_drift <= 2e-12, "block {block}: drift {worst_drift}");
    }
    let s = w.dipole_update_stats();
    println!(
        "10^6 steps: largest error {worst_mg:.3e} m g, {worst_ratio:.3} of the bound; drift          {worst_drift:.1e} of Σ|F_ij| + f m g; {} references moved, {} full evaluations, {} removed",
        s.moved_references,
        s.full_evaluations,
        w.outflow_total()
    );
    // What the test is about happened: grains flowed off the end, references moved, the
    // forces erred (within the bound) and the sums were compared (not just evaluated afresh).
    assert!(w.outflow_total() > 500, "{} removed", w.outflow_total());
    assert!(
        worst_ratio > 0.01,
        "the bound was never approached: {worst_ratio}"
    );
    assert!(compared >= 40, "{compared} of 50 drift comparisons");
    assert!(s.moved_references > 100_000);
}

#[test]
fn dipole_force_is_minus_the_gradient_of_the_energy() {
    let c = Config {
        force_ratio: 10.0,
        ..Config::empty()
    };
    let energy = |x2: f64, y2: f64| {
        let mut w = World::new(c.clone()).unwrap();
        w.add_particle(grain(0.0, 0.0, 0.0, 0.0)).unwrap();
        w.add_particle(grain(x2, y2, 0.0, 0.0)).unwrap();
        w.energies().magnetic
    };
    let force = |x2: f64, y2: f64| {
        let mut w = World::new(c.clone()).unwrap();
        w.add_particle(grain(0.0, 0.0, 0.0, 0.0)).unwrap();
        w.add_particle(grain(x2, y2, 0.0, 0.0)).unwrap();
        w.step(1).unwrap();
        let s = w.particles()[1];
        (s.fx, s.fy)
    };
    let h = 1e-9;
    for &(x, y) in &[(1.1 * D, 0.3 * D), (0.5 * D, 2.0 * D), (-3.0 * D, 1.0 * D)] {
        let (fx, fy) = force(x, y);
        let gx = -(energy(x + h, y) - energy(x - h, y)) / (2.0 * h);
        let gy = -(energy(x, y + h) - energy(x, y - h)) / (2.0 * h);
        let scale = fx.hypot(fy);
        // Central differences: truncation O(h²/r²) ~ 1e-12, rounding ~ 1e-16·U/h/F ~ 1e-7 of
        // the force at these distances; 1e-5 bounds both.
        assert!((fx - gx).abs() < 1e-5 * scale, "({x},{y}): {fx} vs {gx}");
        assert!((fy - gy).abs() < 1e-5 * scale, "({x},{y}): {fy} vs {gy}");
    }
}

#[test]
fn momentum_is_conserved_with_walls_off() {
    momentum_is_conserved(1, DipoleUpdate::Exact);
}

#[test]
fn momentum_is_conserved_with_walls_off_in_the_bounded_dipole_mode() {
    // Every change of a cached pair force goes into both grains' sums with opposite signs.
    momentum_is_conserved(1, DipoleUpdate::Bounded);
}

#[test]
fn momentum_is_conserved_with_walls_off_in_the_multiple_time_step_mode() {
    // Held magnetic forces are still pairwise opposite: the same bound holds.
    momentum_is_conserved(10, DipoleUpdate::Exact);
}

fn momentum_is_conserved(magnetic_refresh_interval: u64, dipole_update: DipoleUpdate) {
    let c = Config {
        force_ratio: 6.0,
        magnetic_refresh_interval,
        dipole_update,
        ..Config::empty()
    };
    let mut w = World::new(c).unwrap();
    // A 6 x 6 cluster of grains with random-looking velocities colliding, rubbing and
    // attracting each other magnetically.
    let mut rng = magpile::rng::Rng::new(7);
    for i in 0..6 {
        for j in 0..6 {
            let spec = ParticleSpec {
                x: i as f64 * 1.02e-3,
                y: j as f64 * 1.02e-3,
                vx: rng.uniform_in(-0.3, 0.3),
                vy: rng.uniform_in(-0.3, 0.3),
                omega: rng.uniform_in(-100.0, 100.0),
                diameter: rng.uniform_in(0.7e-3, 0.9e-3),
            };
            w.add_particle(spec).unwrap();
        }
    }
    let momentum = |w: &World| {
        let (mut px, mut py, mut scale) = (0.0, 0.0, 0.0);
        for s in w.particles() {
            let m = Config::default().mass_of(s.diameter);
            px += m * s.vx;
            py += m * s.vy;
            scale += m * s.vx.hypot(s.vy);
        }
        (px, py, scale)
    };
    let (px0, py0, scale) = momentum(&w);
    let mut contacts_seen = 0;
    for _ in 0..2000 {
        w.step(10).unwrap();
        contacts_seen += w.contacts().len();
        let (px, py, _) = momentum(&w);
        // Every pair force is added to one grain and subtracted from the other, so the total
        // changes only by rounding: ~1e-16 per operation over 20 000 steps of 36 grains stays
        // far below 1e-10 of the total momentum magnitude.
        assert!((px - px0).abs() < 1e-10 * scale, "px {px} vs {px0}");
        assert!((py - py0).abs() < 1e-10 * scale, "py {py} vs {py0}");
    }
    assert!(contacts_seen > 100, "the test must exercise contacts");
}

#[test]
fn a_grain_on_the_sticky_bottom_stays_put() {
    let c = Config {
        bottom: BottomMode::Sticky,
        gravity: 9.8,
        ..Config::empty()
    };
    let mut w = World::new(c).unwrap();
    let id = w
        .add_particle(grain(5e-3, D / 2.0 + 1e-6, 0.0, 0.0))
        .unwrap();
    // It falls 1 µm, touches the bottom and freezes.
    w.step(2000).unwrap();
    let frozen = w.particle(id).unwrap();
    assert!(frozen.frozen);
    // A second grain lands on it; the frozen one must not move by a single bit.
    w.add_particle(grain(5e-3 + 0.3 * D, 3.0 * D, 0.0, 0.0))
        .unwrap();
    let mut touched = false;
    for _ in 0..50_000 {
        w.step(1).unwrap();
        touched |= w.contacts().iter().any(|c| c.a == id || c.b == id);
    }
    let later = w.particle(id).unwrap();
    assert_eq!((later.x, later.y), (frozen.x, frozen.y));
    assert_eq!((later.vx, later.vy, later.omega), (0.0, 0.0, 0.0));
    assert!(touched, "the second grain must hit the frozen one");
}

/// The bottom is a segment: a grain under it (past the open right end, e.g. in a magnetic
/// chain hanging from the corner) touches it only within one radius. Until 2026-12-17 the
/// rule took y < R as touching anywhere over 0 ≤ x ≤ L, so grains hanging under the corner
/// froze in mid-air and built a frozen column under the outlet in every f > 0 run.
#[test]
fn a_grain_under_the_bottom_freezes_only_when_it_touches_it() {
    let c = Config {
        bottom: BottomMode::Sticky,
        gravity: 9.8,
        ..Config::empty()
    };
    let l = c.bottom_length();
    let mut w = World::new(c).unwrap();
    // 3 D under the segment, just left of its end, at rest: it falls freely.
    let (x0, y0) = (l - 0.01 * D, -3.0 * D);
    let falling = w.add_particle(grain(x0, y0, 0.0, 0.0)).unwrap();
    // 2 D under the middle of the segment, thrown up at 0.5 m/s: it decelerates, reaches the
    // segment's underside (1.5 D of rise needs v² ≥ 2g·1.5D, 0.25 ≥ 0.0235) and freezes there.
    let rising = w.add_particle(grain(0.5 * l, -2.0 * D, 0.0, 0.5)).unwrap();
    let steps = 1000; // 5 ms
    w.step(steps).unwrap();
    let f = w.particle(falling).unwrap();
    assert!(!f.frozen, "a grain 3 D under the segment does not touch it");
    // Free fall from rest: y = y0 − g t²/2, up to the leap-frog's start offset, at most one
    // step's velocity g·dt over the time t: g·dt·t = 2.45e-7 m, against the 1.2e-4 m fall.
    let t = steps as f64 * 5e-6;
    assert!(
        (f.y - (y0 - 0.5 * 9.8 * t * t)).abs() < 2.5e-7,
        "y = {}",
        f.y
    );
    let r = w.particle(rising).unwrap();
    assert!(
        r.frozen,
        "a grain reaching the underside touches the bottom"
    );
    // Frozen where it first touched: its centre at most one step's travel (< 0.5 m/s · dt)
    // past y = −R.
    assert!(
        r.y >= -0.5 * D && r.y < -0.5 * D + 0.5 * 5e-6,
        "y = {}",
        r.y
    );
    // With removal on, a grain under the segment has left the box like one past its end: it
    // is removed once it is farther than the cutoff (6.25 D) from the corner, not left to fall
    // for ever. From 3 D under the corner it falls the 3.25 D in √(2·3.25D/g) ≈ 23 ms.
    let c = Config {
        bottom: BottomMode::Sticky,
        gravity: 9.8,
        removal: magpile::Removal::BeyondCutoff,
        ..Config::empty()
    };
    assert!((c.magnetic_cutoff() - 6.25 * D).abs() < 1e-12);
    let mut w = World::new(c).unwrap();
    let lost = w.add_particle(grain(x0, y0, 0.0, 0.0)).unwrap();
    w.step(4000).unwrap(); // 20 ms: fallen 2.45 D
    assert!(w.particle(lost).is_some(), "still within the cutoff");
    w.step(2000).unwrap(); // 30 ms: fallen 5.5 D
    assert!(w.particle(lost).is_none(), "removed beyond the cutoff");
    assert_eq!(w.outflow_total(), 1);
}

#[test]
fn the_two_readings_of_the_removal_rule_differ_only_above_the_corner() {
    // A grain at 8 D, higher than the cutoff (6.25 D), starts 4 mm left of the bottom's end
    // x = L, moves right at 0.5 m/s and passes x = L after 8 ms. The paper's rule read literally removes it in that step
    // (it is right of the end and 6.4 mm > 5 mm from the corner). The other reading keeps it
    // until it has fallen below the bottom's level: from 8 D that takes √(2·8D/g) = 36.1 ms,
    // when it is 14 mm right of the end, far beyond the cutoff, so it goes in the same step.
    for (rule, kept_at_10ms, kept_at_35ms) in [
        (magpile::Removal::BeyondCutoff, false, false),
        (magpile::Removal::BeyondCutoffBelowBottom, true, true),
        (magpile::Removal::Off, true, true),
    ] {
        let c = Config {
            bottom: BottomMode::Sticky,
            gravity: 9.8,
            removal: rule,
            ..Config::empty()
        };
        let l = c.bottom_length();
        let mut w = World::new(c).unwrap();
        let id = w.add_particle(grain(l - 4e-3, 8.0 * D, 0.5, 0.0)).unwrap();
        w.step(1000).unwrap(); // 5 ms: still left of the end
        assert!(w.particle(id).is_some(), "{rule:?}: in the box at 5 ms");
        w.step(1000).unwrap();
        assert_eq!(w.particle(id).is_some(), kept_at_10ms, "{rule:?} at 10 ms");
        w.step(5000).unwrap();
        assert_eq!(w.particle(id).is_some(), kept_at_35ms, "{rule:?} at 35 ms");
        w.step(400).unwrap(); // 37 ms: below the bottom's level
        let expect_kept = rule == magpile::Removal::Off;
        assert_eq!(w.particle(id).is_some(), expect_kept, "{rule:?} at 37 ms");
        assert_eq!(w.outflow_total(), u64::from(!expect_kept), "{rule:?}");
    }
}

#[test]
fn same_configuration_and_seed_give_bit_identical_trajectories() {
    let run = |seed: u64| {
        let mut w = World::new(Config {
            seed,
            ..Config::paper(magpile::PaperSet::A, 6.0)
        })
        .unwrap();
        w.step(150_000).unwrap();
        w.particles()
            .iter()
            .map(|s| (s.id, s.x.to_bits(), s.y.to_bits(), s.omega.to_bits()))
            .collect::<Vec<_>>()
    };
    let a = run(3);
    assert!(a.len() >= 40);
    assert_eq!(a, run(3));
    assert_ne!(a, run(4));
}

#[test]
fn insertion_never_overlaps_and_counts_postponements() {
    for set in [magpile::PaperSet::A, magpile::PaperSet::B] {
        // A short interval (1 ms instead of 15 ms) makes grains due while the previous ones
        // are still falling or bouncing, so the guard is exercised.
        let count = 200;
        let mut w = World::new(Config {
            insertion_interval: 200,
            insertion_count: count,
            ..Config::paper(set, 0.0)
        })
        .unwrap();
        let mut newest = None;
        for _ in 0..2_000_000 {
            w.step(1).unwrap();
            let (x, y, r, ids) = (w.x(), w.y(), w.radii(), w.ids());
            let i = (0..ids.len()).max_by_key(|&i| ids[i]).unwrap();
            if newest != Some(ids[i]) {
                newest = Some(ids[i]);
                for j in (0..ids.len()).filter(|&j| j != i) {
                    let d = (x[i] - x[j]).hypot(y[i] - y[j]);
                    assert!(d >= r[i] + r[j], "new grain {} overlaps {}", ids[i], ids[j]);
                }
            }
            if w.insertion_stats().inserted == count {
                break;
            }
        }
        let s = w.insertion_stats();
        eprintln!("{set:?}: {s:?} after {} steps", w.step_count());
        assert_eq!(s.inserted, count);
        assert!(s.postponed_steps >= s.postponed_insertions);
        if set == magpile::PaperSet::A {
            // Fired grains bounce (e = 0.86) for several ms: the next one, due 1 ms later, is
            // fired from above the bouncing one.
            assert!(s.shifted_insertions > 0, "{set:?}: guard never exercised");
            assert_eq!(
                s.postponed_insertions, 0,
                "fired insertions keep the schedule"
            );
        }
    }
}

#[test]
fn a_gentle_insertion_waits_for_the_grain_below_to_come_to_rest() {
    let mut w = World::new(Config {
        insertion_count: 1,
        ..Config::paper(magpile::PaperSet::B, 0.0)
    })
    .unwrap();
    // A grain thrown upwards through the insertion column: nothing may be laid on it in flight.
    let id = w.add_particle(grain(0.6e-3, 5e-3, 0.0, 0.5)).unwrap();
    w.step(1).unwrap();
    assert_eq!(w.insertion_stats().inserted, 0);
    w.step(40_000).unwrap();
    let s = w.insertion_stats();
    assert_eq!(s.inserted, 1);
    assert_eq!(s.postponed_insertions, 1);
    // Up and down again (≈ 2·0.5/9.8 s + the last 5 mm) before it froze on the bottom.
    assert!(s.postponed_steps > 20_000, "{s:?}");
    assert!(w.particle(id).unwrap().frozen);
}

#[test]
fn bad_input_is_refused_with_a_clear_error() {
    let bad = |c: Config| match World::new(c) {
        Err(Error::InvalidArgument(m)) => m,
        other => panic!("expected InvalidArgument, got {other:?}"),
    };
    assert!(bad(Config {
        time_step: 0.0,
        ..Config::default()
    })
    .contains("time_step"));
    assert!(bad(Config {
        time_step: f64::NAN,
        ..Config::default()
    })
    .contains("time_step"));
    assert!(bad(Config {
        force_ratio: -1.0,
        ..Config::default()
    })
    .contains("force_ratio"));
    assert!(bad(Config {
        diameter_min: -1e-3,
        ..Config::default()
    })
    .contains("diameter_min"));
    assert!(bad(Config {
        diameter_min: 1e-3,
        diameter_max: 0.5e-3,
        ..Config::default()
    })
    .contains("diameter range"));
    assert!(bad(Config {
        density: f64::INFINITY,
        ..Config::default()
    })
    .contains("density"));

    let mut w = World::new(Config::paper(magpile::PaperSet::A, 0.0)).unwrap();
    assert!(matches!(
        w.set_force_ratio(-2.0),
        Err(Error::InvalidArgument(_))
    ));
    assert!(matches!(
        w.add_particle(grain(f64::NAN, 0.01, 0.0, 0.0)),
        Err(Error::InvalidArgument(_))
    ));
    assert!(matches!(
        w.add_particle(ParticleSpec {
            diameter: -1.0,
            ..grain(0.01, 0.01, 0.0, 0.0)
        }),
        Err(Error::InvalidArgument(_))
    ));
    assert!(matches!(
        w.add_particle(grain(0.0, 0.01, 0.0, 0.0)),
        Err(Error::OutsideBox(_))
    ));
    assert!(matches!(
        w.add_particle(grain(0.01, 0.0, 0.0, 0.0)),
        Err(Error::OutsideBox(_))
    ));
    w.add_particle(grain(0.01, 0.01, 0.0, 0.0)).unwrap();
    assert!(matches!(
        w.add_particle(grain(0.0105, 0.01, 0.0, 0.0)),
        Err(Error::Overlap(_))
    ));
}

#[test]
fn an_unstable_world_reports_it_and_refuses_further_steps() {
    // dt = 0.1 ms is ~1/1 of the contact time: two grains approaching at 4 m/s sink far into each other in
    // one step, which must be reported rather than integrated into garbage.
    let mut w = World::new(Config {
        time_step: 1e-4,
        ..Config::empty()
    })
    .unwrap();
    w.add_particle(grain(0.0, 0.0, 2.0, 0.0)).unwrap();
    w.add_particle(grain(D + 1e-5, 0.0, -2.0, 0.0)).unwrap();
    let err = w.step(100).unwrap_err();
    assert!(matches!(err, Error::Unstable(_)), "{err:?}");
    let steps = w.step_count();
    assert_eq!(w.step(1).unwrap_err(), err);
    assert_eq!(w.step_count(), steps);
}
