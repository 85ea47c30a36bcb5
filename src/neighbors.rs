//! Cell grid (the paper's "grid based method") for contact and dipole pair search.
//!
//! The grains are sorted into square cells at least as wide as the interaction range; every
//! pair closer than the range then lies in the same or in adjacent cells. Each cell visits
//! itself and four of its eight neighbours (a half stencil), so every pair is seen exactly
//! once, in an order fixed by the positions alone (deterministic). Building costs O(n + cells)
//! with a counting sort; the search costs O(n) at fixed density.
//!
//! The step loop does not search every step: a [`PairList`] (Verlet list) keeps the pairs
//! closer than the interaction range plus a *skin*, found with the grid, and is rebuilt only
//! when some grain has moved more than half the skin since the last build (or when grains were
//! added, removed or frozen). Two grains that each moved less than skin/2 cannot have closed a
//! gap wider than the skin, so the list always holds every pair within range; the force loops
//! test the exact range on each listed pair, so the physics is the same as a search every
//! step.

/// A grid over the bounding box of the grains.
///
/// Dense while the box holds at most [`MAX_CELLS_PER_GRAIN`] cells per grain: a counting sort
/// into every cell, O(n + cells). A box larger than that (a grain far from the others, e.g.
/// one falling off the bottom's end with removal off) makes it *sparse*: only the occupied
/// cells are kept, sorted by (row, column), and the neighbours of a cell are found by binary
/// search, O(n log n). Both visit the same pairs in the same order (cells row by row, each
/// cell's own pairs, then east, north-west, north, north-east), with cells of exactly the
/// requested size.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    cell_size: f64,
    x0: f64,
    y0: f64,
    nx: usize,
    ny: usize,
    /// Dense: `start[c]..start[c + 1]` indexes `items` for cell c = cy·nx + cx. Sparse: the
    /// same for the c-th occupied cell.
    start: Vec<u32>,
    /// Grain indices sorted by cell.
    items: Vec<u32>,
    cell_of: Vec<u32>,
    /// Scratch fill pointers (kept to avoid allocating in the step loop).
    fill: Vec<u32>,
    /// Sparse only: the occupied cells' keys `cy << 32 | cx`, increasing (empty when dense).
    keys: Vec<u64>,
    /// Sparse only: scratch (key, grain) pairs of the sort.
    keyed: Vec<(u64, u32)>,
}

/// Largest number of cells per grain of a dense grid (a grain far from the others must not
/// make the grid huge): beyond it the grid is sparse. The strip layout doubles its strips'
/// height instead (correct, only slower).
const MAX_CELLS_PER_GRAIN: usize = 16;

/// Largest cell coordinate of a sparse grid: farther grains share the last cell (correct, as
/// clamping never separates two grains of adjacent cells, and a shared cell is only slower).
const MAX_SPARSE_COORD: u64 = (1 << 31) - 1;

impl CellGrid {
    /// Sorts the grains at (`x`, `y`) (m) into cells of at least `min_cell` (m).
    pub fn build(&mut self, x: &[f64], y: &[f64], min_cell: f64) {
        self.build_as(x, y, min_cell, true);
    }

