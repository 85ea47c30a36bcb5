//! Hot loops of the step, vectorised where it pays, with run-time CPU feature detection.
//!
//! The library is built for the baseline target (no `target-cpu=native`); on x86-64 the
//! pure-arithmetic part of a loop is compiled a second and third time inside
//! `#[target_feature]` functions (AVX-512F, AVX2) and chosen once per call with
//! `is_x86_feature_detected!`. The arithmetic is written without fused multiply-adds and uses
//! only correctly rounded IEEE operations (+ − × ÷ √), so every path gives bit-identical
//! results: a trajectory does not depend on which instruction set the machine has.

use crate::interactions::dipole;

/// Pairs of one grain processed per block: small enough that the scratch stays in L1.
const BLOCK: usize = 128;
/// Fixed number of partial sums of a grain's own force (a multiple of every vector width).
const LANES: usize = 8;

/// Scratch of one block of a grain's dipole pairs.
struct DipoleBlock {
    dx: [f64; BLOCK],
    dy: [f64; BLOCK],
    qj: [f64; BLOCK],
    fx: [f64; BLOCK],
    fy: [f64; BLOCK],
}

/// Adds the dipole force of every listed pair closer than √`cut2` (m) to `fx`, `fy` (N):
/// Eq. (1) via [`dipole::pair_force_scaled`], with `q` the scaled moments. The list is in
/// rows: grain i pairs with `second[row_start[i]..row_start[i + 1]]`, all above i.
///
/// Per row: gather the separations into a block (scalar), evaluate the block (vectorised;
/// pairs beyond the cutoff give exactly zero), add each pair's force to its second grain in
/// list order, and subtract from grain i the sum of the row's forces, accumulated in `LANES`
/// partial sums by position (pair k goes to sum k mod 8) and combined in a fixed tree. The
/// order of every sum is fixed by the list alone, so every instruction set gives the same
/// bits.
#[allow(clippy::too_many_arguments)]
pub(crate) fn dipole_forces(
    row_start: &[u32],
    second: &[u32],
    x: &[f64],
    y: &[f64],
    q: &[f64],
    cut2: f64,
    fx: &mut [f64],
    fy: &mut [f64],
) {
    dipole_forces_with(Simd::detect(), row_start, second, x, y, q, cut2, fx, fy)
}

#[allow(clippy::too_many_arguments)]
fn dipole_forces_with(
    simd: Simd,
    row_start: &[u32],
    second: &[u32],
    x: &[f64],
    y: &[f64],
    q: &[f64],
    cut2: f64,
    fx: &mut [f64],
    fy: &mut [f64],
) {
    let n = x.len();
    // One length for every per-grain slice: one bounds check per gathered index.
    let (y, q, fx, fy) = (&y[..n], &q[..n], &mut fx[..n], &mut fy[..n]);
    let mut b = DipoleBlock {
        dx: [0.0; BLOCK],
        dy: [0.0; BLOCK],
        qj: [0.0; BLOCK],
        fx: [0.0; BLOCK],
        fy: [0.0; BLOCK],
    };
    for i in 0..n {
        let (lo, hi) = (row_start[i] as usize, row_start[i + 1] as usize);
        if lo == hi {
            continue;
        }
        let (xi, yi, qi) = (x[i], y[i], q[i]);
        let (mut sx, mut sy) = (0.0, 0.0);
        for js in second[lo..hi].chunks(BLOCK) {
            for (k, &j) in js.iter().enumerate() {
                let j = j as usize;
                b.dx[k] = x[j] - xi;
                b.dy[k] = y[j] - yi;
                b.qj[k] = q[j];
            }
            let (bx, by) = simd.dipole_block(&mut b, js.len(), qi, cut2);
            for (k, &j) in js.iter().enumerate() {
                let j = j as usize;
                fx[j] += b.fx[k];
                fy[j] += b.fy[k];
            }
            sx += bx;
            sy += by;
        }
        fx[i] -= sx;
        fy[i] -= sy;
    }
}

