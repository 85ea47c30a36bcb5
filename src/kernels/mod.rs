//! Hot loops of the step, vectorised where it pays, with run-time CPU feature detection.
//!
//! The library is built for the baseline target (no `target-cpu=native`). The dipole pass
//! exists as portable code ([`dipole_pass_generic`], the scalar path and the reference) and,
//! on x86-64, as AVX-512F and AVX2 intrinsics (`x86.rs`), chosen once per process with
//! `is_x86_feature_detected!` (or narrowed by `MAGPILE_SIMD`). The arithmetic uses only
//! correctly rounded IEEE operations (+ − × ÷ √ and the fused multiply-add `f64::mul_add`, one
//! rounding by definition: a vector FMA instruction in the AVX2 and AVX-512 paths, which
//! require the FMA feature, and the C library's `fma` in the scalar path), the same ones in the
//! same order in every lane of every path, so every path gives bit-identical results: a
//! trajectory does not depend on which instruction set the machine has.

use crate::interactions::dipole;
use crate::neighbors::{StripLayout, GROUP_LANES};

mod bounded;
pub(crate) use bounded::BoundedDipoles;
pub use bounded::BoundedStats;

/// Vector width of the kernel's loops, and number of partial sums of a grain's own force.
const LANES: usize = GROUP_LANES;
// `tree` is written out for 8 lanes.
const _: () = assert!(LANES == 8);

/// The dipole pass's per-step copies of the grains in the layout's sorted order, padded by
/// one lane group so that whole vectors can be loaded past a range's end.
#[derive(Clone, Debug, Default)]
pub(crate) struct DipoleScratch {
    x: Vec<f64>,
    y: Vec<f64>,
    q: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    /// Per sorted position: the grain's own-force partial sums, x in lanes 0..LANES and y in
    /// LANES..2 LANES, combined by [`tree`] after the pair loop.
    own: Vec<[f64; 2 * LANES]>,
}

/// Adds the dipole force of every pair of the layout closer than √`cut2` (m) to `fx`, `fy`
/// (N): Eq. (1) via [`dipole::pair_coefficients`], with `q` the scaled moments.
///
/// The grains are copied into the layout's sorted order; for each grain k, its groups (its
/// ranges of partners cut into runs of 8 sorted positions) are evaluated in order (a group's
/// unused lanes, and lanes beyond the cutoff, give exactly zero), each partner's force is
/// added to it with vector loads and stores, and k loses the sum of its pairs: 8 positional
/// partial sums (group lane l to sum l) over its groups in order, combined in a fixed tree.
/// Every sum's order is fixed by the layout alone, so every instruction set gives the same
/// bits.
#[allow(clippy::too_many_arguments)]
pub(crate) fn dipole_forces(
    layout: &StripLayout,
    scratch: &mut DipoleScratch,
    x: &[f64],
    y: &[f64],
    q: &[f64],
    cut2: f64,
    fx: &mut [f64],
    fy: &mut [f64],
) {
    dipole_forces_with(Simd::detect(), layout, scratch, x, y, q, cut2, fx, fy)
}

#[allow(clippy::too_many_arguments)]
fn dipole_forces_with(
    simd: Simd,
    layout: &StripLayout,
    s: &mut DipoleScratch,
    x: &[f64],
    y: &[f64],
    q: &[f64],
    cut2: f64,
    fx: &mut [f64],
    fy: &mut [f64],
) {
    let n = layout.order().len();
    assert!(x.len() == n && y.len() == n && q.len() == n && fx.len() == n && fy.len() == n);
    // Every group lies within the n sorted positions (the layout's invariant, checked at each
    // of its builds), so its LANES positions lie within the padded scratch: that makes the
    // unchecked loads of the pass sound. Every grain has its groups.
    assert!(layout.group_start().len() == n + 1);
    assert!(layout.group_start().last() == Some(&(layout.groups().len() as u32)));
    // Padding: far beyond any cutoff, with no moment (and masked out by index anyway).
    let fill = |v: &mut Vec<f64>, src: &[f64], pad: f64| {
        v.clear();
        v.extend(layout.order().iter().map(|&i| src[i as usize]));
        v.resize(n + LANES, pad);
    };
    fill(&mut s.x, x, 1.0);
    fill(&mut s.y, y, 0.0);
    fill(&mut s.q, q, 0.0);
    s.fx.clear();
    s.fx.resize(n + LANES, 0.0);
    s.fy.clear();
    s.fy.resize(n + LANES, 0.0);
    // Every grain's sums are overwritten by the pass: sized, not cleared.
    s.own.resize(n, [0.0; 2 * LANES]);
    simd.dipole_pass(layout, s, cut2);
    for (k, &i) in layout.order().iter().enumerate() {
        fx[i as usize] += s.fx[k];
        fy[i as usize] += s.fy[k];
    }
}