    /// [`CellGrid::build`], dense only if `allow_dense` (tests compare the two).
    fn build_as(&mut self, x: &[f64], y: &[f64], min_cell: f64, allow_dense: bool) {
        let n = x.len();
        self.items.clear();
        self.cell_of.clear();
        if n == 0 {
            self.nx = 0;
            self.ny = 0;
            self.start.clear();
            self.start.push(0);
            return;
        }
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (x[0], x[0], y[0], y[0]);
        for i in 1..n {
            xmin = xmin.min(x[i]);
            xmax = xmax.max(x[i]);
            ymin = ymin.min(y[i]);
            ymax = ymax.max(y[i]);
        }
        let max_cells = (MAX_CELLS_PER_GRAIN * n).max(1024) as f64;
        let inv = 1.0 / min_cell;
        self.cell_size = min_cell;
        self.x0 = xmin;
        self.y0 = ymin;
        self.keys.clear();
        // Cell counts as floats first: a far outlier must not overflow the product.
        // (Divided, not multiplied by `inv`: the dense grid's size as it always was.)
        let (fx, fy) = (
            ((xmax - xmin) / min_cell).floor() + 1.0,
            ((ymax - ymin) / min_cell).floor() + 1.0,
        );
        if !(allow_dense && fx * fy <= max_cells) {
            self.build_sparse(x, y);
            return;
        }
        self.nx = fx as usize;
        self.ny = fy as usize;
        let cells = self.nx * self.ny;
        self.start.clear();
        self.start.resize(cells + 1, 0);
        for i in 0..n {
            let cx = (((x[i] - xmin) * inv) as usize).min(self.nx - 1);
            let cy = (((y[i] - ymin) * inv) as usize).min(self.ny - 1);
            let c = (cy * self.nx + cx) as u32;
            self.cell_of.push(c);
            self.start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.items.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..cells]);
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            self.items[self.fill[c] as usize] = i as u32;
            self.fill[c] += 1;
        }
    }

    /// The sparse build: grains sorted by (cell key, index), one run per occupied cell.
    fn build_sparse(&mut self, x: &[f64], y: &[f64]) {
        let inv = 1.0 / self.cell_size;
        let coord = |v: f64, origin: f64| (((v - origin) * inv) as u64).min(MAX_SPARSE_COORD);
        self.keyed.clear();
        self.keyed.extend((0..x.len()).map(|i| {
            let key = coord(y[i], self.y0) << 32 | coord(x[i], self.x0);
            (key, i as u32)
        }));
        self.keyed.sort_unstable();
        self.nx = 0;
        self.ny = 0;
        self.start.clear();
        for (k, &(key, i)) in self.keyed.iter().enumerate() {
            if self.keys.last() != Some(&key) {
                self.keys.push(key);
                self.start.push(k as u32);
            }
            self.items.push(i);
        }
        self.start.push(self.items.len() as u32);
    }

    /// Whether the last build made a sparse grid (diagnostics and tests).
    pub fn is_sparse(&self) -> bool {
        !self.keys.is_empty()
    }

    /// Calls `visit(i, j)` once for every unordered pair of grains in the same or adjacent
    /// cells (a superset of the pairs closer than the cell size).
    #[inline]
    pub fn for_each_candidate_pair(&self, mut visit: impl FnMut(usize, usize)) {
        if self.is_sparse() {
            self.for_each_candidate_pair_sparse(visit);
            return;
        }
        let (nx, ny) = (self.nx, self.ny);
        for cy in 0..ny {
            for cx in 0..nx {
                let c = cy * nx + cx;
                let here = &self.items[self.start[c] as usize..self.start[c + 1] as usize];
                for (a, &i) in here.iter().enumerate() {
                    for &j in &here[a + 1..] {
                        visit(i as usize, j as usize);
                    }
                }
                // Half stencil: east, and the three cells of the row above.
                let mut others = [usize::MAX; 4];
                if cx + 1 < nx {
                    others[0] = c + 1;
                }
                if cy + 1 < ny {
                    if cx > 0 {
                        others[1] = c + nx - 1;
                    }
                    others[2] = c + nx;
                    if cx + 1 < nx {
                        others[3] = c + nx + 1;
                    }
                }
                for &o in others.iter().filter(|&&o| o != usize::MAX) {
                    let there = &self.items[self.start[o] as usize..self.start[o + 1] as usize];
                    for &i in here {
                        for &j in there {
                            visit(i as usize, j as usize);
                        }
                    }
                }
            }
        }
    }

    /// The sparse grid's pairs, in the dense grid's order (see [`CellGrid`]).
    fn for_each_candidate_pair_sparse(&self, mut visit: impl FnMut(usize, usize)) {
        let keys = &self.keys;
        let cell = |c: usize| &self.items[self.start[c] as usize..self.start[c + 1] as usize];
        for (c, &key) in keys.iter().enumerate() {
            let here = cell(c);
            for (a, &i) in here.iter().enumerate() {
                for &j in &here[a + 1..] {
                    visit(i as usize, j as usize);
                }
            }
            let mut with = |there: &[u32]| {
                for &i in here {
                    for &j in there {
                        visit(i as usize, j as usize);
                    }
                }
            };
            let (cy, cx) = (key >> 32, key & 0xffff_ffff);
            // East: the next occupied cell, if it is the next column of this row.
            if cx < MAX_SPARSE_COORD && keys.get(c + 1) == Some(&(key + 1)) {
                with(cell(c + 1));
            }
            // The row above, columns cx − 1 ..= cx + 1, in increasing order.
            if cy < MAX_SPARSE_COORD {
                let row = (cy + 1) << 32;
                let lo = row | cx.saturating_sub(1);
                let hi = row | (cx + 1).min(MAX_SPARSE_COORD);
                let first = c + 1 + keys[c + 1..].partition_point(|&k| k < lo);
                for (o, &k) in keys.iter().enumerate().skip(first) {
                    if k > hi {
                        break;
                    }
                    with(cell(o));
                }
            }
        }
    }
}

