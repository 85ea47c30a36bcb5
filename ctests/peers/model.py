"""magpile's contact model in numbers, for writing the peers' input parameters.

Everything here is recomputed from the paper's material constants (see docs/peers.md); the
damping constant A is found by the same head-on collision ODE that magpile solves
(src/interactions/hertz.rs), integrated here independently so that the C tests can check the
two agree.
"""

import math

RHO = 7500.0  # kg/m^3
E = 1.5e7  # Pa
NU = 0.3
D_MEAN = 0.8e-3  # m
E_STAR = E / (2.0 * (1.0 - NU * NU))  # grain-grain and grain-wall (same material)
KN = 4.0 / 3.0 * E_STAR  # Hertz prefactor: F = KN * sqrt(R* delta) * delta
RESTITUTION = 0.86
RESTITUTION_SPEED = 0.5
GAMMA_T = 0.02  # kg/s
MU_PARTICLE = 0.5
MU_WALL = 0.7
DT = 5e-6
G = 9.8


def mass(d):
    """Sphere mass (kg) of diameter d (m)."""
    return RHO * math.pi * d ** 3 / 6.0


def stiffness(r_eff):
    """k = (4/3) E* sqrt(R*) (N/m^1.5)."""
    return KN * math.sqrt(r_eff)


def normal_force(k, a_damp, delta, rate):
    if delta <= 0.0:
        return 0.0
    return max(0.0, k * math.sqrt(delta) * (delta + 1.5 * a_damp * rate))


def restitution(k, m_eff, a_damp, v):
    """Head-on restitution of F = k(d^1.5 + 1.5 A d^0.5 d'), RK4, force clipped at zero."""
    dmax = (1.25 * m_eff * v * v / k) ** 0.4
    h = 2.9432754 * dmax / v / 4000.0

    def acc(d, w):
        return -normal_force(k, a_damp, d, w) / m_eff

    d, w = 0.0, v
    for step in range(100000):
        k1d, k1w = w, acc(d, w)
        k2d, k2w = w + 0.5 * h * k1w, acc(d + 0.5 * h * k1d, w + 0.5 * h * k1w)
        k3d, k3w = w + 0.5 * h * k2w, acc(d + 0.5 * h * k2d, w + 0.5 * h * k2w)
        k4d, k4w = w + h * k3w, acc(d + h * k3d, w + h * k3w)
        dn = d + h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d)
        wn = w + h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w)
        if step > 10 and (dn <= 0.0 or (wn < 0.0 and normal_force(k, a_damp, dn, wn) == 0.0)):
            return -wn / v
        d, w = dn, wn
    return -w / v


def damping_constant(e=RESTITUTION, v=RESTITUTION_SPEED, d=D_MEAN):
    """A (s) giving restitution e for two grains of diameter d at relative speed v."""
    k = stiffness(d / 4.0)
    m_eff = mass(d) / 2.0
    lo, hi = 0.0, 1e-3
    while restitution(k, m_eff, hi, v) > e:
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if restitution(k, m_eff, mid, v) > e:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def max_overlap(k, m_eff, v):
    return (1.25 * m_eff * v * v / k) ** 0.4
