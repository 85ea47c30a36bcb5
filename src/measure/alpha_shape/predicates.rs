//! Robust geometric predicates on weighted points `(x, y, w)` given as `f64`.
//!
//! Every predicate is the sign of a polynomial in the inputs (the same polynomials CGAL's
//! `Exact_predicates_inexact_constructions_kernel` evaluates), so its answer is a property of
//! the exactly representable inputs, never of rounding.  Each polynomial is written once,
//! generically over [`Ring`], and evaluated three ways:
//!
//! * in `f64` (the fast value),
//! * in [`Mag`], which turns every `+`/`−` into `|a| + |b|` and every `×` into `|a|·|b|`, giving
//!   the "permanent" `P` of the expression,
//! * in [`BigInt`] on the inputs scaled to integers (exact, used only when the filter fails).
//!
//! Filter: forward error analysis of a straight-line program of multiplication depth and
//! addition depth `d` gives `|fl(E) − E| ≤ γ_d · P` with `γ_d = d·u/(1 − d·u)` and `u = 2⁻⁵³`
//! (Higham, *Accuracy and Stability*, §3).  Our deepest polynomial (`power4`) has `d ≤ 12`, so
//! `γ_d < 1.4e-15`; the float-evaluated `P` is itself within a factor `1 + γ_d` of the exact
//! one.  We trust the float sign only when `|fl(E)| > 1e-14 · fl(P)`: a margin of 7× over the
//! bound.  Below `P < 1e-280` gradual underflow could break the relative bound, and an infinite
//! or NaN `P` means overflow: both go to the exact path.

use std::cmp::Ordering;
use std::ops::{Add, Mul, Neg, Sub};

/// Relative filter threshold; see the module documentation for its justification.
const FILTER_REL: f64 = 1e-14;
/// Below this permanent, subnormal rounding could exceed the relative bound: go exact.
const FILTER_MIN: f64 = 1e-280;

/// The arithmetic a predicate polynomial needs.
pub(crate) trait Ring:
    Clone + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
}

impl Ring for f64 {}

/// Magnitude arithmetic: evaluates the permanent of an expression (see module docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mag(pub f64);

impl Add for Mag {
    type Output = Mag;
    fn add(self, o: Mag) -> Mag {
        Mag(self.0 + o.0)
    }
}
impl Sub for Mag {
    type Output = Mag;
    // the permanent bounds |a − b| by |a| + |b|: the `+` is intended
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn sub(self, o: Mag) -> Mag {
        Mag(self.0 + o.0)
    }
}
impl Mul for Mag {
    type Output = Mag;
    fn mul(self, o: Mag) -> Mag {
        Mag(self.0 * o.0)
    }
}
impl Neg for Mag {
    type Output = Mag;
    fn neg(self) -> Mag {
        self
    }
}
impl Ring for Mag {}

/// Minimal signed arbitrary-precision integer (sign + little-endian base-2³² magnitude).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct BigInt {
    neg: bool,
    mag: Vec<u32>,
}

impl BigInt {
    fn zero() -> BigInt {
        BigInt {
            neg: false,
            mag: Vec::new(),
        }
    }

    /// `m · 2^shift` with sign.
    fn from_parts(neg: bool, m: u64, shift: u32) -> BigInt {
        if m == 0 {
            return BigInt::zero();
        }
        let limbs = (shift / 32) as usize;
        let bits = shift % 32;
        let mut mag = vec![0u32; limbs];
        let wide = (m as u128) << bits;
        let mut w = wide;
        while w != 0 {
            mag.push(w as u32);
            w >>= 32;
        }
        BigInt { neg, mag }
    }

    pub(crate) fn signum(&self) -> i32 {
        if self.mag.is_empty() {
            0
        } else if self.neg {
            -1
        } else {
            1
        }
    }

    fn trim(mut self) -> BigInt {
        while self.mag.last() == Some(&0) {
            self.mag.pop();
        }
        if self.mag.is_empty() {
            self.neg = false;
        }
        self
    }