/// A Verlet list: the pairs (i, j) of a grid search with range + skin, kept while no grain
/// has moved more than half the skin.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    /// First grain of each pair.
    pub first: Vec<u32>,
    /// Second grain of each pair.
    pub second: Vec<u32>,
    x_ref: Vec<f64>,
    y_ref: Vec<f64>,
    valid: bool,
    grid: CellGrid,
    /// The pairs of grain i (as first) are `row_start[i]..row_start[i + 1]`.
    pub row_start: Vec<u32>,
    /// Number of rebuilds so far (diagnostics).
    pub rebuilds: u64,
    /// Scratch of the counting sort.
    count: Vec<u32>,
    tmp_first: Vec<u32>,
    tmp_second: Vec<u32>,
}

impl PairList {
    /// Forces a rebuild at the next [`PairList::update`] (grains added, removed or frozen).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Whether some grain moved by `half_skin` (m) or more since the last build.
    fn stale(&self, x: &[f64], y: &[f64], half_skin: f64) -> bool {
        !self.valid || moved_by(x, y, &self.x_ref, &self.y_ref, half_skin)
    }

    /// Sorts the pairs (i < j) by i, then j: a canonical order that depends on the set of pairs
    /// alone, not on the cell size or the skin, so the force sums (and the trajectory bits) do
    /// not change when the list parameters are tuned. Two stable counting sorts, O(pairs + n);
    /// it also makes the loops walk the grain arrays forwards.
    fn sort(&mut self, n: usize) {
        let len = self.first.len();
        self.tmp_first.resize(len, 0);
        self.tmp_second.resize(len, 0);
        // By the second index, then (stably) by the first.
        counting_sort(
            n,
            &mut self.count,
            (&self.second, &self.first),
            (&mut self.tmp_second, &mut self.tmp_first),
        );
        counting_sort(
            n,
            &mut self.count,
            (&self.tmp_first, &self.tmp_second),
            (&mut self.first, &mut self.second),
        );
        self.row_start.clear();
        self.row_start.resize(n + 1, 0);
        for &i in &self.first {
            self.row_start[i as usize + 1] += 1;
        }
        for i in 0..n {
            self.row_start[i + 1] += self.row_start[i];
        }
    }

    /// Rebuilds the list if needed: keeps every candidate pair of a grid with cells of at
    /// least `cell` (m) for which `keep(i, j, r2)` holds (r2 the squared distance, m²).
    /// `cell` must cover the largest kept distance; `skin` (m) is the margin that `keep`
    /// adds to the interaction range. Returns whether it rebuilt.
    pub fn update(
        &mut self,
        x: &[f64],
        y: &[f64],
        cell: f64,
        skin: f64,
        mut keep: impl FnMut(usize, usize, f64) -> bool,
    ) -> bool {
        if !self.stale(x, y, 0.5 * skin) {
            return false;
        }
        self.first.clear();
        self.second.clear();
        self.grid.build(x, y, cell);
        let (first, second) = (&mut self.first, &mut self.second);
        self.grid.for_each_candidate_pair(|i, j| {
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            if keep(i, j, dx * dx + dy * dy) {
                first.push(i.min(j) as u32);
                second.push(i.max(j) as u32);
            }
        });
        self.sort(x.len());
        self.x_ref.clear();
        self.x_ref.extend_from_slice(x);
        self.y_ref.clear();
        self.y_ref.extend_from_slice(y);
        self.valid = true;
        self.rebuilds += 1;
        true
    }
}

/// Whether the grains at (`x`, `y`) are not the grains of the reference positions, or one of
/// them moved by `half_skin` (m) or more since.
fn moved_by(x: &[f64], y: &[f64], x_ref: &[f64], y_ref: &[f64], half_skin: f64) -> bool {
    if x.len() != x_ref.len() {
        return true;
    }
    let limit = half_skin * half_skin;
    let mut worst = 0.0f64;
    for i in 0..x.len() {
        let (dx, dy) = (x[i] - x_ref[i], y[i] - y_ref[i]);
        worst = worst.max(dx * dx + dy * dy);
    }
    // (A NaN position is not seen here: `max` skips it; the integrator reports it.)
    worst >= limit
}

/// Strips of height `reach / STRIPS_PER_REACH` cover the partners of a grain.
pub const STRIPS_PER_REACH: usize = 3;
/// Index ranges per grain in a [`StripLayout`]: its own strip and the strips above.
pub const RANGES: usize = 1 + STRIPS_PER_REACH;

/// Width of a [`PairGroup`]: the kernel's vector width (8 doubles, one AVX-512 register).
pub const GROUP_LANES: usize = 8;