/// The pair loop over the layout's groups: the scalar path, and the reference that the
/// intrinsics of `x86.rs` reproduce lane by lane. `s` holds the sorted, padded copies (length
/// n + LANES) and every group lies within them (the layout's invariant).
fn dipole_pass_generic(layout: &StripLayout, s: &mut DipoleScratch, cut2: f64) {
    let n = layout.order().len();
    let (xs, ys, qs) = (&s.x[..n + LANES], &s.y[..n + LANES], &s.q[..n + LANES]);
    let (fxs, fys) = (&mut s.fx[..n + LANES], &mut s.fy[..n + LANES]);
    let own = &mut s.own[..n];
    let starts = &layout.group_start()[..n + 1];
    for k in 0..n {
        let (xk, yk, qk) = (xs[k], ys[k], qs[k]);
        // Own-force partial sums: x in lanes 0..LANES, y in LANES..2 LANES (one array, so
        // that the compiler keeps each half in one vector register).
        let mut sums = [0.0f64; 2 * LANES];
        for g in &layout.groups()[starts[k] as usize..starts[k + 1] as usize] {
            let c = g.start as usize;
            // SAFETY: c + LANES <= n + LANES = the scratch lengths (c < n: the layout's
            // invariant, checked at each of its builds).
            let (xj, yj, qj, fxj, fyj) = unsafe {
                (
                    &*(xs.as_ptr().add(c) as *const [f64; LANES]),
                    &*(ys.as_ptr().add(c) as *const [f64; LANES]),
                    &*(qs.as_ptr().add(c) as *const [f64; LANES]),
                    &mut *(fxs.as_mut_ptr().add(c) as *mut [f64; LANES]),
                    &mut *(fys.as_mut_ptr().add(c) as *mut [f64; LANES]),
                )
            };
            let (a, c, dx, dy) = pair_group(xk, yk, qk, xj, yj, qj, g.lanes as usize, cut2);
            add_product(fxj, &a, &dx);
            add_product(fyj, &c, &dy);
            for l in 0..LANES {
                sums[l] = a[l].mul_add(dx[l], sums[l]);
                sums[LANES + l] = c[l].mul_add(dy[l], sums[LANES + l]);
            }
        }
        own[k] = sums;
    }
    subtract_own_sums(s, n);
}

/// Subtracts every grain's own-force sums (`s.own`, combined by [`tree`]) from its force.
/// Grain k's force is complete once the grains before it have added theirs (its partners all
/// come after it), so subtracting its own sums after the pair loop gives the same bits as
/// right after its groups, and keeps the trees' shuffles out of that loop.
fn subtract_own_sums(s: &mut DipoleScratch, n: usize) {
    let (fxs, fys, own) = (&mut s.fx[..n], &mut s.fy[..n], &s.own[..n]);
    for k in 0..n {
        let (x, y) = own[k].split_at(LANES);
        fxs[k] -= tree(x.try_into().unwrap());
        fys[k] -= tree(y.try_into().unwrap());
    }
}

/// Forces on the partners of one group of LANES sorted positions from grain (xk, yk) with
/// scaled moment qk, as the coefficients (a, c) of [`dipole::pair_coefficients`] and the
/// separations (dx, dy): the force on lane l is (a·dx, c·dy), zero beyond the cutoff √`cut2`
/// (m) and in the lanes from `lanes` on (the group's unused ones).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_group(
    xk: f64,
    yk: f64,
    qk: f64,
    xj: &[f64; LANES],
    yj: &[f64; LANES],
    qj: &[f64; LANES],
    lanes: usize,
    cut2: f64,
) -> Lanes4 {
    let (mut a, mut c, mut dx, mut dy) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        (dx[l], dy[l]) = (xj[l] - xk, yj[l] - yk);
        let r2 = dx[l].mul_add(dx[l], dy[l] * dy[l]);
        let (fa, fc) = dipole::pair_coefficients(dy[l], r2, qk * qj[l]);
        let keep = l < lanes && r2 < cut2;
        a[l] = if keep { fa } else { 0.0 };
        c[l] = if keep { fc } else { 0.0 };
    }
    (a, c, dx, dy)
}

/// Four lane arrays.
type Lanes4 = ([f64; LANES], [f64; LANES], [f64; LANES], [f64; LANES]);