/// Forces of the first `m` pairs of the block (on the second grains) and their sum.
#[inline(always)]
fn dipole_block_generic(b: &mut DipoleBlock, m: usize, qi: f64, cut2: f64) -> (f64, f64) {
    // Pad to whole lanes with pairs beyond the cutoff (zero force).
    let mp = m.div_ceil(LANES) * LANES;
    for k in m..mp {
        b.dx[k] = 1.0;
        b.dy[k] = 0.0;
        b.qj[k] = 0.0;
    }
    let (mut ax, mut ay) = ([0.0f64; LANES], [0.0f64; LANES]);
    let chunks = b.dx[..mp]
        .chunks_exact(LANES)
        .zip(b.dy[..mp].chunks_exact(LANES))
        .zip(b.qj[..mp].chunks_exact(LANES))
        .zip(b.fx[..mp].chunks_exact_mut(LANES))
        .zip(b.fy[..mp].chunks_exact_mut(LANES));
    for ((((dx, dy), qj), fx), fy) in chunks {
        let dx: &[f64; LANES] = dx.try_into().unwrap();
        let dy: &[f64; LANES] = dy.try_into().unwrap();
        let qj: &[f64; LANES] = qj.try_into().unwrap();
        let fx: &mut [f64; LANES] = fx.try_into().unwrap();
        let fy: &mut [f64; LANES] = fy.try_into().unwrap();
        for l in 0..LANES {
            let r2 = dx[l] * dx[l] + dy[l] * dy[l];
            let (a, c) = dipole::pair_force_scaled(dx[l], dy[l], r2, qi * qj[l]);
            let (a, c) = if r2 < cut2 { (a, c) } else { (0.0, 0.0) };
            fx[l] = a;
            fy[l] = c;
            ax[l] += a;
            ay[l] += c;
        }
    }
    let tree = |s: [f64; LANES]| ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
    (tree(ax), tree(ay))
}

/// The instruction set chosen for this machine.
#[derive(Clone, Copy, Debug)]
enum Simd {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Simd {
    fn detect() -> Simd {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Simd::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Simd::Avx2;
            }
        }
        Simd::Scalar
    }

    fn dipole_block(self, b: &mut DipoleBlock, m: usize, qi: f64, cut2: f64) -> (f64, f64) {
        match self {
            Simd::Scalar => dipole_block_generic(b, m, qi, cut2),
            // SAFETY: the features were detected on this CPU by `Simd::detect`.
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => unsafe { x86::dipole_block_avx2(b, m, qi, cut2) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => unsafe { x86::dipole_block_avx512(b, m, qi, cut2) },
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{dipole_block_generic, DipoleBlock};

    #[target_feature(enable = "avx2")]
    pub(super) fn dipole_block_avx2(b: &mut DipoleBlock, m: usize, qi: f64, c: f64) -> (f64, f64) {
        dipole_block_generic(b, m, qi, c)
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn dipole_block_avx512(
        b: &mut DipoleBlock,
        m: usize,
        qi: f64,
        c: f64,
    ) -> (f64, f64) {
        dipole_block_generic(b, m, qi, c)
    }
}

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
        let x: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.04)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.02)).collect();
        let q: Vec<f64> = (0..n).map(|_| rng.uniform_in(1e-6, 2e-6)).collect();
        let (mut row_start, mut second) = (vec![0u32], Vec::new());
        for i in 0..n {
            // Rows of 0 to ~200 pairs: empty rows, partial lanes and several blocks.
            for j in i + 1..(i + 1 + (i * 7) % 200).min(n) {
                second.push(j as u32);
            }
            row_start.push(second.len() as u32);
        }
        let cut2 = 0.005f64 * 0.005;
        let run = |simd: Simd| {
            let (mut fx, mut fy) = (vec![0.0; n], vec![0.0; n]);
            dipole_forces_with(
                simd, &row_start, &second, &x, &y, &q, cut2, &mut fx, &mut fy,
            );
            (fx, fy)
        };
        let scalar = run(Simd::Scalar);
        assert_eq!(run(Simd::detect()), scalar);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            assert_eq!(run(Simd::Avx2), scalar);
        }
        // The same forces summed pair by pair: equal to rounding.
        let (mut fx, mut fy) = (vec![0.0; n], vec![0.0; n]);
        let mut within = 0;
        for i in 0..n {
            for &j in &second[row_start[i] as usize..row_start[i + 1] as usize] {
                let j = j as usize;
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
        assert!(within > 10_000);
        let scale = fx.iter().chain(&fy).fold(0.0f64, |m, f| m.max(f.abs()));
        for (a, b) in scalar.0.iter().chain(&scalar.1).zip(fx.iter().chain(&fy)) {
            assert!((a - b).abs() <= 1e-13 * scale, "{a} vs {b}");
        }
    }
}