/// Candidate partners `start .. start + lanes` (sorted positions, `0 < lanes ≤ GROUP_LANES`)
/// of one grain.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairGroup {
    pub start: u32,
    pub lanes: u32,
}

/// The dipole pass's neighbour structure: the grains sorted into horizontal strips of height
/// `reach / STRIPS_PER_REACH` and by x inside each strip, and, for every grain (in that sorted
/// order), [`RANGES`] ranges of sorted positions that hold every partner closer than `reach`
/// (m): the grains after it in its own strip with x ≤ x_i + reach, and in each of the strips
/// above, those with |x − x_i| ≤ √(reach² − gap²), gap the height of the strip's bottom above
/// grain i (or zero). Every pair within reach is covered exactly once (by
/// the grain that comes first in the sorted order) and every partner lies after its grain.
///
/// Unlike a pair list, the partners of a grain are *contiguous* in the sorted order, so the
/// kernel loads positions and adds forces with whole vectors instead of per-pair gathers and
/// scatters. The price is a staircase instead of a half disk: about 1.25 times as many
/// candidate pairs as pairs within reach (with three strips per reach), and the lanes of
/// partly used vector groups. Kept, like a Verlet list, until some grain has
/// moved half the skin (the caller's `reach` includes the skin). The sorted order depends on
/// the positions at the last build, which is why a checkpoint saves them.
#[derive(Clone, Debug, Default)]
pub struct StripLayout {
    /// Sorted position → grain index.
    order: Vec<u32>,
    /// Partners of sorted position k: `ranges[k * RANGES + r]` = [lo, hi) for r < RANGES,
    /// all above k.
    ranges: Vec<[u32; 2]>,
    /// The ranges cut into groups of [`GROUP_LANES`] sorted positions from each range's
    /// start (the last group of a range partly used), in the order of k and of its ranges.
    /// (Groups aligned to multiples of `GROUP_LANES`, so that one grain's vector stores and
    /// the next grain's loads of the same partners hit the same addresses, measured 12 %
    /// slower over the whole step than these: their front padding costs more lanes than the
    /// store-to-load forwarding saves.)
    ///
    /// Invariant, checked by every build and relied on by the kernels' unchecked loads: every
    /// group has `start + lanes ≤ n`, `1 ≤ lanes ≤ GROUP_LANES`. The fields are private to
    /// this module so that nothing else can break it.
    groups: Vec<PairGroup>,
    /// The groups of sorted position k are `group_start[k]..group_start[k + 1]`
    /// (`n + 1` entries, the last one `groups.len()`).
    group_start: Vec<u32>,
    /// Both-way layouts only: the groups of sorted position k with partners after it are
    /// `group_start[k]..forward_end[k]`, those before it `forward_end[k]..group_start[k + 1]`.
    forward_end: Vec<u32>,
    /// Whether every grain also has the ranges of its partners before it (its own strip
    /// before it and the strips below): each pair then appears twice, once from each side.
    both_ways: bool,
    x_ref: Vec<f64>,
    y_ref: Vec<f64>,
    reach: f64,
    valid: bool,
    /// Number of rebuilds so far (diagnostics).
    pub rebuilds: u64,
    /// Scratch: strip of each grain, first sorted position of each strip, sorted x.
    strip_of: Vec<u32>,
    strip_start: Vec<u32>,
    x_sorted: Vec<f64>,
}

impl StripLayout {
    /// Sorted position → grain index.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The candidate groups, in the order of the sorted positions (see the field's invariant:
    /// every group lies within the `n` sorted positions and has 1 to [`GROUP_LANES`] lanes).
    pub fn groups(&self) -> &[PairGroup] {
        &self.groups
    }

    /// The groups of sorted position k are `groups()[group_start()[k]..group_start()[k + 1]]`.
    pub fn group_start(&self) -> &[u32] {
        &self.group_start
    }

    /// Both-way layouts: the groups of sorted position k with partners after it end at
    /// `forward_end()[k]` (see [`StripLayout::update_both_ways`]).
    pub fn forward_end(&self) -> &[u32] {
        &self.forward_end
    }

    /// As [`StripLayout::update`], for a *both-way* layout: every grain's groups cover all its
    /// partners within reach, after it in the sorted order (`group_start()[k]..forward_end()[k]`,
    /// as in a one-way layout) and then before it (`forward_end()[k]..group_start()[k + 1]`),
    /// never the grain itself.
    pub fn update_both_ways(&mut self, x: &[f64], y: &[f64], reach: f64, skin: f64) -> bool {
        if !self.both_ways {
            self.both_ways = true;
            self.valid = false;
        }
        self.update(x, y, reach, skin)
    }