    fn cmp_mag(a: &[u32], b: &[u32]) -> Ordering {
        if a.len() != b.len() {
            return a.len().cmp(&b.len());
        }
        for k in (0..a.len()).rev() {
            if a[k] != b[k] {
                return a[k].cmp(&b[k]);
            }
        }
        Ordering::Equal
    }

    fn add_mag(a: &[u32], b: &[u32]) -> Vec<u32> {
        let (long, short) = if a.len() >= b.len() { (a, b) } else { (b, a) };
        let mut out = Vec::with_capacity(long.len() + 1);
        let mut carry = 0u64;
        for (k, &l) in long.iter().enumerate() {
            let s = l as u64 + *short.get(k).unwrap_or(&0) as u64 + carry;
            out.push(s as u32);
            carry = s >> 32;
        }
        if carry != 0 {
            out.push(carry as u32);
        }
        out
    }

    /// `a − b` for `|a| ≥ |b|`.
    fn sub_mag(a: &[u32], b: &[u32]) -> Vec<u32> {
        let mut out = Vec::with_capacity(a.len());
        let mut borrow = 0i64;
        for (k, &x) in a.iter().enumerate() {
            let mut d = x as i64 - *b.get(k).unwrap_or(&0) as i64 - borrow;
            if d < 0 {
                d += 1 << 32;
                borrow = 1;
            } else {
                borrow = 0;
            }
            out.push(d as u32);
        }
        out
    }

    fn signed_add(a: BigInt, b_neg: bool, b_mag: &[u32]) -> BigInt {
        if a.neg == b_neg {
            BigInt {
                neg: a.neg,
                mag: BigInt::add_mag(&a.mag, b_mag),
            }
            .trim()
        } else {
            match BigInt::cmp_mag(&a.mag, b_mag) {
                Ordering::Equal => BigInt::zero(),
                Ordering::Greater => BigInt {
                    neg: a.neg,
                    mag: BigInt::sub_mag(&a.mag, b_mag),
                }
                .trim(),
                Ordering::Less => BigInt {
                    neg: b_neg,
                    mag: BigInt::sub_mag(b_mag, &a.mag),
                }
                .trim(),
            }
        }
    }
}

impl Add for BigInt {
    type Output = BigInt;
    fn add(self, o: BigInt) -> BigInt {
        BigInt::signed_add(self, o.neg, &o.mag)
    }
}
impl Sub for BigInt {
    type Output = BigInt;
    fn sub(self, o: BigInt) -> BigInt {
        let n = !o.neg && !o.mag.is_empty();
        BigInt::signed_add(self, n, &o.mag)
    }
}
impl Mul for BigInt {
    type Output = BigInt;
    fn mul(self, o: BigInt) -> BigInt {
        if self.mag.is_empty() || o.mag.is_empty() {
            return BigInt::zero();
        }
        let mut out = vec![0u32; self.mag.len() + o.mag.len()];
        for (i, &a) in self.mag.iter().enumerate() {
            let mut carry = 0u64;
            for (j, &b) in o.mag.iter().enumerate() {
                let t = a as u64 * b as u64 + out[i + j] as u64 + carry;
                out[i + j] = t as u32;
                carry = t >> 32;
            }
            let mut k = i + o.mag.len();
            while carry != 0 {
                let t = out[k] as u64 + carry;
                out[k] = t as u32;
                carry = t >> 32;
                k += 1;
            }
        }
        BigInt {
            neg: self.neg != o.neg,
            mag: out,
        }
        .trim()
    }
}
impl Neg for BigInt {
    type Output = BigInt;
    fn neg(mut self) -> BigInt {
        if !self.mag.is_empty() {
            self.neg = !self.neg;
        }
        self
    }
}
impl Ring for BigInt {}