/// `acc += a·d`, lane by lane, with one rounding per lane (fused multiply-add).
#[inline(always)]
fn add_product(acc: &mut [f64; LANES], a: &[f64; LANES], d: &[f64; LANES]) {
    for l in 0..LANES {
        acc[l] = a[l].mul_add(d[l], acc[l]);
    }
}

/// The fixed combination of LANES partial sums, neighbours first:
/// ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7)) for 8 lanes.
#[inline(always)]
fn tree(mut s: [f64; LANES]) -> f64 {
    let mut width = LANES;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            s[l] = s[2 * l] + s[2 * l + 1];
        }
    }
    s[0]
}

/// The instruction set chosen for this machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Simd {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

/// The instruction set the dipole pass uses in this process: `"avx512"`, `"avx2"` or
/// `"scalar"` (the widest of this CPU, or the narrower one `MAGPILE_SIMD` asks for). Every
/// path gives the same bits; this is for reports of timing.
pub fn instruction_set() -> &'static str {
    match Simd::detect() {
        Simd::Scalar => "scalar",
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => "avx2",
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => "avx512",
    }
}

/// Checks the environment variable `MAGPILE_SIMD`: `Ok` if it is unset or names a path this
/// CPU has (`scalar`, or `avx2` on an x86-64 with AVX2 and FMA); otherwise a message saying
/// what was asked and what will be used instead. The engine itself never fails on it (it
/// uses the widest path instead); a program can call this to refuse a mistyped request.
pub fn check_simd_request() -> Result<(), String> {
    Simd::requested().map(|_| ())
}

impl Simd {
    /// The widest instruction set of this CPU, or a narrower one named by the environment
    /// variable `MAGPILE_SIMD` (`scalar`, `avx2`; for timing the paths of other machines, and
    /// for checking that they give the same bits). Read once per process; a request that
    /// cannot be met falls back to the widest (see [`check_simd_request`]).
    fn detect() -> Simd {
        static CHOSEN: std::sync::OnceLock<Simd> = std::sync::OnceLock::new();
        *CHOSEN.get_or_init(|| Simd::requested().unwrap_or_else(|_| Simd::widest()))
    }

    /// What `MAGPILE_SIMD` asks for, if this CPU has it.
    fn requested() -> Result<Simd, String> {
        let widest = Simd::widest();
        match std::env::var("MAGPILE_SIMD") {
            Err(std::env::VarError::NotPresent) => Ok(widest),
            Ok(v) if v == "scalar" => Ok(Simd::Scalar),
            #[cfg(target_arch = "x86_64")]
            Ok(v) if v == "avx2" && !matches!(widest, Simd::Scalar) => Ok(Simd::Avx2),
            #[cfg(target_arch = "x86_64")]
            Ok(v) if v == "avx2" => Err(
                "MAGPILE_SIMD=avx2, but this CPU lacks AVX2 or FMA; the scalar path is used".into(),
            ),
            Ok(v) => Err(format!(
                "MAGPILE_SIMD=`{v}` is not one of `scalar`, `avx2`; the widest path of this CPU \
                 is used"
            )),
            Err(std::env::VarError::NotUnicode(_)) => {
                Err("MAGPILE_SIMD is not valid UTF-8; the widest path of this CPU is used".into())
            }
        }
    }

    fn widest() -> Simd {
        #[cfg(target_arch = "x86_64")]
        {
            // Every vector path uses fused multiply-adds (the scalar path calls the correctly
            // rounded `fma` of the C library: the same bits, slower).
            if !std::arch::is_x86_feature_detected!("fma") {
                return Simd::Scalar;
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Simd::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Simd::Avx2;
            }
        }
        Simd::Scalar
    }