    /// Whether the next update with this `reach` and `skin` (m) would rebuild.
    pub fn is_stale(&self, x: &[f64], y: &[f64], reach: f64, skin: f64) -> bool {
        !(self.valid
            && self.reach == reach
            && !moved_by(x, y, &self.x_ref, &self.y_ref, 0.5 * skin))
    }

    /// Forces a rebuild at the next [`StripLayout::update`] (grains added or removed).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Candidate pairs of the layout (Σ over grains of their ranges' lengths).
    pub fn candidates(&self) -> u64 {
        self.ranges.iter().map(|r| (r[1] - r[0]) as u64).sum()
    }

    /// Rebuilds the layout for partners within `reach` (m) if it was invalidated, `reach`
    /// changed, or a grain moved by half of `skin` (m) since the last build. Returns whether
    /// it rebuilt.
    pub fn update(&mut self, x: &[f64], y: &[f64], reach: f64, skin: f64) -> bool {
        if self.valid
            && self.reach == reach
            && !moved_by(x, y, &self.x_ref, &self.y_ref, 0.5 * skin)
        {
            return false;
        }
        self.build(x, y, reach);
        self.rebuilds += 1;
        true
    }

    fn build(&mut self, x: &[f64], y: &[f64], reach: f64) {
        let n = x.len();
        self.reach = reach;
        self.valid = true;
        self.x_ref.clear();
        self.x_ref.extend_from_slice(x);
        self.y_ref.clear();
        self.y_ref.extend_from_slice(y);
        self.order.clear();
        self.ranges.clear();
        self.groups.clear();
        self.group_start.clear();
        self.group_start.push(0);
        self.forward_end.clear();
        if n == 0 {
            return;
        }
        let (ymin, ymax) = y
            .iter()
            .fold((y[0], y[0]), |(a, b), &v| (a.min(v), b.max(v)));
        // A hair taller than reach / S, so rounding cannot put a partner within reach more
        // than S strips up; taller strips stay correct (only slower), so a far outlier that
        // would need too many strips doubles the height instead.
        let mut height = reach / STRIPS_PER_REACH as f64 * (1.0 + 1e-9);
        let max_strips = (MAX_CELLS_PER_GRAIN * n).max(1024);
        while (ymax - ymin) / height >= max_strips as f64 {
            height *= 2.0;
        }
        let strips = ((ymax - ymin) / height) as usize + 1;
        let inv = 1.0 / height;
        self.strip_of.clear();
        self.strip_of.extend(
            y.iter()
                .map(|&v| (((v - ymin) * inv) as usize).min(strips - 1) as u32),
        );
        self.order.extend(0..n as u32);
        let strip_of = &self.strip_of;
        // A total order (strip, x, index): the layout is a function of the positions alone.
        self.order.sort_unstable_by(|&a, &b| {
            let (a, b) = (a as usize, b as usize);
            strip_of[a]
                .cmp(&strip_of[b])
                .then(x[a].total_cmp(&x[b]))
                .then(a.cmp(&b))
        });
        self.strip_start.clear();
        self.strip_start.resize(strips + 1, 0);
        for &s in strip_of {
            self.strip_start[s as usize + 1] += 1;
        }
        for s in 0..strips {
            self.strip_start[s + 1] += self.strip_start[s];
        }
        self.x_sorted.clear();
        self.x_sorted
            .extend(self.order.iter().map(|&i| x[i as usize]));
        let xs = &self.x_sorted;
        for k in 0..n {
            let s = strip_of[self.order[k] as usize] as usize;
            let (xk, end) = (xs[k], self.strip_start[s + 1] as usize);
            let yk = y[self.order[k] as usize];
            let own = k + 1 + xs[k + 1..end].partition_point(|&v| v <= xk + reach);
            self.ranges.push([k as u32 + 1, own as u32]);
            for t in s + 1..=s + STRIPS_PER_REACH {
                if t >= strips {
                    self.ranges.push([0, 0]);
                    continue;
                }
                let (a, b) = (
                    self.strip_start[t] as usize,
                    self.strip_start[t + 1] as usize,
                );
                // A partner in strip t is at least `gap` above grain k, so within reach only
                // if |dx| ≤ √(reach² − gap²): the higher strips need narrower x ranges. (The
                // margin covers the rounding of the strip index.)
                let gap = (ymin + t as f64 * height - yk - 1e-9 * reach).max(0.0);
                if gap >= reach {
                    self.ranges.push([0, 0]);
                    continue;
                }
                let half_width = (reach * reach - gap * gap).sqrt();
                let strip = &xs[a..b];
                let lo = a + strip.partition_point(|&v| v < xk - half_width);
                let hi = a + strip.partition_point(|&v| v <= xk + half_width);
                self.ranges.push([lo as u32, hi as u32]);
            }
            if self.both_ways {
                // The partners before k: its own strip before it, and the strips below.
                let a = self.strip_start[s] as usize;
                let lo = a + xs[a..k].partition_point(|&v| v < xk - reach);
                self.ranges.push([lo as u32, k as u32]);
                for d in 1..=STRIPS_PER_REACH {
                    if d > s {
                        self.ranges.push([0, 0]);
                        continue;
                    }
                    let t = s - d;
                    let (a, b) = (
                        self.strip_start[t] as usize,
                        self.strip_start[t + 1] as usize,
                    );
                    // A partner in strip t is at least `gap` below grain k.
                    let gap = (yk - (ymin + (t + 1) as f64 * height) - 1e-9 * reach).max(0.0);
                    if gap >= reach {
                        self.ranges.push([0, 0]);
                        continue;
                    }
                    let half_width = (reach * reach - gap * gap).sqrt();
                    let strip = &xs[a..b];
                    let lo = a + strip.partition_point(|&v| v < xk - half_width);
                    let hi = a + strip.partition_point(|&v| v <= xk + half_width);
                    self.ranges.push([lo as u32, hi as u32]);
                }
            }
        }
        let per_grain = if self.both_ways { 2 * RANGES } else { RANGES };
        for (k, r) in self.ranges.iter().enumerate() {
            let (lo, hi) = (r[0] as usize, r[1] as usize);
            if k % per_grain == RANGES {
                self.forward_end.push(self.groups.len() as u32);
            }
            for start in (lo..hi).step_by(GROUP_LANES) {
                self.groups.push(PairGroup {
                    start: start as u32,
                    lanes: (hi - start).min(GROUP_LANES) as u32,
                });
            }
            if k % per_grain == per_grain - 1 {
                self.group_start.push(self.groups.len() as u32);
                if !self.both_ways {
                    self.forward_end.push(self.groups.len() as u32);
                }
            }
        }
        // The invariant the kernels' unchecked loads rely on (true by construction: every
        // range lies in k + 1..n or is empty); checked here once per build, not per step.
        assert!(self.group_start.len() == n + 1 && self.forward_end.len() == n);
        assert!(self.groups.iter().all(|g| {
            g.lanes >= 1 && g.lanes as usize <= GROUP_LANES && (g.start + g.lanes) as usize <= n
        }));
    }

