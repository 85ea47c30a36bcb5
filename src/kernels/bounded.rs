//! Error-bounded dipole forces: Eq. (1) evaluated at reference positions that stay within a
//! bound δ of the current ones, re-evaluated only for the pairs of grains that moved farther.
//!
//! Every grain i keeps a reference position r̃ᵢ and the running sum of the forces of its
//! pairs at the reference positions, Σⱼ F(r̃ᵢ − r̃ⱼ) (the paper's Eq. (1),
//! [`dipole::pair_coefficients`], zero at or beyond the cutoff). At every step, each grain
//! farther than δ from its reference (|rᵢ − r̃ᵢ| > δ) moves its reference to its current
//! position, and every pair it has is evaluated at the old and at the new reference: the
//! difference goes into both grains' sums (Newton's third law, exactly). The moved grains are
//! handled one after the other, each against its partners' references of that moment, so that
//! the changes telescope and a pair of two moved grains ends at the two new references.
//!
//! So at every step, every pair force is Eq. (1) at positions each within δ of the current
//! ones, and whether a pair is within the cutoff is decided at those positions too: δ = 0 is
//! the paper's model, every pair every step. The error of a pair force is at most
//! |∇F|·2δ ≤ 16 δ F/r (|∇F| ≤ 8 q₁q₂/r⁵ for |F| ≤ 2 q₁q₂/r⁴); `docs/dipole_update.md` measures
//! it along flowing piles.
//!
//! The old pair force is not stored: it is evaluated again from the same two references, which
//! gives the same bits as when it was added (the kernel is exactly antisymmetric), so no
//! per-pair memory is needed and a grain's partners are read as whole vectors from a both-way
//! [`StripLayout`] of the references' sorted order, like the exact pass. The running sums do not
//! drift: when grains are added, removed or frozen, when the moments change, and at the latest
//! every [`FULL_EVALUATION_INTERVAL`] steps, every reference is set to the current position and
//! every sum is evaluated afresh, so the sums carry the rounding of a bounded number of updates
//! (a test compares them with a full recomputation after 10⁶ steps of a flowing pile).
//!
//! Determinism: the moved grains are handled in the layout's sorted order, each one's partners
//! in the layout's groups of 8 lanes, with 8 positional partial sums combined in a fixed tree;
//! every path (the portable one here, and the AVX-512 one of `x86.rs`) does the same operations
//! in every lane, so trajectories do not depend on the instruction set.

use super::{tree, LANES};
use crate::interactions::dipole;
use crate::neighbors::StripLayout;

/// Steps of incremental updates after which every sum is evaluated afresh (bounds the
/// rounding the running sums can gather; a full evaluation costs about one exact step).
pub(crate) const FULL_EVALUATION_INTERVAL: u64 = 10_000;

/// The cache of the bounded dipole forces (see the module doc).
#[derive(Clone, Debug, Default)]
pub(crate) struct BoundedDipoles {
    /// Both-way layout of the positions at its last build (reach: cutoff + skin + 2δ, so that
    /// it holds every pair within the cutoff at the references, which lie within δ of the
    /// positions, which lie within half the skin of the build's).
    layout: StripLayout,
    /// Whether the cache holds the sums of the current grains (cleared by `invalidate`).
    valid: bool,
    /// In the layout's sorted order, padded by [`LANES`] far, moment-free entries so that
    /// whole vectors load past the end: reference positions (m), scaled moments, running sums
    /// (N).
    xr: Vec<f64>,
    yr: Vec<f64>,
    q: Vec<f64>,
    sum_fx: Vec<f64>,
    sum_fy: Vec<f64>,
    /// Scratch: this step's positions in the sorted order (m), and the moved grains (sorted
    /// positions, with their old references).
    xs: Vec<f64>,
    ys: Vec<f64>,
    moved: Vec<(u32, f64, f64)>,
    /// Incremental updates since the last full evaluation.
    since_full: u64,
    /// The instruction set of the passes; `None`: this machine's widest (tests set others).
    simd: Option<super::Simd>,
    /// Diagnostics: references moved, pair evaluations, full evaluations (since creation).
    pub(crate) stats: BoundedStats,
}