/// Decomposes a finite `f64` into `(negative, mantissa, exponent)` with value
/// `±mantissa · 2^exponent`; zero gives mantissa 0.
fn decompose(v: f64) -> (bool, u64, i32) {
    let bits = v.to_bits();
    let neg = bits >> 63 == 1;
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    if exp == 0 {
        (neg, frac, -1074)
    } else {
        (neg, frac | (1u64 << 52), exp - 1075)
    }
}

/// Converts coordinates and weights to integers sharing one scale: coordinates are multiplied
/// by `2^-e` and weights by `2^-2e`, where `e` is small enough to make all of them integers.
/// All our polynomials are homogeneous when a weight counts as degree 2, so the sign of the
/// scaled polynomial is the sign of the original one.
fn to_integers<const NC: usize, const NW: usize>(
    coords: [f64; NC],
    weights: [f64; NW],
) -> ([BigInt; NC], [BigInt; NW]) {
    let dc = coords.map(decompose);
    let dw = weights.map(decompose);
    let mut e = i32::MAX;
    for &(_, m, x) in &dc {
        if m != 0 {
            e = e.min(x);
        }
    }
    for &(_, m, x) in &dw {
        if m != 0 {
            e = e.min(x.div_euclid(2));
        }
    }
    if e == i32::MAX {
        e = 0;
    }
    let c = dc.map(|(n, m, x)| BigInt::from_parts(n, m, (x - e) as u32));
    let w = dw.map(|(n, m, x)| BigInt::from_parts(n, m, (x - 2 * e) as u32));
    (c, w)
}

fn fsign(v: f64) -> i32 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// Returns the float sign when the filter certifies it.
#[inline]
fn filtered(value: f64, perm: f64) -> Option<i32> {
    if perm.is_finite() && perm > FILTER_MIN && value.abs() > FILTER_REL * perm {
        Some(fsign(value))
    } else {
        None
    }
}

// ---------------------------------------------------------------------------------------
// The polynomials.

fn orient_poly<T: Ring>(ax: T, ay: T, bx: T, by: T, cx: T, cy: T) -> T {
    (ax.clone() - cx.clone()) * (by - cy.clone()) - (ay - cy) * (bx - cx)
}

/// Sign of the orientation of `a, b, c`: +1 counter-clockwise, −1 clockwise, 0 collinear.
pub(crate) fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> i32 {
    let v = orient_poly(a[0], a[1], b[0], b[1], c[0], c[1]);
    let p = orient_poly(
        Mag(a[0].abs()),
        Mag(a[1].abs()),
        Mag(b[0].abs()),
        Mag(b[1].abs()),
        Mag(c[0].abs()),
        Mag(c[1].abs()),
    )
    .0;
    if let Some(s) = filtered(v, p) {
        return s;
    }
    let (c, _) = to_integers([a[0], a[1], b[0], b[1], c[0], c[1]], []);
    let [ax, ay, bx, by, cx, cy] = c;
    orient_poly(ax, ay, bx, by, cx, cy).signum()
}

#[allow(clippy::too_many_arguments)]
fn power4_poly<T: Ring>(
    px: T,
    py: T,
    pw: T,
    qx: T,
    qy: T,
    qw: T,
    rx: T,
    ry: T,
    rw: T,
    tx: T,
    ty: T,
    tw: T,
) -> T {
    let dpx = px - tx.clone();
    let dpy = py - ty.clone();
    let dpz = dpx.clone() * dpx.clone() + dpy.clone() * dpy.clone() - pw + tw.clone();
    let dqx = qx - tx.clone();
    let dqy = qy - ty.clone();
    let dqz = dqx.clone() * dqx.clone() + dqy.clone() * dqy.clone() - qw + tw.clone();
    let drx = rx - tx;
    let dry = ry - ty;
    let drz = drx.clone() * drx.clone() + dry.clone() * dry.clone() - rw + tw;
    // det [[dpx dpy dpz] [dqx dqy dqz] [drx dry drz]], expanded along the last column
    dpz * (dqx.clone() * dry.clone() - dqy.clone() * drx.clone())
        - dqz * (dpx.clone() * dry - dpy.clone() * drx)
        + drz * (dpx * dqy - dpy * dqx)
}

