//! The dipole pass written with AVX-512 and AVX2 intrinsics.
//!
//! Every lane does exactly the operations of the portable pass
//! ([`super::dipole_pass_generic`], with [`crate::interactions::dipole::pair_coefficients`]
//! and [`crate::interactions::dipole::inv_sqrt`]), in the same order and with the same
//! roundings (a fused multiply-add where the portable code calls `f64::mul_add`), so the three
//! paths give the same bits. They are written out instead of left to the compiler's
//! vectoriser, which loses the loop to scalar code after small changes (see
//! `benches/README.md`).

use std::arch::x86_64::*;

use super::{bounded, DipoleScratch, StripLayout, LANES};

/// `USED[l]`: all bits set in the lanes below l (l = 0..=8 used lanes of a group), as 8 i64:
/// the lane masks of the AVX2 passes.
static USED: [[i64; 8]; 9] = {
    let mut t = [[0i64; 8]; 9];
    let mut l = 0;
    while l <= 8 {
        let mut i = 0;
        while i < l {
            t[l][i] = -1;
            i += 1;
        }
        l += 1;
    }
    t
};

/// [`bounded::full_pass`] compiled with the FMA instruction (the same operations and bits).
///
/// # Safety
/// The CPU must have FMA.
#[target_feature(enable = "fma")]
pub(super) unsafe fn bounded_full_pass_fma(v: bounded::Pass<'_>) {
    bounded::full_pass(v)
}

/// [`bounded::update_pass`] with AVX2: a group of 8 partners as two halves of 4 lanes in
/// 256-bit registers (the second half skipped when the group uses 4 lanes or fewer), read and
/// written as whole vectors, the forces at the old and the new reference side by side. Every
/// lane does the portable pass's operations in its order, so the bits are the same: a skipped
/// half would only add +0 to sums that are never −0 (they start at +0, and x − x = +0).
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn bounded_update_pass_avx2(v: bounded::Pass<'_>) -> u64 {
    v.checked_len();
    let (starts, groups) = (v.layout.group_start(), v.layout.groups());
    let (xr, yr, q) = (v.xr.as_mut_ptr(), v.yr.as_mut_ptr(), v.q.as_ptr());
    let (sfx, sfy) = (v.sum_fx.as_mut_ptr(), v.sum_fy.as_mut_ptr());
    let (one, half_c, three_eighths, minus_five, two) = (
        _mm256_set1_pd(1.0),
        _mm256_set1_pd(0.5),
        _mm256_set1_pd(0.375),
        _mm256_set1_pd(-5.0),
        _mm256_set1_pd(2.0),
    );
    let ones_f32 = _mm_set1_ps(1.0);
    let cut2 = _mm256_set1_pd(v.cut2);
    // `pair_force` on 4 lanes; `used` masks the lanes (all bits set or clear).
    let force = |xj: __m256d, yj: __m256d, qq: __m256d, x: __m256d, y: __m256d, used: __m256d| {
        let dx = _mm256_sub_pd(xj, x);
        let dy = _mm256_sub_pd(yj, y);
        let dy2 = _mm256_mul_pd(dy, dy);
        let r2 = _mm256_fmadd_pd(dx, dx, dy2);
        let keep = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, cut2), used);
        let guess = _mm_div_ps(ones_f32, _mm_sqrt_ps(_mm256_cvtpd_ps(r2)));
        let y0 = _mm256_cvtps_pd(guess);
        let e = _mm256_fnmadd_pd(_mm256_mul_pd(r2, y0), y0, one);
        let p = _mm256_fmadd_pd(e, _mm256_fmadd_pd(e, three_eighths, half_c), one);
        let inv_r = _mm256_mul_pd(y0, p);
        let inv_r2 = _mm256_mul_pd(inv_r, inv_r);
        let pre = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(qq, inv_r2), inv_r2), inv_r);
        let radial = _mm256_fmadd_pd(minus_five, _mm256_mul_pd(dy2, inv_r2), one);
        let a = _mm256_mul_pd(pre, radial);
        let c = _mm256_fmadd_pd(two, pre, a);
        // Masked lanes: +0 (all bits clear), as the portable pass's 0.0.
        (
            _mm256_and_pd(_mm256_mul_pd(a, dx), keep),
            _mm256_and_pd(_mm256_mul_pd(c, dy), keep),
        )
    };
    let mut visited = 0u64;
    for &(k, xn, yn) in v.moved {
        let k = k as usize;
        let (xo, yo) = (_mm256_set1_pd(*xr.add(k)), _mm256_set1_pd(*yr.add(k)));
        let (xn_v, yn_v) = (_mm256_set1_pd(xn), _mm256_set1_pd(yn));
        let qk = _mm256_set1_pd(*q.add(k));
        let mut acc = [_mm256_setzero_pd(); 4];
        for g in &groups[starts[k] as usize..starts[k + 1] as usize] {
            visited += g.lanes as u64;
            let used = USED[g.lanes as usize].as_ptr();
            for h in 0..(1 + (g.lanes > 4) as usize) {
                let c = g.start as usize + 4 * h;
                let mask =
                    _mm256_castsi256_pd(_mm256_loadu_si256(used.add(4 * h) as *const __m256i));
                let (xj, yj) = (_mm256_loadu_pd(xr.add(c)), _mm256_loadu_pd(yr.add(c)));
                let qq = _mm256_mul_pd(qk, _mm256_loadu_pd(q.add(c)));
                let (nx, ny) = force(xj, yj, qq, xn_v, yn_v, mask);
                let (ox, oy) = force(xj, yj, qq, xo, yo, mask);
                let (dx, dy) = (_mm256_sub_pd(nx, ox), _mm256_sub_pd(ny, oy));
                _mm256_storeu_pd(sfx.add(c), _mm256_add_pd(_mm256_loadu_pd(sfx.add(c)), dx));
                _mm256_storeu_pd(sfy.add(c), _mm256_add_pd(_mm256_loadu_pd(sfy.add(c)), dy));
                acc[h] = _mm256_add_pd(acc[h], dx);
                acc[2 + h] = _mm256_add_pd(acc[2 + h], dy);
            }
        }
        let (mut sx, mut sy) = ([0.0f64; LANES], [0.0f64; LANES]);
        _mm256_storeu_pd(sx.as_mut_ptr(), acc[0]);
        _mm256_storeu_pd(sx.as_mut_ptr().add(4), acc[1]);
        _mm256_storeu_pd(sy.as_mut_ptr(), acc[2]);
        _mm256_storeu_pd(sy.as_mut_ptr().add(4), acc[3]);
        *sfx.add(k) -= super::tree(sx);
        *sfy.add(k) -= super::tree(sy);
        *xr.add(k) = xn;
        *yr.add(k) = yn;
    }
    visited
}