    /// Saves the layout for a checkpoint: the reference positions and reach it was built
    /// from, which determine it.
    pub(crate) fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.f64s(&self.x_ref);
        w.f64s(&self.y_ref);
        w.f64(self.reach);
        w.bool(self.valid);
        w.bool(self.both_ways);
        w.u64(self.rebuilds);
    }

    /// Restores a layout saved by [`StripLayout::save`], rebuilt from its reference positions.
    pub(crate) fn load(r: &mut crate::checkpoint::Reader<'_>) -> crate::Result<StripLayout> {
        let (x, y) = (r.f64s("strip layout")?, r.f64s("strip layout")?);
        let (reach, valid) = (r.f64("strip layout")?, r.bool("strip layout")?);
        let both_ways = r.bool("strip layout")?;
        let rebuilds = r.u64("strip layout")?;
        if x.len() != y.len() || reach.is_nan() || reach < 0.0 {
            return Err(crate::Error::InvalidArgument(
                "checkpoint is corrupt: inconsistent strip layout".into(),
            ));
        }
        let mut layout = StripLayout {
            both_ways,
            ..StripLayout::default()
        };
        if valid {
            layout.build(&x, &y, reach);
        }
        layout.rebuilds = rebuilds;
        Ok(layout)
    }
}

/// Stable counting sort of the pairs (`key[k]`, `other[k]`) by key (< `n`) into `out`.
fn counting_sort(
    n: usize,
    count: &mut Vec<u32>,
    (key, other): (&[u32], &[u32]),
    (out_key, out_other): (&mut [u32], &mut [u32]),
) {
    count.clear();
    count.resize(n + 1, 0);
    for &k in key {
        count[k as usize + 1] += 1;
    }
    for c in 0..n {
        count[c + 1] += count[c];
    }
    for (&k, &o) in key.iter().zip(other) {
        let slot = &mut count[k as usize];
        out_key[*slot as usize] = k;
        out_other[*slot as usize] = o;
        *slot += 1;
    }
}