/// Power test of `t` against the orthogonal circle of the counter-clockwise triangle
/// `p, q, r`: +1 when `t` is in conflict with the face (its power distance to the orthogonal
/// circle is smaller than its weight, CGAL's `ON_POSITIVE_SIDE`), −1 when it is not, 0 on the
/// boundary.  No perturbation here (see the triangulation for that).
pub(crate) fn power4(p: [f64; 3], q: [f64; 3], r: [f64; 3], t: [f64; 3]) -> i32 {
    let v = power4_poly(
        p[0], p[1], p[2], q[0], q[1], q[2], r[0], r[1], r[2], t[0], t[1], t[2],
    );
    let m = |a: f64| Mag(a.abs());
    let perm = power4_poly(
        m(p[0]),
        m(p[1]),
        m(p[2]),
        m(q[0]),
        m(q[1]),
        m(q[2]),
        m(r[0]),
        m(r[1]),
        m(r[2]),
        m(t[0]),
        m(t[1]),
        m(t[2]),
    )
    .0;
    if let Some(s) = filtered(v, perm) {
        return s;
    }
    let ([px, py, qx, qy, rx, ry, tx, ty], [pw, qw, rw, tw]) = to_integers(
        [p[0], p[1], q[0], q[1], r[0], r[1], t[0], t[1]],
        [p[2], q[2], r[2], t[2]],
    );
    power4_poly(px, py, pw, qx, qy, qw, rx, ry, rw, tx, ty, tw).signum()
}

/// `det2(dpa, dpz, dqa, dqz)` of CGAL's collinear power test, projected on axis `a`.
#[allow(clippy::too_many_arguments)]
fn power3_poly<T: Ring>(pa: T, py: T, pw: T, qa: T, qy: T, qw: T, ta: T, ty: T, tw: T) -> T {
    // `pa`, `qa`, `ta` are the coordinates on the projection axis, `py`, `qy`, `ty` the others.
    let dpa = pa - ta.clone();
    let dpo = py - ty.clone();
    let dpz = dpa.clone() * dpa.clone() + dpo.clone() * dpo - pw + tw.clone();
    let dqa = qa - ta;
    let dqo = qy - ty;
    let dqz = dqa.clone() * dqa.clone() + dqo.clone() * dqo - qw + tw;
    dpa * dqz - dpz * dqa
}

/// Power test of `t` against the smallest orthogonal circle of `p, q`, for `t` collinear with
/// them (CGAL's three-point `power_side_of_oriented_power_circle_2`): +1 in conflict
/// (inside), −1 outside, 0 on the circle.
pub(crate) fn power3(p: [f64; 3], q: [f64; 3], t: [f64; 3]) -> i32 {
    // CGAL: project on x if p.x != q.x, else on y; multiply by the comparison of p and q.
    let (axis, other) = if p[0] != q[0] { (0, 1) } else { (1, 0) };
    let cmp = if p[axis] < q[axis] {
        -1
    } else if p[axis] > q[axis] {
        1
    } else {
        0
    };
    if cmp == 0 {
        return 0;
    }
    let v = power3_poly(
        p[axis], p[other], p[2], q[axis], q[other], q[2], t[axis], t[other], t[2],
    );
    let m = |a: f64| Mag(a.abs());
    let perm = power3_poly(
        m(p[axis]),
        m(p[other]),
        m(p[2]),
        m(q[axis]),
        m(q[other]),
        m(q[2]),
        m(t[axis]),
        m(t[other]),
        m(t[2]),
    )
    .0;
    let s = match filtered(v, perm) {
        Some(s) => s,
        None => {
            let ([pa, po, qa, qo, ta, to], [pw, qw, tw]) = to_integers(
                [p[axis], p[other], q[axis], q[other], t[axis], t[other]],
                [p[2], q[2], t[2]],
            );
            power3_poly(pa, po, pw, qa, qo, qw, ta, to, tw).signum()
        }
    };
    cmp * s
}