/// [`bounded::update_pass`] with AVX-512F: one group of 8 partners per 512-bit register, read
/// and written as whole vectors (a group's partners are consecutive sorted positions), the
/// forces at the old and the new reference side by side. Every lane does the portable pass's
/// operations in its order (dead lanes add +0, as there), so the bits are the same.
///
/// # Safety
/// The CPU must have AVX-512F and FMA.
#[target_feature(enable = "avx512f,fma")]
pub(super) unsafe fn bounded_update_pass_avx512(v: bounded::Pass<'_>) -> u64 {
    v.checked_len();
    let (starts, groups) = (v.layout.group_start(), v.layout.groups());
    let (xr, yr, q) = (v.xr.as_mut_ptr(), v.yr.as_mut_ptr(), v.q.as_ptr());
    let (sfx, sfy) = (v.sum_fx.as_mut_ptr(), v.sum_fy.as_mut_ptr());
    let (one, half_c, three_eighths, minus_five, two) = (
        _mm512_set1_pd(1.0),
        _mm512_set1_pd(0.5),
        _mm512_set1_pd(0.375),
        _mm512_set1_pd(-5.0),
        _mm512_set1_pd(2.0),
    );
    let ones_f32 = _mm256_set1_ps(1.0);
    let cut2 = _mm512_set1_pd(v.cut2);
    // The force on the partners (lanes) of one group from a grain at (x, y) with moment qk:
    // `pair_force` lane by lane.
    let force = |xj: __m512d, yj: __m512d, qq: __m512d, x: __m512d, y: __m512d, used| {
        let dx = _mm512_sub_pd(xj, x);
        let dy = _mm512_sub_pd(yj, y);
        let dy2 = _mm512_mul_pd(dy, dy);
        let r2 = _mm512_fmadd_pd(dx, dx, dy2);
        let keep = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(used, r2, cut2);
        let guess = _mm256_div_ps(ones_f32, _mm256_sqrt_ps(_mm512_cvtpd_ps(r2)));
        let y0 = _mm512_cvtps_pd(guess);
        let e = _mm512_fnmadd_pd(_mm512_mul_pd(r2, y0), y0, one);
        let p = _mm512_fmadd_pd(e, _mm512_fmadd_pd(e, three_eighths, half_c), one);
        let inv_r = _mm512_mul_pd(y0, p);
        let inv_r2 = _mm512_mul_pd(inv_r, inv_r);
        let pre = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(qq, inv_r2), inv_r2), inv_r);
        let radial = _mm512_fmadd_pd(minus_five, _mm512_mul_pd(dy2, inv_r2), one);
        let a = _mm512_mul_pd(pre, radial);
        let c = _mm512_fmadd_pd(two, pre, a);
        (
            _mm512_maskz_mul_pd(keep, a, dx),
            _mm512_maskz_mul_pd(keep, c, dy),
        )
    };
    let mut visited = 0u64;
    for &(k, xn, yn) in v.moved {
        let k = k as usize;
        let (xo, yo) = (_mm512_set1_pd(*xr.add(k)), _mm512_set1_pd(*yr.add(k)));
        let (xn_v, yn_v) = (_mm512_set1_pd(xn), _mm512_set1_pd(yn));
        let qk = _mm512_set1_pd(*q.add(k));
        let (mut ax, mut ay) = (_mm512_setzero_pd(), _mm512_setzero_pd());
        for g in &groups[starts[k] as usize..starts[k + 1] as usize] {
            let c = g.start as usize;
            visited += g.lanes as u64;
            let used: __mmask8 = ((1u32 << g.lanes) - 1) as __mmask8;
            let (xj, yj) = (_mm512_loadu_pd(xr.add(c)), _mm512_loadu_pd(yr.add(c)));
            let qq = _mm512_mul_pd(qk, _mm512_loadu_pd(q.add(c)));
            let (nx, ny) = force(xj, yj, qq, xn_v, yn_v, used);
            let (ox, oy) = force(xj, yj, qq, xo, yo, used);
            let (dx, dy) = (_mm512_sub_pd(nx, ox), _mm512_sub_pd(ny, oy));
            _mm512_storeu_pd(sfx.add(c), _mm512_add_pd(_mm512_loadu_pd(sfx.add(c)), dx));
            _mm512_storeu_pd(sfy.add(c), _mm512_add_pd(_mm512_loadu_pd(sfy.add(c)), dy));
            ax = _mm512_add_pd(ax, dx);
            ay = _mm512_add_pd(ay, dy);
        }
        let (mut sx, mut sy) = ([0.0f64; LANES], [0.0f64; LANES]);
        _mm512_storeu_pd(sx.as_mut_ptr(), ax);
        _mm512_storeu_pd(sy.as_mut_ptr(), ay);
        *sfx.add(k) -= super::tree(sx);
        *sfy.add(k) -= super::tree(sy);
        *xr.add(k) = xn;
        *yr.add(k) = yn;
    }
    visited
}

