//! Hot loops of the step, vectorised where it pays, with run-time CPU feature detection.
//!
//! The library is built for the baseline target (no `target-cpu=native`); on x86-64 the
//! pure-arithmetic part of a loop is compiled a second and third time inside
//! `#[target_feature]` functions (AVX-512F, AVX2) and chosen once per call with
//! `is_x86_feature_detected!`. The arithmetic is written without fused multiply-adds and uses
//! only correctly rounded IEEE operations (+ − × ÷ √), so every path gives bit-identical
//! results: a trajectory does not depend on which instruction set the machine has.

use crate::interactions::dipole;

/// Longest piece of one grain's row evaluated at once.
const SEGMENT: usize = 128;
/// Entries of a block: several padded segments, evaluated in one vector loop.
const BLOCK: usize = 512;
/// Fixed number of partial sums of a grain's own force (a multiple of every vector width).
const LANES: usize = 8;

/// The list and the per-grain arrays the block gathers from: `second`, x, y, q.
type Grains<'a> = (&'a [u32], &'a [f64], &'a [f64], &'a [f64]);

/// Most segments in a block (each takes at least one lane group).
const SEGMENTS: usize = BLOCK / LANES;

/// Scratch of one block of dipole pairs.
struct DipoleBlock {
    dx: [f64; BLOCK],
    dy: [f64; BLOCK],
    qq: [f64; BLOCK],
    fx: [f64; BLOCK],
    fy: [f64; BLOCK],
    /// Block entries `seg_start[s]..seg_start[s + 1]` form segment s.
    seg_start: [u32; SEGMENTS + 1],
    /// Sum of each segment's forces.
    seg_fx: [f64; SEGMENTS],
    seg_fy: [f64; SEGMENTS],
}

/// A piece of grain `i`'s row: list entries `lo..lo + len`, block entries `at..`.
#[derive(Clone, Copy, Default)]
struct Segment {
    i: u32,
    last: bool,
    lo: u32,
    len: u32,
    at: u32,
}

/// The segments of one block (a fixed array: no allocation in the step).
struct Segments {
    list: [Segment; SEGMENTS],
    len: usize,
}

/// Adds the dipole force of every listed pair closer than √`cut2` (m) to `fx`, `fy` (N):
/// Eq. (1) via [`dipole::pair_force_scaled`], with `q` the scaled moments. The list is in
/// rows: grain i pairs with `second[row_start[i]..row_start[i + 1]]`, all above i.
///
/// The rows are cut into segments of at most `SEGMENT` pairs, each padded to whole lanes of
/// 8 with pairs beyond the cutoff; segments fill a block, which is gathered and evaluated in
/// one vectorised call (pairs beyond the cutoff give exactly zero), then each pair's
/// force is added to its second grain in list order, and grain i loses the sum of its row:
/// per segment, 8 positional partial sums (pair k to sum k mod 8) combined in a fixed tree,
/// segments added in order. The order of every sum is fixed by the list alone, so every
/// instruction set gives the same bits.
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
    let (y, q, fx, fy) = (&y[..n], &q[..n], &mut fx[..n], &mut fy[..n]);
    // Every index is checked once here (a vectorised scan, cheaper than a check per load),
    // which makes the unchecked accesses below sound.
    assert!(second.iter().fold(0, |m, &j| m.max(j)) < n as u32 || second.is_empty());
    let mut b = DipoleBlock {
        dx: [0.0; BLOCK],
        dy: [0.0; BLOCK],
        qq: [0.0; BLOCK],
        fx: [0.0; BLOCK],
        fy: [0.0; BLOCK],
        seg_start: [0; SEGMENTS + 1],
        seg_fx: [0.0; SEGMENTS],
        seg_fy: [0.0; SEGMENTS],
    };
    let mut segments = Segments {
        list: [Segment::default(); SEGMENTS],
        len: 0,
    };
    let mut fill = 0;
    // Sum of the current row's segments evaluated so far (carried across blocks).
    let mut row_sum = (0.0, 0.0);
    let flush = |b: &mut DipoleBlock,
                 segments: &mut Segments,
                 fill: usize,
                 row_sum: &mut (f64, f64),
                 fx: &mut [f64],
                 fy: &mut [f64]| {
        let segs = &segments.list[..segments.len];
        for (k, s) in segs.iter().enumerate() {
            b.seg_start[k] = s.at;
        }
        b.seg_start[segs.len()] = fill as u32;
        simd.dipole_block(b, segs, (second, x, y, q), cut2);
        for (k, s) in segs.iter().enumerate() {
            let (lo, len, at) = (s.lo as usize, s.len as usize, s.at as usize);
            let forces = b.fx[at..at + len].iter().zip(&b.fy[at..at + len]);
            for (&j, (&fxk, &fyk)) in second[lo..lo + len].iter().zip(forces) {
                // SAFETY: j < n = fx.len() = fy.len(), checked on entry.
                unsafe {
                    *fx.get_unchecked_mut(j as usize) += fxk;
                    *fy.get_unchecked_mut(j as usize) += fyk;
                }
            }
            row_sum.0 += b.seg_fx[k];
            row_sum.1 += b.seg_fy[k];
            if s.last {
                fx[s.i as usize] -= row_sum.0;
                fy[s.i as usize] -= row_sum.1;
                *row_sum = (0.0, 0.0);
            }
        }
        segments.len = 0;
    };
    for i in 0..n {
        let (lo, hi) = (row_start[i] as usize, row_start[i + 1] as usize);
        let mut start = lo;
        while start < hi {
            let end = hi.min(start + SEGMENT);
            let padded = (end - start).div_ceil(LANES) * LANES;
            if fill + padded > BLOCK {
                flush(&mut b, &mut segments, fill, &mut row_sum, fx, fy);
                fill = 0;
            }
            let at = fill;
            // At most BLOCK / LANES segments fit in a block: the index cannot overflow.
            segments.list[segments.len] = Segment {
                i: i as u32,
                last: end == hi,
                lo: start as u32,
                len: (end - start) as u32,
                at: at as u32,
            };
            segments.len += 1;
            fill += padded;
            start = end;
        }
    }
    if fill > 0 {
        flush(&mut b, &mut segments, fill, &mut row_sum, fx, fy);
    }
}