/// Counters of the bounded dipole cache (diagnostics; not part of the physics).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoundedStats {
    /// Steps with an incremental update.
    pub steps: u64,
    /// Grain references moved, summed over the steps.
    pub moved_references: u64,
    /// Candidate partners visited by the moved grains (each evaluated at the old and the new
    /// reference), summed over the steps.
    pub pair_evaluations: u64,
    /// Full evaluations (cache invalidated, or the periodic refresh).
    pub full_evaluations: u64,
}

/// Padding of the sorted arrays (m): no moment, and masked out by every pass anyway.
const PAD_POSITION: f64 = 1.0;

impl BoundedDipoles {
    /// Forces a full evaluation at the next update (grains added, removed or frozen, moments
    /// changed).
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
        self.layout.invalidate();
    }

    /// Brings the cache to the current positions `x`, `y` (m) of the grains with scaled moments
    /// `q` (see [`dipole::scaled_moment`]) and adds every grain's magnetic force (N) to `fx`,
    /// `fy`. `cutoff` (m) is the interaction range, `skin` (m) the layout's margin, `bound`
    /// (m) the displacement bound δ, 0 ≤ δ < skin/2.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_forces(
        &mut self,
        x: &[f64],
        y: &[f64],
        q: &[f64],
        cutoff: f64,
        skin: f64,
        bound: f64,
        fx: &mut [f64],
        fy: &mut [f64],
    ) {
        let n = x.len();
        assert!(y.len() == n && q.len() == n && fx.len() == n && fy.len() == n);
        let reach = cutoff + skin + 2.0 * bound;
        let full = !self.valid
            || self.layout.order().len() != n
            || self.since_full >= FULL_EVALUATION_INTERVAL;
        if full {
            self.layout.invalidate();
            self.layout.update_both_ways(x, y, reach, skin);
            self.full_evaluation(x, y, q, cutoff * cutoff);
        } else {
            if self.layout.is_stale(x, y, reach, skin) {
                self.rebuild_layout(x, y, reach, skin);
            }
            self.incremental_update(x, y, cutoff * cutoff, bound * bound);
        }
        for (k, &i) in self.layout.order().iter().enumerate() {
            fx[i as usize] += self.sum_fx[k];
            fy[i as usize] += self.sum_fy[k];
        }
    }

    /// References at the current positions; every sum evaluated afresh, pair by pair over the
    /// layout's forward groups (each pair once).
    fn full_evaluation(&mut self, x: &[f64], y: &[f64], q: &[f64], cut2: f64) {
        let order = self.layout.order();
        let n = order.len();
        let gather = |v: &mut Vec<f64>, src: &[f64], pad: f64| {
            v.clear();
            v.extend(order.iter().map(|&i| src[i as usize]));
            v.resize(n + LANES, pad);
        };
        gather(&mut self.xr, x, PAD_POSITION);
        gather(&mut self.yr, y, PAD_POSITION);
        gather(&mut self.q, q, 0.0);
        self.sum_fx.clear();
        self.sum_fx.resize(n + LANES, 0.0);
        self.sum_fy.clear();
        self.sum_fy.resize(n + LANES, 0.0);
        super::bounded_full_pass(
            self.simd,
            Pass {
                layout: &self.layout,
                xr: &mut self.xr,
                yr: &mut self.yr,
                q: &self.q,
                sum_fx: &mut self.sum_fx,
                sum_fy: &mut self.sum_fy,
                moved: &[],
                cut2,
            },
        );
        self.valid = true;
        self.since_full = 0;
        self.stats.full_evaluations += 1;
    }

    /// Rebuilds the layout at the current positions and carries the references and sums over
    /// to its new sorted order (no pair force changes: the layout only says where partners are).
    fn rebuild_layout(&mut self, x: &[f64], y: &[f64], reach: f64, skin: f64) {
        let n = x.len();
        // Per world index, from the old order: reference, sums, moment.
        let mut by_grain = vec![[0.0f64; 5]; n];
        for (k, &i) in self.layout.order().iter().enumerate() {
            by_grain[i as usize] = [
                self.xr[k],
                self.yr[k],
                self.sum_fx[k],
                self.sum_fy[k],
                self.q[k],
            ];
        }
        self.layout.update_both_ways(x, y, reach, skin);
        for (k, &i) in self.layout.order().iter().enumerate() {
            let [a, b, c, d, e] = by_grain[i as usize];
            (
                self.xr[k],
                self.yr[k],
                self.sum_fx[k],
                self.sum_fy[k],
                self.q[k],
            ) = (a, b, c, d, e);
        }
    }

    /// Moves the references of the grains farther than √`bound2` from theirs and re-evaluates
    /// their pairs.
    fn incremental_update(&mut self, x: &[f64], y: &[f64], cut2: f64, bound2: f64) {
        let order = self.layout.order();
        self.xs.clear();
        self.xs.extend(order.iter().map(|&i| x[i as usize]));
        self.ys.clear();
        self.ys.extend(order.iter().map(|&i| y[i as usize]));
        self.moved.clear();
        for k in 0..order.len() {
            let (dx, dy) = (self.xs[k] - self.xr[k], self.ys[k] - self.yr[k]);
            if dx.mul_add(dx, dy * dy) > bound2 {
                self.moved.push((k as u32, self.xs[k], self.ys[k]));
            }
        }
        self.stats.steps += 1;
        self.since_full += 1;
        if self.moved.is_empty() {
            return;
        }
        let visited = super::bounded_update_pass(
            self.simd,
            Pass {
                layout: &self.layout,
                xr: &mut self.xr,
                yr: &mut self.yr,
                q: &self.q,
                sum_fx: &mut self.sum_fx,
                sum_fy: &mut self.sum_fy,
                moved: &self.moved,
                cut2,
            },
        );
        self.stats.moved_references += self.moved.len() as u64;
        self.stats.pair_evaluations += visited;
    }

    /// The running sums (N) and the sums of a full evaluation at the same references (N), per
    /// grain in the world's order (for the test of drift); empty when the cache is not valid.
    pub(crate) fn sums_and_recomputed(&self, cutoff: f64) -> [Vec<f64>; 4] {
        if !self.valid {
            return Default::default();
        }
        let order = self.layout.order();
        let n = order.len();
        let mut fresh = self.clone();
        let (mut x, mut y, mut q) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (k, &i) in order.iter().enumerate() {
            (x[i as usize], y[i as usize], q[i as usize]) = (self.xr[k], self.yr[k], self.q[k]);
        }
        fresh.full_evaluation(&x, &y, &q, cutoff * cutoff);
        let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for (k, &i) in order.iter().enumerate() {
            let i = i as usize;
            out[0][i] = self.sum_fx[k];
            out[1][i] = self.sum_fy[k];
            out[2][i] = fresh.sum_fx[k];
            out[3][i] = fresh.sum_fy[k];
        }
        out
    }

    /// Saves the cache for a checkpoint.
    pub(crate) fn save(&self, w: &mut crate::checkpoint::Writer) {
        self.layout.save(w);
        w.bool(self.valid);
        for v in [&self.xr, &self.yr, &self.q, &self.sum_fx, &self.sum_fy] {
            w.f64s(v);
        }
        for v in [
            self.since_full,
            self.stats.steps,
            self.stats.moved_references,
            self.stats.pair_evaluations,
            self.stats.full_evaluations,
        ] {
            w.u64(v);
        }
    }

    /// Restores a cache saved by [`BoundedDipoles::save`] for `n` grains.
    pub(crate) fn load(
        r: &mut crate::checkpoint::Reader<'_>,
        n: usize,
    ) -> crate::Result<BoundedDipoles> {
        let layout = StripLayout::load(r)?;
        let valid = r.bool("dipole cache")?;
        let mut v: [Vec<f64>; 5] = Default::default();
        for a in v.iter_mut() {
            *a = r.f64s("dipole cache")?;
        }
        let mut s = [0u64; 5];
        for c in s.iter_mut() {
            *c = r.u64("dipole cache")?;
        }
        let [xr, yr, q, sum_fx, sum_fy] = v;
        let sizes_ok = [&xr, &yr, &q, &sum_fx, &sum_fy]
            .iter()
            .all(|a| a.len() == n + LANES);
        if valid && (layout.order().len() != n || !sizes_ok) {
            return Err(crate::Error::InvalidArgument(
                "checkpoint is corrupt: dipole cache".to_string(),
            ));
        }
        Ok(BoundedDipoles {
            layout,
            valid,
            xr,
            yr,
            q,
            sum_fx,
            sum_fy,
            since_full: s[0],
            stats: BoundedStats {
                steps: s[1],
                moved_references: s[2],
                pair_evaluations: s[3],
                full_evaluations: s[4],
            },
            ..BoundedDipoles::default()
        })
    }
}