/// The number of grains n of one pass, after checking that the scratch holds x, y, q, fx,
/// fy of length n + LANES and the own sums of length n, and the layout a group range per
/// grain: what the pointer arithmetic of the passes relies on.
fn checked_len(layout: &StripLayout, s: &DipoleScratch) -> usize {
    let n = layout.order().len();
    assert!(s.x.len() >= n + LANES && s.y.len() >= n + LANES && s.q.len() >= n + LANES);
    assert!(s.fx.len() >= n + LANES && s.fy.len() >= n + LANES && s.own.len() >= n);
    assert!(layout.group_start().len() == n + 1);
    n
}

/// The pass with AVX-512F: one group of 8 lanes per 512-bit register.
///
/// # Safety
/// The CPU must have AVX-512F and FMA; every group of `layout` must lie within the scratch
/// (`start < n`, `lanes ≤ 8`): the invariant of `StripLayout`, checked at each of its builds.
#[target_feature(enable = "avx512f,fma")]
pub(super) unsafe fn dipole_pass_avx512(layout: &StripLayout, s: &mut DipoleScratch, cut2: f64) {
    let n = checked_len(layout, s);
    let (xs, ys, qs) = (s.x.as_ptr(), s.y.as_ptr(), s.q.as_ptr());
    let (fxs, fys) = (s.fx.as_mut_ptr(), s.fy.as_mut_ptr());
    let (one, half_c, three_eighths, minus_five, two) = (
        _mm512_set1_pd(1.0),
        _mm512_set1_pd(0.5),
        _mm512_set1_pd(0.375),
        _mm512_set1_pd(-5.0),
        _mm512_set1_pd(2.0),
    );
    let ones_f32 = _mm256_set1_ps(1.0);
    let cut2v = _mm512_set1_pd(cut2);
    for k in 0..n {
        let (xk, yk, qk) = (
            _mm512_set1_pd(*xs.add(k)),
            _mm512_set1_pd(*ys.add(k)),
            _mm512_set1_pd(*qs.add(k)),
        );
        let (mut sx, mut sy) = (_mm512_setzero_pd(), _mm512_setzero_pd());
        let groups = layout.group_start()[k] as usize..layout.group_start()[k + 1] as usize;
        for g in &layout.groups()[groups] {
            let c = g.start as usize;
            // The used lanes 0..lanes (lanes ≤ 8).
            let used: __mmask8 = ((1u32 << g.lanes) - 1) as __mmask8;
            let dx = _mm512_sub_pd(_mm512_loadu_pd(xs.add(c)), xk);
            let dy = _mm512_sub_pd(_mm512_loadu_pd(ys.add(c)), yk);
            let dy2 = _mm512_mul_pd(dy, dy);
            let r2 = _mm512_fmadd_pd(dx, dx, dy2);
            let keep = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(used, r2, cut2v);
            // inv_sqrt: single-precision guess, one third-order step.
            let guess = _mm256_div_ps(ones_f32, _mm256_sqrt_ps(_mm512_cvtpd_ps(r2)));
            let y0 = _mm512_cvtps_pd(guess);
            let e = _mm512_fnmadd_pd(_mm512_mul_pd(r2, y0), y0, one);
            let p = _mm512_fmadd_pd(e, _mm512_fmadd_pd(e, three_eighths, half_c), one);
            let inv_r = _mm512_mul_pd(y0, p);
            // pair_coefficients.
            let inv_r2 = _mm512_mul_pd(inv_r, inv_r);
            let qq = _mm512_mul_pd(qk, _mm512_loadu_pd(qs.add(c)));
            let pre = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(qq, inv_r2), inv_r2), inv_r);
            let radial = _mm512_fmadd_pd(minus_five, _mm512_mul_pd(dy2, inv_r2), one);
            let a = _mm512_maskz_mul_pd(keep, pre, radial);
            let cy = _mm512_maskz_fmadd_pd(keep, two, pre, a);
            let fx = _mm512_fmadd_pd(a, dx, _mm512_loadu_pd(fxs.add(c)));
            _mm512_storeu_pd(fxs.add(c), fx);
            let fy = _mm512_fmadd_pd(cy, dy, _mm512_loadu_pd(fys.add(c)));
            _mm512_storeu_pd(fys.add(c), fy);
            sx = _mm512_fmadd_pd(a, dx, sx);
            sy = _mm512_fmadd_pd(cy, dy, sy);
        }
        let own = s.own.as_mut_ptr().add(k) as *mut f64;
        _mm512_storeu_pd(own, sx);
        _mm512_storeu_pd(own.add(LANES), sy);
    }
    super::subtract_own_sums(s, n);
}