impl PairList {
    /// Saves the list (pairs, row index, reference positions) for a checkpoint; the grid and
    /// the sort scratch are rebuilt on demand and not saved.
    pub(crate) fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.u32s(&self.first);
        w.u32s(&self.second);
        w.u32s(&self.row_start);
        w.f64s(&self.x_ref);
        w.f64s(&self.y_ref);
        w.bool(self.valid);
        w.u64(self.rebuilds);
    }

    /// Restores a list saved by [`PairList::save`].
    pub(crate) fn load(r: &mut crate::checkpoint::Reader<'_>) -> crate::Result<PairList> {
        let list = PairList {
            first: r.u32s("pair list")?,
            second: r.u32s("pair list")?,
            row_start: r.u32s("pair list")?,
            x_ref: r.f64s("pair list")?,
            y_ref: r.f64s("pair list")?,
            valid: r.bool("pair list")?,
            rebuilds: r.u64("pair list")?,
            ..PairList::default()
        };
        if list.first.len() != list.second.len() || list.x_ref.len() != list.y_ref.len() {
            return Err(crate::Error::InvalidArgument(
                "checkpoint is corrupt: inconsistent pair list".into(),
            ));
        }
        Ok(list)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn finds_exactly_the_pairs_a_brute_force_search_finds() {
        let mut rng = Rng::new(7);
        let n = 400;
        let x: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.02)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.uniform_in(-0.005, 0.01)).collect();
        for range in [0.9e-3, 5e-3] {
            let mut grid = CellGrid::default();
            grid.build(&x, &y, range);
            let mut found = Vec::new();
            grid.for_each_candidate_pair(|i, j| {
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                if dx * dx + dy * dy < range * range {
                    found.push((i.min(j), i.max(j)));
                }
            });
            let mut sorted = found.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), found.len(), "a pair was visited twice");
            let mut brute = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                    if dx * dx + dy * dy < range * range {
                        brute.push((i, j));
                    }
                }
            }
            assert_eq!(sorted, brute);
        }
    }

    #[test]
    fn pair_list_holds_every_pair_within_range_sorted_and_rebuilds_only_when_needed() {
        let mut rng = Rng::new(9);
        let n = 300;
        let mut x: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.02)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.01)).collect();
        let (range, skin) = (2e-3, 0.5e-3);
        let mut list = PairList::default();
        let keep = |_: usize, _: usize, r2: f64| r2 < (range + skin) * (range + skin);
        assert!(list.update(&x, &y, range + skin, skin, keep));
        let pairs: Vec<(u32, u32)> = list
            .first
            .iter()
            .copied()
            .zip(list.second.iter().copied())
            .collect();
        let mut sorted = pairs.clone();
        sorted.sort();
        assert_eq!(pairs, sorted, "canonical order");
        assert!(pairs.iter().all(|&(i, j)| i < j));
        for i in 0..n as u32 {
            let row = &list.second
                [list.row_start[i as usize] as usize..list.row_start[i as usize + 1] as usize];
            assert!(pairs
                .iter()
                .filter(|p| p.0 == i)
                .map(|p| p.1)
                .eq(row.iter().copied()));
        }
        // Moving every grain by less than skin/2 keeps the list, which still holds every pair
        // within range; moving one by more rebuilds it.
        for xi in x.iter_mut() {
            *xi += 0.2e-3;
        }
        assert!(!list.update(&x, &y, range + skin, skin, keep));
        for i in 0..n {
            for j in i + 1..n {
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                if dx * dx + dy * dy < range * range {
                    assert!(pairs.contains(&(i as u32, j as u32)));
                }
            }
        }
        x[0] += 0.3e-3;
        assert!(list.update(&x, &y, range + skin, skin, keep));
        list.invalidate();
        assert!(list.update(&x, &y, range + skin, skin, keep));
    }

    /// Every pair within `range` is in exactly one range of the layout.
    fn covered_once(layout: &StripLayout, x: &[f64], y: &[f64], range: f64) {
        let n = x.len();
        let mut seen = std::collections::HashMap::new();
        for k in 0..n {
            for r in &layout.ranges[k * RANGES..(k + 1) * RANGES] {
                for m in r[0] as usize..r[1] as usize {
                    assert!(m > k, "partners come after their grain");
                    let (i, j) = (layout.order[k] as usize, layout.order[m] as usize);
                    *seen.entry((i.min(j), i.max(j))).or_insert(0) += 1;
                }
            }
        }
        for i in 0..n {
            for j in i + 1..n {
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                if dx * dx + dy * dy < range * range {
                    assert_eq!(seen.get(&(i, j)), Some(&1), "pair {i} {j}");
                }
            }
        }
        assert!(seen.values().all(|&c| c == 1));
        let groups: u64 = layout.groups.iter().map(|g| g.lanes as u64).sum();
        assert_eq!(groups, layout.candidates(), "groups cover the ranges");
    }

    #[test]
    fn strip_layout_covers_every_pair_within_range_once_and_rebuilds_only_when_needed() {
        let mut rng = Rng::new(13);
        let n = 500;
        let mut x: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.03)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.uniform_in(0.0, 0.012)).collect();
        let (range, skin) = (3e-3, 0.4e-3);
        let mut layout = StripLayout::default();
        assert!(layout.update(&x, &y, range + skin, skin));
        covered_once(&layout, &x, &y, range + skin);
        // Moving every grain by less than skin/2 keeps the layout, which still covers every
        // pair within range; moving one by more, or a new reach, rebuilds it.
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += if i % 2 == 0 { 0.19e-3 } else { -0.19e-3 };
        }
        assert!(!layout.update(&x, &y, range + skin, skin));
        for i in 0..n {
            for j in i + 1..n {
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                if dx * dx + dy * dy < range * range {
                    let (ki, kj) = (
                        layout.order.iter().position(|&o| o as usize == i).unwrap(),
                        layout.order.iter().position(|&o| o as usize == j).unwrap(),
                    );
                    let (a, b) = (ki.min(kj), ki.max(kj));
                    assert!(layout.ranges[a * RANGES..(a + 1) * RANGES]
                        .iter()
                        .any(|r| (r[0] as usize..r[1] as usize).contains(&b)));
                }
            }
        }
        x[0] += 0.3e-3;
        assert!(layout.update(&x, &y, range + skin, skin));
        assert!(layout.update(&x, &y, range + 2.0 * skin, skin));
        layout.invalidate();
        assert!(layout.update(&x, &y, range + 2.0 * skin, skin));
        covered_once(&layout, &x, &y, range + 2.0 * skin);
        // An outlier far above does not make a strip per reach all the way up.
        let (mut x2, mut y2) = (x.clone(), y.clone());
        x2.push(0.01);
        y2.push(1e6);
        assert!(layout.update(&x2, &y2, range + skin, skin));
        covered_once(&layout, &x2, &y2, range + skin);
    }

    #[test]
    fn a_far_outlier_makes_the_grid_sparse_not_coarse() {
        // 400 grains in a 2 cm box and one 1 km away: a dense grid of 1 mm cells would need
        // 1e12 cells. The sparse grid keeps the cell size, so the candidate pairs stay those
        // of neighbouring cells (a coarsened grid would make them all ~80 000 pairs).
        let mut rng = Rng::new(11);
        let mut x: Vec<f64> = (0..400).map(|_| rng.uniform_in(0.0, 0.02)).collect();
        let mut y: Vec<f64> = (0..400).map(|_| rng.uniform_in(0.0, 0.02)).collect();
        x.push(1e3);
        y.push(-1e3);
        let mut grid = CellGrid::default();
        grid.build(&x, &y, 1e-3);
        assert!(grid.is_sparse());
        let mut pairs = Vec::new();
        grid.for_each_candidate_pair(|i, j| pairs.push((i.min(j), i.max(j))));
        // 400 grains over 400 cells: ≈ 400 · 9/2 / 1 ≈ 1800 candidates, far below 80 000.
        assert!(pairs.len() < 4000, "{} candidate pairs", pairs.len());
        let mut close: Vec<_> = pairs
            .iter()
            .copied()
            .filter(|&(i, j)| (x[j] - x[i]).hypot(y[j] - y[i]) < 1e-3)
            .collect();
        close.sort();
        let mut brute = Vec::new();
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                if (x[j] - x[i]).hypot(y[j] - y[i]) < 1e-3 {
                    brute.push((i, j));
                }
            }
        }
        assert_eq!(close, brute);
    }

    #[test]
    fn sparse_and_dense_grids_visit_the_same_pairs_in_the_same_order() {
        let mut rng = Rng::new(13);
        let x: Vec<f64> = (0..300).map(|_| rng.uniform_in(0.0, 0.02)).collect();
        let y: Vec<f64> = (0..300).map(|_| rng.uniform_in(-0.005, 0.01)).collect();
        for range in [0.9e-3, 5e-3] {
            let mut visits = [Vec::new(), Vec::new()];
            for (k, allow_dense) in [true, false].into_iter().enumerate() {
                let mut grid = CellGrid::default();
                grid.build_as(&x, &y, range, allow_dense);
                assert_eq!(grid.is_sparse(), !allow_dense);
                grid.for_each_candidate_pair(|i, j| visits[k].push((i, j)));
            }
            assert!(!visits[0].is_empty());
            assert_eq!(visits[0], visits[1]);
        }
    }
}
