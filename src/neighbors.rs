//! Cell grid (the paper's "grid based method") for contact and dipole pair search.
//!
//! The grains are sorted into square cells at least as wide as the interaction range; every
//! pair closer than the range then lies in the same or in adjacent cells. Each cell visits
//! itself and four of its eight neighbours (a half stencil), so every pair is seen exactly
//! once, in an order fixed by the positions alone (deterministic). Building costs O(n + cells)
//! with a counting sort; the search costs O(n) at fixed density.

/// A grid over the bounding box of the grains.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    cell_size: f64,
    x0: f64,
    y0: f64,
    nx: usize,
    ny: usize,
    /// `start[c]..start[c + 1]` indexes `items` for cell c.
    start: Vec<u32>,
    /// Grain indices sorted by cell.
    items: Vec<u32>,
    cell_of: Vec<u32>,
    /// Scratch fill pointers (kept to avoid allocating in the step loop).
    fill: Vec<u32>,
}

/// Largest number of cells per grain before the cell size grows (a grain far from the others
/// must not make the grid huge; larger cells stay correct, only slower).
const MAX_CELLS_PER_GRAIN: usize = 16;

impl CellGrid {
    /// Sorts the grains at (`x`, `y`) (m) into cells of at least `min_cell` (m).
    pub fn build(&mut self, x: &[f64], y: &[f64], min_cell: f64) {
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
        let mut cell = min_cell;
        let max_cells = (MAX_CELLS_PER_GRAIN * n).max(1024);
        loop {
            let nx = ((xmax - xmin) / cell) as usize + 1;
            let ny = ((ymax - ymin) / cell) as usize + 1;
            if nx.saturating_mul(ny) <= max_cells {
                self.nx = nx;
                self.ny = ny;
                break;
            }
            cell *= 2.0;
        }
        self.cell_size = cell;
        self.x0 = xmin;
        self.y0 = ymin;
        let cells = self.nx * self.ny;
        self.start.clear();
        self.start.resize(cells + 1, 0);
        let inv = 1.0 / cell;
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

    /// Calls `visit(i, j)` once for every unordered pair of grains in the same or adjacent
    /// cells (a superset of the pairs closer than the cell size).
    #[inline]
    pub fn for_each_candidate_pair(&self, mut visit: impl FnMut(usize, usize)) {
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
    fn a_far_outlier_does_not_blow_up_the_grid() {
        let x = vec![0.0, 0.001, 1e3];
        let y = vec![0.0, 0.0, 1e3];
        let mut grid = CellGrid::default();
        grid.build(&x, &y, 1e-3);
        assert!(grid.nx * grid.ny <= 1024);
        let mut pairs = 0;
        grid.for_each_candidate_pair(|_, _| pairs += 1);
        assert!(pairs >= 1);
    }
}