#[allow(clippy::too_many_arguments)]
fn bounded_poly<T: Ring>(px: T, py: T, pw: T, qx: T, qy: T, qw: T, tx: T, ty: T, tw: T) -> T {
    let dpx = px - qx.clone();
    let dpy = py - qy.clone();
    let dtx = tx - qx;
    let dty = ty - qy;
    let dpz = dpx.clone() * dpx.clone() + dpy.clone() * dpy.clone();
    -((dtx.clone() * dtx.clone() + dty.clone() * dty.clone() - tw + qw.clone()) * dpz.clone())
        + (dpz - pw + qw) * (dpx * dtx + dpy * dty)
}

/// Side of `t` with respect to the smallest circle orthogonal to `p` and `q` (CGAL's
/// `power_side_of_bounded_power_circle_2`): +1 strictly inside (`ON_BOUNDED_SIDE`, i.e. the
/// edge `pq` is *attached* when `t` is a triangle's third vertex), −1 outside, 0 on it.
pub(crate) fn bounded(p: [f64; 3], q: [f64; 3], t: [f64; 3]) -> i32 {
    let v = bounded_poly(p[0], p[1], p[2], q[0], q[1], q[2], t[0], t[1], t[2]);
    let m = |a: f64| Mag(a.abs());
    let perm = bounded_poly(
        m(p[0]),
        m(p[1]),
        m(p[2]),
        m(q[0]),
        m(q[1]),
        m(q[2]),
        m(t[0]),
        m(t[1]),
        m(t[2]),
    )
    .0;
    if let Some(s) = filtered(v, perm) {
        return s;
    }
    let ([px, py, qx, qy, tx, ty], [pw, qw, tw]) =
        to_integers([p[0], p[1], q[0], q[1], t[0], t[1]], [p[2], q[2], t[2]]);
    bounded_poly(px, py, pw, qx, qy, qw, tx, ty, tw).signum()
}

// ---------------------------------------------------------------------------------------
// Constructions, evaluated in f64 with CGAL's formulas (`kernel_ftC2.h`) so that alpha
// comparisons round the way CGAL's `Alpha_shape_2` (with `ExactAlphaComparisonTag = false`)
// rounds them, up to the order in which the vertices of a face are passed.