/// Forces (on the second grains) of the block's first `segments` segments, zero beyond the
/// cutoff, and the sum of each segment: 8 positional partial sums (entry k to sum k mod 8),
/// combined in a fixed tree.
#[inline(always)]
fn dipole_block_generic(
    b: &mut DipoleBlock,
    segs: &[Segment],
    (second, x, y, q): Grains,
    cut2: f64,
) {
    for seg in segs {
        let (i, lo, len, at) = (
            seg.i as usize,
            seg.lo as usize,
            seg.len as usize,
            seg.at as usize,
        );
        let (xi, yi, qi) = (x[i], y[i], q[i]);
        let padded = len.div_ceil(LANES) * LANES;
        let js = &second[lo..lo + len];
        let (dx, dy, qq) = (
            &mut b.dx[at..at + len],
            &mut b.dy[at..at + len],
            &mut b.qq[at..at + len],
        );
        for k in 0..len {
            let j = js[k] as usize;
            // SAFETY: every j < n = x.len() = y.len() = q.len(), checked by the caller.
            unsafe {
                dx[k] = x.get_unchecked(j) - xi;
                dy[k] = y.get_unchecked(j) - yi;
                qq[k] = qi * q.get_unchecked(j);
            }
        }
        // Padding: a pair far beyond any cutoff, with no moment.
        for k in at + len..at + padded {
            b.dx[k] = 1.0;
            b.dy[k] = 0.0;
            b.qq[k] = 0.0;
        }
    }
    let segments = segs.len();
    for s in 0..segments {
        let (lo, hi) = (b.seg_start[s] as usize, b.seg_start[s + 1] as usize);
        let (mut sx, mut sy) = ([0.0f64; LANES], [0.0f64; LANES]);
        let chunks = b.dx[lo..hi]
            .chunks_exact(LANES)
            .zip(b.dy[lo..hi].chunks_exact(LANES))
            .zip(b.qq[lo..hi].chunks_exact(LANES))
            .zip(b.fx[lo..hi].chunks_exact_mut(LANES))
            .zip(b.fy[lo..hi].chunks_exact_mut(LANES));
        for ((((dx, dy), qq), fx), fy) in chunks {
            let dx: &[f64; LANES] = dx.try_into().unwrap();
            let dy: &[f64; LANES] = dy.try_into().unwrap();
            let qq: &[f64; LANES] = qq.try_into().unwrap();
            let fx: &mut [f64; LANES] = fx.try_into().unwrap();
            let fy: &mut [f64; LANES] = fy.try_into().unwrap();
            for l in 0..LANES {
                let r2 = dx[l] * dx[l] + dy[l] * dy[l];
                let (a, c) = dipole::pair_force_scaled(dx[l], dy[l], r2, qq[l]);
                let (a, c) = if r2 < cut2 { (a, c) } else { (0.0, 0.0) };
                fx[l] = a;
                fy[l] = c;
                sx[l] += a;
                sy[l] += c;
            }
        }
        b.seg_fx[s] = tree(sx);
        b.seg_fy[s] = tree(sy);
    }
}

/// The fixed combination of the 8 partial sums.
#[inline(always)]
fn tree(s: [f64; LANES]) -> f64 {
    ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]))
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

    /// Gathers and evaluates the block's segments; every index in `g.0` must be below the
    /// length of the per-grain slices (checked by `dipole_forces_with`).
    fn dipole_block(self, b: &mut DipoleBlock, segs: &[Segment], g: Grains, cut2: f64) {
        match self {
            Simd::Scalar => dipole_block_generic(b, segs, g, cut2),
            // SAFETY: the features were detected on this CPU by `Simd::detect`.
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => unsafe { x86::dipole_block_avx2(b, segs, g, cut2) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => unsafe { x86::dipole_block_avx512(b, segs, g, cut2) },
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{dipole_block_generic, DipoleBlock, Grains, Segment};

    #[target_feature(enable = "avx2")]
    pub(super) fn dipole_block_avx2(b: &mut DipoleBlock, s: &[Segment], g: Grains, c: f64) {
        dipole_block_generic(b, s, g, c)
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn dipole_block_avx512(b: &mut DipoleBlock, s: &[Segment], g: Grains, c: f64) {
        dipole_block_generic(b, s, g, c)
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
            // Rows of 0 to ~200 pairs: empty rows, partial lanes, several segments and blocks.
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