/// What a pass reads and writes: the layout, the sorted and padded references, moments and
/// sums (length n + [`LANES`]), and the moved grains (sorted position, new reference).
pub(super) struct Pass<'a> {
    pub layout: &'a StripLayout,
    pub xr: &'a mut [f64],
    pub yr: &'a mut [f64],
    pub q: &'a [f64],
    pub sum_fx: &'a mut [f64],
    pub sum_fy: &'a mut [f64],
    pub moved: &'a [(u32, f64, f64)],
    pub cut2: f64,
}

impl Pass<'_> {
    /// The number of grains, after checking what the passes' whole-vector loads rely on: the
    /// padded lengths, a group range per grain, every group within the n sorted positions (the
    /// layout's invariant, checked at each of its builds), every moved grain a sorted position.
    pub(super) fn checked_len(&self) -> usize {
        let n = self.layout.order().len();
        for v in [&*self.xr, &*self.yr, self.q, &*self.sum_fx, &*self.sum_fy] {
            assert!(v.len() == n + LANES);
        }
        assert!(self.layout.group_start().len() == n + 1);
        assert!(self.layout.forward_end().len() == n);
        assert!(self.layout.group_start().last() == Some(&(self.layout.groups().len() as u32)));
        assert!(self.moved.iter().all(|&(k, _, _)| (k as usize) < n));
        n
    }
}