/// Squared radius of the circle orthogonal to the three weighted points (may be negative).
pub(crate) fn squared_radius3(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> f64 {
    let dpx = p[0] - r[0];
    let dpy = p[1] - r[1];
    let dqx = q[0] - r[0];
    let dqy = q[1] - r[1];
    let dpp = dpx * dpx + dpy * dpy - p[2] + r[2];
    let dqq = dqx * dqx + dqy * dqy - q[2] + r[2];
    let det0 = dpx * dqy - dpy * dqx;
    let det1 = dpp * dqy - dpy * dqq;
    let det2 = dpx * dqq - dpp * dqx;
    (det1 * det1 + det2 * det2) / (4.0 * det0 * det0) - r[2]
}

/// Squared radius of the smallest circle orthogonal to two weighted points.
pub(crate) fn squared_radius2(p: [f64; 3], q: [f64; 3]) -> f64 {
    let dpz = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
    let t = dpz - p[2] + q[2];
    t * t / (4.0 * dpz) - q[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bigint_arithmetic() {
        let a = BigInt::from_parts(false, u64::MAX >> 11, 100);
        let b = BigInt::from_parts(true, 12345, 3);
        let s = a.clone() + b.clone() - a.clone();
        assert_eq!(s, b);
        assert_eq!((a.clone() * b.clone()).signum(), -1);
        assert_eq!((a.clone() - a.clone()).signum(), 0);
        assert_eq!((b.clone() * b).signum(), 1);
    }

    #[test]
    fn orientation_near_degenerate() {
        // Points on the line y = x, perturbed by one ulp: the float determinant of the
        // translated coordinates can be wrong, the exact path must not be.
        let a = [0.5, 0.5];
        let b = [12.0, 12.0];
        let c = [24.0, 24.0];
        assert_eq!(orient(a, b, c), 0);
        let c_up = [24.0, f64::from_bits(24.0f64.to_bits() + 1)];
        assert_eq!(orient(a, b, c_up), 1);
        let c_dn = [24.0, f64::from_bits(24.0f64.to_bits() - 1)];
        assert_eq!(orient(a, b, c_dn), -1);
        // Shewchuk's classic: tiny offsets around 0.5
        for i in 0..64 {
            let x = 0.5 + i as f64 * f64::EPSILON;
            let s = orient([x, 0.5], [12.0, 12.0], [24.0, 24.0]);
            let expect = if i == 0 { 0 } else { -1 };
            assert_eq!(s, expect, "i = {i}");
        }
    }

    #[test]
    fn power4_cocircular_and_weights() {
        // Unit square corners, zero weights: the fourth corner is on the circle.
        let p = [0.0, 0.0, 0.0];
        let q = [1.0, 0.0, 0.0];
        let r = [1.0, 1.0, 0.0];
        assert_eq!(power4(p, q, r, [0.0, 1.0, 0.0]), 0);
        assert_eq!(power4(p, q, r, [0.5, 0.5, 0.0]), 1);
        assert_eq!(power4(p, q, r, [3.0, 3.0, 0.0]), -1);
        // equal weights change nothing
        let w = 0.3;
        assert_eq!(
            power4([0.0, 0.0, w], [1.0, 0.0, w], [1.0, 1.0, w], [0.0, 1.0, w]),
            0
        );
        // a heavier fourth point is in conflict, a lighter one is not
        assert_eq!(
            power4(
                [0.0, 0.0, w],
                [1.0, 0.0, w],
                [1.0, 1.0, w],
                [0.0, 1.0, 0.31]
            ),
            1
        );
        assert_eq!(
            power4(
                [0.0, 0.0, w],
                [1.0, 0.0, w],
                [1.0, 1.0, w],
                [0.0, 1.0, 0.29]
            ),
            -1
        );
        // scaled to millimetres (non-representable decimal inputs stay consistent)
        let s = 4e-4;
        let a = power4(
            [0.0, 0.0, s * s],
            [s, 0.0, s * s],
            [s, s, s * s],
            [0.0, s, s * s],
        );
        assert_eq!(a, 0, "translation-invariant polynomial on exact inputs");
    }

    #[test]
    fn bounded_and_power3() {
        // segment (0,0)-(2,0), zero weights: smallest circle centre (1,0), radius 1
        let p = [0.0, 0.0, 0.0];
        let q = [2.0, 0.0, 0.0];
        assert_eq!(bounded(p, q, [1.0, 0.5, 0.0]), 1);
        assert_eq!(bounded(p, q, [1.0, 1.0, 0.0]), 0);
        assert_eq!(bounded(p, q, [1.0, 1.5, 0.0]), -1);
        assert_eq!(power3(p, q, [1.0, 0.0, 0.0]), 1);
        assert_eq!(power3(p, q, [3.0, 0.0, 0.0]), -1);
        assert_eq!(power3(p, q, [2.0, 0.0, 0.0]), 0);
        // sign symmetric under swapping p and q (CGAL multiplies by compare(p, q))
        assert_eq!(power3(q, p, [1.0, 0.0, 0.0]), 1);
        assert_eq!(power3([0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 1.0, 0.0]), 1);
    }

    #[test]
    fn radii() {
        // three unit-distance equal disks: circumradius² = 1/3, minus w
        let w = 0.04;
        let h = 3f64.sqrt() / 2.0;
        let r2 = squared_radius3([0.0, 0.0, w], [1.0, 0.0, w], [0.5, h, w]);
        assert!((r2 - (1.0 / 3.0 - w)).abs() < 1e-14);
        let e2 = squared_radius2([0.0, 0.0, w], [1.0, 0.0, w]);
        assert!((e2 - (0.25 - w)).abs() < 1e-15);
    }
}