/// The pass with AVX2: one group of 8 lanes as two halves of 4 (lanes 0–3, 4–7) in 256-bit
/// registers, in two phases per chunk of a grain's groups. Phase 1 computes every half's r²,
/// lane mask and single-precision guess of 1/√r², and lists the halves that have a partner
/// within the cutoff, by half. Phase 2 computes the forces of the listed halves, the first
/// halves' list, then the second's. The guess's square root and division are the longest
/// latency of a half; done apart from the rest, they overlap with other halves instead of
/// stalling their own (−13 % on Zen 3, `benches/README.md`).
///
/// The bits are those of the portable pass. A half left out (the group uses 4 lanes or fewer,
/// or none of its partners is within the cutoff) would add +0 to forces that start at +0 and
/// are never −0. The lanes within the cutoff of one grain's halves are distinct sorted
/// positions (its ranges lie in distinct strips), so the order of the halves changes no
/// partner's sum; the grain's own sums keep the group order within each half, which is all
/// that the positional sums need.
///
/// # Safety
/// The CPU must have AVX2 and FMA; every group of `layout` must lie within the scratch
/// (`start < n`, `lanes ≤ 8`): the invariant of `StripLayout`, checked at each of its builds.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn dipole_pass_avx2(layout: &StripLayout, s: &mut DipoleScratch, cut2: f64) {
    let n = checked_len(layout, s);
    let (xs, ys, qs) = (s.x.as_ptr(), s.y.as_ptr(), s.q.as_ptr());
    let (fxs, fys) = (s.fx.as_mut_ptr(), s.fy.as_mut_ptr());
    let (one, half_c, three_eighths, minus_five, two) = (
        _mm256_set1_pd(1.0),
        _mm256_set1_pd(0.5),
        _mm256_set1_pd(0.375),
        _mm256_set1_pd(-5.0),
        _mm256_set1_pd(2.0),
    );
    let ones_f32 = _mm_set1_ps(1.0);
    let cut2v = _mm256_set1_pd(cut2);
    // One half-group's values between the two phases.
    #[derive(Clone, Copy)]
    struct Half {
        r2: __m256d,
        keep: __m256d,
        guess: __m128,
        offset: usize,
    }
    const CHUNK: usize = 16;
    let blank = Half {
        r2: _mm256_setzero_pd(),
        keep: _mm256_setzero_pd(),
        guess: _mm_setzero_ps(),
        offset: 0,
    };
    let mut halves = [[blank; CHUNK]; 2];
    for k in 0..n {
        let (xk, yk, qk) = (
            _mm256_set1_pd(*xs.add(k)),
            _mm256_set1_pd(*ys.add(k)),
            _mm256_set1_pd(*qs.add(k)),
        );
        let mut sums = [_mm256_setzero_pd(); 4];
        let groups = layout.group_start()[k] as usize..layout.group_start()[k + 1] as usize;
        for chunk in layout.groups()[groups].chunks(CHUNK) {
            // Phase 1: every half's r², lane mask and single-precision guess; the halves with
            // a partner within the cutoff listed by half (0: lanes 0–3, 1: lanes 4–7).
            let mut count = [0usize; 2];
            for g in chunk {
                let c = g.start as usize;
                let used = USED[g.lanes as usize].as_ptr();
                for h in 0..(1 + (g.lanes > 4) as usize) {
                    let o = c + 4 * h;
                    let dx = _mm256_sub_pd(_mm256_loadu_pd(xs.add(o)), xk);
                    let dy = _mm256_sub_pd(_mm256_loadu_pd(ys.add(o)), yk);
                    let r2 = _mm256_fmadd_pd(dx, dx, _mm256_mul_pd(dy, dy));
                    let keep = _mm256_and_pd(
                        _mm256_cmp_pd::<_CMP_LT_OQ>(r2, cut2v),
                        _mm256_castsi256_pd(_mm256_loadu_si256(used.add(4 * h) as *const __m256i)),
                    );
                    let i = count[h];
                    let slot = &mut halves[h][i];
                    slot.r2 = r2;
                    slot.keep = keep;
                    slot.guess = _mm_div_ps(ones_f32, _mm_sqrt_ps(_mm256_cvtpd_ps(r2)));
                    slot.offset = o;
                    // No partner of this half within the cutoff: it would add +0 everywhere.
                    count[h] = i + (_mm256_movemask_pd(keep) != 0) as usize;
                }
            }
            // Phase 2: the forces of the listed halves.
            for h in 0..2 {
                for half in &halves[h][..count[h]] {
                    let (o, r2, keep) = (half.offset, half.r2, half.keep);
                    let dx = _mm256_sub_pd(_mm256_loadu_pd(xs.add(o)), xk);
                    let dy = _mm256_sub_pd(_mm256_loadu_pd(ys.add(o)), yk);
                    let dy2 = _mm256_mul_pd(dy, dy);
                    let y0 = _mm256_cvtps_pd(half.guess);
                    let e = _mm256_fnmadd_pd(_mm256_mul_pd(r2, y0), y0, one);
                    let p = _mm256_fmadd_pd(e, _mm256_fmadd_pd(e, three_eighths, half_c), one);
                    let inv_r = _mm256_mul_pd(y0, p);
                    let inv_r2 = _mm256_mul_pd(inv_r, inv_r);
                    let qq = _mm256_mul_pd(qk, _mm256_loadu_pd(qs.add(o)));
                    let pre =
                        _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(qq, inv_r2), inv_r2), inv_r);
                    let radial = _mm256_fmadd_pd(minus_five, _mm256_mul_pd(dy2, inv_r2), one);
                    // Masked lanes: +0 (all bits clear), as the portable pass's 0.0.
                    let a = _mm256_and_pd(_mm256_mul_pd(pre, radial), keep);
                    let cy = _mm256_and_pd(_mm256_fmadd_pd(two, pre, a), keep);
                    let fx = _mm256_fmadd_pd(a, dx, _mm256_loadu_pd(fxs.add(o)));
                    _mm256_storeu_pd(fxs.add(o), fx);
                    let fy = _mm256_fmadd_pd(cy, dy, _mm256_loadu_pd(fys.add(o)));
                    _mm256_storeu_pd(fys.add(o), fy);
                    sums[h] = _mm256_fmadd_pd(a, dx, sums[h]);
                    sums[2 + h] = _mm256_fmadd_pd(cy, dy, sums[2 + h]);
                }
            }
        }
        let own = s.own.as_mut_ptr().add(k) as *mut f64;
        for (i, v) in sums.iter().enumerate() {
            _mm256_storeu_pd(own.add(4 * i), *v);
        }
    }
    super::subtract_own_sums(s, n);
}