/// The force (N) on grain j from grain i at separation (dx, dy) = r̃ⱼ − r̃ᵢ (m), as the
/// coefficients of [`dipole::pair_coefficients`] multiplied out, +0 at or beyond the cutoff
/// √`cut2` (m) and where `live` is false.
#[inline(always)]
fn pair_force(dx: f64, dy: f64, qq: f64, cut2: f64, live: bool) -> (f64, f64) {
    let r2 = dx.mul_add(dx, dy * dy);
    let (a, c) = dipole::pair_coefficients(dy, r2, qq);
    if live && r2 < cut2 {
        (a * dx, c * dy)
    } else {
        (0.0, 0.0)
    }
}

/// Every sum from the references: for each sorted position k, its forward groups (partners
/// after it), lane by lane: the force on the partner added to its sum, and to k's 8 positional
/// partial sums, subtracted (combined by [`tree`]) once k's groups are done.
#[inline(always)]
pub(super) fn full_pass(v: Pass<'_>) {
    let n = v.checked_len();
    let (starts, ends, groups) = (
        v.layout.group_start(),
        v.layout.forward_end(),
        v.layout.groups(),
    );
    for k in 0..n {
        let (xk, yk, qk) = (v.xr[k], v.yr[k], v.q[k]);
        let (mut ax, mut ay) = ([0.0f64; LANES], [0.0f64; LANES]);
        for g in &groups[starts[k] as usize..ends[k] as usize] {
            let c = g.start as usize;
            for l in 0..LANES {
                let j = c + l;
                let live = l < g.lanes as usize;
                let (fx, fy) = pair_force(v.xr[j] - xk, v.yr[j] - yk, qk * v.q[j], v.cut2, live);
                v.sum_fx[j] += fx;
                v.sum_fy[j] += fy;
                ax[l] += fx;
                ay[l] += fy;
            }
        }
        v.sum_fx[k] -= tree(ax);
        v.sum_fy[k] -= tree(ay);
    }
}