    /// Runs [`dipole_pass_generic`] with this instruction set (same preconditions).
    fn dipole_pass(self, layout: &StripLayout, s: &mut DipoleScratch, cut2: f64) {
        match self {
            Simd::Scalar => dipole_pass_generic(layout, s, cut2),
            // SAFETY: the features were detected on this CPU by `Simd::detect`.
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => unsafe { x86::dipole_pass_avx2(layout, s, cut2) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => unsafe { x86::dipole_pass_avx512(layout, s, cut2) },
        }
    }
}

/// [`bounded::full_pass`] on this machine: the same code, compiled with the FMA instruction
/// where the CPU has it (the portable build calls the C library's `fma`: the same bits).
fn bounded_full_pass(simd: Option<Simd>, v: bounded::Pass<'_>) {
    match simd.unwrap_or_else(Simd::detect) {
        Simd::Scalar => bounded::full_pass(v),
        // SAFETY: every vector path was chosen only on a CPU with FMA (`Simd::widest`).
        #[cfg(target_arch = "x86_64")]
        _ => unsafe { x86::bounded_full_pass_fma(v) },
    }
}

/// [`bounded::update_pass`] on this machine (the same bits on every path).
fn bounded_update_pass(simd: Option<Simd>, v: bounded::Pass<'_>) -> u64 {
    match simd.unwrap_or_else(Simd::detect) {
        Simd::Scalar => bounded::update_pass(v),
        // SAFETY: AVX2 and FMA were detected (`Simd::widest`).
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { x86::bounded_update_pass_avx2(v) },
        // SAFETY: AVX-512F and FMA were detected (`Simd::widest`).
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { x86::bounded_update_pass_avx512(v) },
    }
}

#[cfg(target_arch = "x86_64")]
mod x86;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn inv_sqrt_is_within_two_ulp_of_one_over_sqrt() {
        let mut rng = Rng::new(11);
        for _ in 0..100_000 {
            // Squared distances of the engine (1e-8 .. 1e-4 m²) and far beyond.
            let x = 10f64.powf(rng.uniform_in(-30.0, 30.0));
            let exact = 1.0 / x.sqrt();
            let got = dipole::inv_sqrt(x);
            assert!(
                (got - exact).abs() <= 2.0 * f64::EPSILON * exact,
                "{x}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn every_instruction_set_gives_the_scalar_bits_and_the_direct_sum() {
        let mut rng = Rng::new(5);
        let n = 3000;
        // A dense slab with empty regions and an outlier: many strips, short and long ranges.
        let mut x: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.06)).collect();
        let mut y: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.02)).collect();
        let q: Vec<f64> = (0..n).map(|_| rng.uniform_in(1e-6, 2e-6)).collect();
        x[7] = 0.5;
        y[7] = 0.3;
        let (cut, skin) = (0.005f64, 0.0005);
        let mut layout = StripLayout::default();
        layout.update(&x, &y, cut + skin, skin);
        let cut2 = cut * cut;
        let run = |simd: Simd| {
            let (mut fx, mut fy) = (vec![0.0; n], vec![0.0; n]);
            let mut scratch = DipoleScratch::default();
            dipole_forces_with(
                simd,
                &layout,
                &mut scratch,
                &x,
                &y,
                &q,
                cut2,
                &mut fx,
                &mut fy,
            );
            (fx, fy)
        };
        // The bits themselves (f64's == would take −0 for +0).
        let bits = |(fx, fy): (Vec<f64>, Vec<f64>)| {
            let b = |v: Vec<f64>| v.iter().map(|f| f.to_bits()).collect::<Vec<u64>>();
            (b(fx), b(fy))
        };
        let scalar = run(Simd::Scalar);
        assert_eq!(bits(run(Simd::detect())), bits(scalar.clone()));
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            assert_eq!(bits(run(Simd::Avx2)), bits(scalar.clone()));
        }
        // Every pair within the cutoff, summed pair by pair (brute force over all pairs):
        // equal to rounding, so the layout misses no pair and counts none twice.
        let (mut fx, mut fy) = (vec![0.0; n], vec![0.0; n]);
        let mut within = 0;
        for i in 0..n {
            for j in i + 1..n {
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                let r2 = dx * dx + dy * dy;
                if r2 < cut2 {
                    let (a, b) = dipole::pair_force_scaled(dx, dy, r2, q[i] * q[j]);
                    fx[j] += a;
                    fy[j] += b;
                    fx[i] -= a;
                    fy[i] -= b;
                    within += 1;
                }
            }
        }
        assert!(within > 100_000);
        let scale = fx.iter().chain(&fy).fold(0.0f64, |m, f| m.max(f.abs()));
        for (a, b) in scalar.0.iter().chain(&scalar.1).zip(fx.iter().chain(&fy)) {
            assert!((a - b).abs() <= 1e-13 * scale, "{a} vs {b}");
        }
        // The rectangle costs: candidates within a factor ~2 of the pairs within reach.
        let reach2 = (cut + skin) * (cut + skin);
        let mut within_reach = 0u64;
        for i in 0..n {
            for j in i + 1..n {
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                within_reach += u64::from(dx * dx + dy * dy <= reach2);
            }
        }
        let ratio = layout.candidates() as f64 / within_reach as f64;
        assert!((1.0..2.0).contains(&ratio), "{ratio}");
    }
}