/// The moved grains, one after the other in sorted order: grain k's partners (all its groups,
/// both ways), lane by lane, at k's old and new reference against the partner's reference of
/// this moment; the change of the force on the partner added to its sum and to k's 8 positional
/// partial sums, subtracted (combined by [`tree`]) once k's groups are done; then k's reference
/// moves. Returns the number of candidate partners visited.
#[inline(always)]
pub(super) fn update_pass(v: Pass<'_>) -> u64 {
    v.checked_len();
    let (starts, groups) = (v.layout.group_start(), v.layout.groups());
    let mut visited = 0;
    for &(k, xn, yn) in v.moved {
        let k = k as usize;
        let (xo, yo, qk) = (v.xr[k], v.yr[k], v.q[k]);
        let (mut ax, mut ay) = ([0.0f64; LANES], [0.0f64; LANES]);
        for g in &groups[starts[k] as usize..starts[k + 1] as usize] {
            let c = g.start as usize;
            visited += g.lanes as u64;
            for l in 0..LANES {
                let j = c + l;
                let live = l < g.lanes as usize;
                let qq = qk * v.q[j];
                let (nx, ny) = pair_force(v.xr[j] - xn, v.yr[j] - yn, qq, v.cut2, live);
                let (ox, oy) = pair_force(v.xr[j] - xo, v.yr[j] - yo, qq, v.cut2, live);
                let (dx, dy) = (nx - ox, ny - oy);
                v.sum_fx[j] += dx;
                v.sum_fy[j] += dy;
                ax[l] += dx;
                ay[l] += dy;
            }
        }
        v.sum_fx[k] -= tree(ax);
        v.sum_fy[k] -= tree(ay);
        v.xr[k] = xn;
        v.yr[k] = yn;
    }
    visited
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::{dipole_forces, DipoleScratch};
    use crate::rng::Rng;

    /// A slab of grains on a jittered lattice of spacing `a` (m): n grains, moments q.
    fn slab(rng: &mut Rng, n: usize, a: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let per_row = 40;
        let x = (0..n)
            .map(|i| (i % per_row) as f64 * a + rng.uniform_in(-0.1, 0.1) * a)
            .collect();
        let y = (0..n)
            .map(|i| (i / per_row) as f64 * a + rng.uniform_in(-0.1, 0.1) * a)
            .collect();
        let q = (0..n).map(|_| rng.uniform_in(0.8e-6, 1.2e-6)).collect();
        (x, y, q)
    }

    fn exact(x: &[f64], y: &[f64], q: &[f64], cutoff: f64) -> (Vec<f64>, Vec<f64>) {
        let mut layout = StripLayout::default();
        layout.update(x, y, cutoff, 0.0);
        let (mut fx, mut fy) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        let mut scratch = DipoleScratch::default();
        dipole_forces(
            &layout,
            &mut scratch,
            x,
            y,
            q,
            cutoff * cutoff,
            &mut fx,
            &mut fy,
        );
        (fx, fy)
    }

    /// The largest error the bound allows on each grain (N): for every pair closer than
    /// cutoff + 2δ at the current positions, |∇F|·2δ with |∇F| ≤ 8 q₁q₂/r⁵ at the closest
    /// separation the two reference positions allow (r − 2δ), plus, for a pair within 2δ of
    /// the cutoff, the whole force there, 2 q₁q₂/(cutoff − 2δ)⁴ (it may be counted on one side
    /// of the cutoff and not on the other).
    /// Also each grain's Σ|F_ij| (N) over its pairs within the cutoff (the scale of its
    /// rounding).
    fn allowed(x: &[f64], y: &[f64], q: &[f64], cutoff: f64, bound: f64) -> (Vec<f64>, Vec<f64>) {
        let n = x.len();
        let (mut b, mut abs) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for j in i + 1..n {
                let r = (x[j] - x[i]).hypot(y[j] - y[i]);
                if r >= cutoff + 2.0 * bound {
                    continue;
                }
                let qq = q[i] * q[j];
                if r < cutoff {
                    let f = 2.0 * qq / r.powi(4);
                    abs[i] += f;
                    abs[j] += f;
                }
                let mut e = 16.0 * bound * qq / (r - 2.0 * bound).powi(5);
                if (r - cutoff).abs() <= 2.0 * bound {
                    e += 2.0 * qq / (cutoff - 2.0 * bound).powi(4);
                }
                b[i] += e;
                b[j] += e;
            }
        }
        (b, abs)
    }

    /// 20 000 steps of every grain jiggling about its lattice site (each step a random
    /// displacement of up to 3δ, pulled back by 2 % of its offset) while the whole slab drifts
    /// by 2 lattice spacings (the layout is rebuilt many times): at every 500th step the forces
    /// the cache gives are within the bound of the exact forces at the current positions,
    /// grain by grain, and its running sums equal a full evaluation at its references to
    /// rounding.
    #[test]
    fn forces_stay_within_the_bound_and_the_sums_do_not_drift() {
        let mut rng = Rng::new(17);
        let a = 0.8e-3;
        let (x0, y0, q) = slab(&mut rng, 400, a);
        let (mut x, mut y) = (x0.clone(), y0.clone());
        let (cutoff, skin, bound) = (6.25 * a, 0.5 * a, 1e-3 * a);
        let mut cache = BoundedDipoles::default();
        let (mut worst_ratio, mut worst_drift) = (0.0f64, 0.0f64);
        for step in 0..20_000 {
            let drift = 2.0 * a * step as f64 / 20_000.0;
            for i in 0..x.len() {
                x[i] += rng.uniform_in(-3.0, 3.0) * bound - 0.02 * (x[i] - x0[i] - drift);
                y[i] += rng.uniform_in(-3.0, 3.0) * bound - 0.02 * (y[i] - y0[i]);
            }
            let (mut fx, mut fy) = (vec![0.0; x.len()], vec![0.0; x.len()]);
            cache.add_forces(&x, &y, &q, cutoff, skin, bound, &mut fx, &mut fy);
            if step % 500 != 499 {
                continue;
            }
            let (ex, ey) = exact(&x, &y, &q, cutoff);
            let (allow, scale) = allowed(&x, &y, &q, cutoff, bound);
            for i in 0..x.len() {
                let err = (fx[i] - ex[i]).hypot(fy[i] - ey[i]);
                // The bound, plus the rounding of two different summation orders (1e-12 of the
                // grain's Σ|F_ij|: about 100 terms of relative rounding 1e-16 each, and margin).
                assert!(
                    err <= allow[i] + 1e-12 * scale[i],
                    "step {step}, grain {i}: error {err} N over the bound {} N",
                    allow[i]
                );
                worst_ratio = worst_ratio.max(err / allow[i]);
            }
            let [sx, sy, rx, ry] = cache.sums_and_recomputed(cutoff);
            for i in 0..x.len() {
                let d = (sx[i] - rx[i]).abs().max((sy[i] - ry[i]).abs()) / scale[i];
                worst_drift = worst_drift.max(d);
            }
            // Drift: at most 10 000 incremental updates since the last full evaluation, each
            // adding a few roundings of pair-force changes (≤ 2e-16 of the grain's Σ|F_ij|
            // each) to a sum: 2e-12 of Σ|F_ij| even if they all had one sign. (They add up
            // like a random walk, ~1e-14, in practice.)
            assert!(
                worst_drift <= 2e-12,
                "drift {worst_drift} of the grain's Σ|F_ij|"
            );
        }
        let s = cache.stats;
        println!(
            "largest error / bound {worst_ratio:.3}, largest drift {worst_drift:e} of Σ|F_ij|, {} full \
             evaluations, {} references moved",
            s.full_evaluations, s.moved_references
        );
        // The walk must have exercised what the test is about.
        assert!(s.moved_references > 1_000_000 && s.full_evaluations >= 2);
        // 2 spacings of drift with half a skin of 0.25 spacings: about 8 rebuilds.
        assert!(
            cache.layout.rebuilds >= 5,
            "{} rebuilds",
            cache.layout.rebuilds
        );
        assert!(
            worst_ratio > 0.01,
            "the bound was never approached: {worst_ratio}"
        );
    }

    /// δ = 0 is the exact model: every grain that moved at all re-evaluates its pairs, and the
    /// forces equal the exact pass's to rounding at every step.
    #[test]
    fn a_zero_bound_is_the_exact_model() {
        let mut rng = Rng::new(3);
        let a = 0.8e-3;
        let (mut x, mut y, q) = slab(&mut rng, 300, a);
        let (cutoff, skin) = (6.25 * a, 0.5 * a);
        let mut cache = BoundedDipoles::default();
        for _ in 0..200 {
            for i in 0..x.len() {
                x[i] += rng.uniform_in(-1e-6, 1e-6);
                y[i] += rng.uniform_in(-1e-6, 1e-6);
            }
            let (mut fx, mut fy) = (vec![0.0; x.len()], vec![0.0; x.len()]);
            cache.add_forces(&x, &y, &q, cutoff, skin, 0.0, &mut fx, &mut fy);
            let (ex, ey) = exact(&x, &y, &q, cutoff);
            let scale = ex.iter().chain(&ey).fold(0.0f64, |m, f| m.max(f.abs()));
            for i in 0..x.len() {
                // Two summation orders of ~100 terms each: rounding only.
                assert!((fx[i] - ex[i]).abs() <= 1e-12 * scale);
                assert!((fy[i] - ey[i]).abs() <= 1e-12 * scale);
            }
        }
    }

    /// Every instruction set gives the bits of the portable pass.
    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let run = |simd: Option<super::super::Simd>| {
            let mut rng = Rng::new(8);
            let a = 0.8e-3;
            let (mut x, mut y, q) = slab(&mut rng, 300, a);
            let mut cache = BoundedDipoles {
                simd,
                ..BoundedDipoles::default()
            };
            let mut bits = Vec::new();
            for _ in 0..300 {
                for i in 0..x.len() {
                    x[i] += rng.uniform_in(-2e-6, 2e-6);
                    y[i] += rng.uniform_in(-2e-6, 2e-6);
                }
                let (mut fx, mut fy) = (vec![0.0; x.len()], vec![0.0; x.len()]);
                cache.add_forces(&x, &y, &q, 6.25 * a, 0.5 * a, 5e-4 * a, &mut fx, &mut fy);
                bits.extend(fx.iter().chain(&fy).map(|f| f.to_bits()));
            }
            bits
        };
        let scalar = run(Some(super::super::Simd::Scalar));
        assert_eq!(
            run(None),
            scalar,
            "the widest path differs from the scalar one"
        );
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            assert_eq!(run(Some(super::super::Simd::Avx2)), scalar);
        }
    }
}
