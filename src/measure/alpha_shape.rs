//! Weighted alpha shape of a set of disks (Edelsbrunner 1992; Akkiraju et al. 1995), the tool
//! the paper uses to find the surface particles of a pile, computed the way CGAL's
//! `Alpha_shape_2<Regular_triangulation_2<Epick>>` computes it (checked against CGAL 5.5 by
//! `tests/alpha_shape_cgal.rs`).
//!
//! # Definitions
//!
//! A disk `(p, r)` is the weighted point `(p, w = r²)`; the *power distance* of a point `x` to
//! it is `|x − p|² − w`.  The **regular triangulation** (weighted Delaunay triangulation) joins
//! the centres whose power cells are adjacent; a disk whose power cell is empty is **hidden**
//! (redundant) and is not a vertex.  Each finite triangle has an **orthogonal circle** `(c, R²)`
//! with `|p − c|² − w = R²` for its three vertices; `R²` is the triangle's alpha value and may be
//! negative.  An edge has the squared radius of its *smallest* orthogonal circle.  `alpha` is a
//! squared length (m²), like CGAL's.
//!
//! CGAL's classification (reproduced literally, `Alpha_shape_2.h`):
//!
//! * a finite triangle is INTERIOR when its alpha ≤ `alpha`, else EXTERIOR;
//! * an edge between faces with alphas `a₁ ≤ a₂` (`a₂ = ∞` for a convex hull edge) has the
//!   interval `(a_min, a₁, a₂)`, where `a_min` is the edge's own squared radius, or *undefined*
//!   when the edge is *attached* (the third vertex of one incident triangle lies strictly inside
//!   the edge's smallest orthogonal circle).  With `alpha < a₁` it is EXTERIOR, or SINGULAR in
//!   GENERAL mode when `a_min` is defined and `alpha ≥ a_min`; with `a₁ ≤ alpha < a₂` REGULAR;
//!   with `alpha ≥ a₂` INTERIOR;
//! * a vertex has the range `(v_mid, v_max)`, `v_mid` = the smallest alpha of its incident
//!   finite triangles (capped above by the largest alpha of all triangles), `v_max` = ∞ on the
//!   convex hull, else the largest alpha of its incident triangles (floored at 0, as CGAL
//!   initialises it to 0).  With `alpha < v_mid` it is SINGULAR in GENERAL mode and EXTERIOR in
//!   REGULARIZED mode; with `v_mid ≤ alpha < v_max` REGULAR; else INTERIOR.
//!
//! # What is returned
//!
//! * [`AlphaShape::boundary_vertices`] is CGAL's `alpha_shape_vertices` range: the vertices
//!   classified REGULAR, plus the SINGULAR ones in GENERAL mode.  In GENERAL mode this
//!   therefore includes isolated vertices (disks not in any interior triangle); in REGULARIZED
//!   mode it is exactly the set of vertices of interior triangles that also touch a
//!   non-interior triangle.  These are the paper's *surface particles*.
//! * [`AlphaShape::boundary_edges`] is CGAL's `alpha_shape_edges` range: REGULAR edges, plus the
//!   SINGULAR ones in GENERAL mode.
//! * Hidden disks are never part of the shape ([`AlphaShape::is_hidden`]).
//!
//! # Degenerate input, decided as CGAL decides
//!
//! * **Duplicate centres** (bitwise-equal `x` and `y`, `-0.0 == 0.0`): only one disk is a
//!   vertex, the one with the largest weight; among equal weights the one with the lowest
//!   index (CGAL keeps the first inserted; the reference program inserts in input order).  The
//!   others are reported hidden.
//! * **Fewer than three distinct non-collinear centres** (dimension 0 or 1): CGAL computes no
//!   alpha intervals and reports an empty shape; so do we ([`AlphaShape::dimension`] tells).
//!   Hidden disks of a collinear row are still reported.
//! * **Cocircular / co-orthogonal points** (square lattices): the triangulation is made unique
//!   by CGAL's symbolic perturbation of the power test (lexicographic order of the points), which
//!   we reproduce.  The classification does not depend on which diagonal is chosen: all
//!   triangles sharing one orthogonal circle have the same alpha, so vertex ranges are
//!   unchanged, and such a diagonal is either attached or has `a_min = a₁ = a₂`, so it is never
//!   REGULAR or SINGULAR.
//! * **Exact ties in alpha comparisons**: like CGAL (with its default
//!   `ExactAlphaComparisonTag = false`) we compute alpha values in `f64` with CGAL's formulas and
//!   compare them with `alpha` in `f64`.  The rounding depends on the order in which a face's
//!   vertices are passed, which is CGAL-internal: when `alpha` equals a face or edge alpha to
//!   within a few ulps, the two codes may disagree.  The same holds for CGAL's use of `-1` and
//!   `-2` as "infinite" and "undefined" sentinels: a face alpha of exactly `-1 m²` would confuse
//!   CGAL, not us.
//! * **A point exactly on the power circle of a convex hull edge** (a degenerate hidden/not
//!   hidden decision on the hull): CGAL's answer depends on which incident face its point
//!   location returns; ours uses the finite face with the perturbed test.  Not reachable with
//!   generic (e.g. simulated) data.
//!
//! All predicates are exact (floating-point filter plus exact integer fallback, see
//! `predicates.rs`), so no input can make the triangulation inconsistent.
//!
//! # Cost
//!
//! Expected `O(n log n)`: Hilbert-order insertion, visibility walk from the last triangle,
//! Bowyer–Watson cavities.  Measured on the development machine (release mode, one thread):
//! about 0.67 ms for a 1000-disk pile, of which 0.43 ms is the triangulation; a 1024-disk
//! square lattice, where every in-circle test is a tie and goes to the exact (allocating
//! big-integer) path, takes about 6.6 ms.  Run
//! `cargo test --release --lib alpha_shape_timing -- --ignored --nocapture --test-threads 1`.

mod predicates;
mod triangulation;

use std::fmt;

use self::predicates::{bounded, squared_radius2, squared_radius3};
use self::triangulation::{RegularTriangulation, INF};
use super::Disk;

/// Which simplices count as part of the alpha shape (CGAL's `Alpha_shape_2::Mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AlphaMode {
    /// CGAL's default: edges and vertices not bounding any interior triangle may be part of
    /// the shape (SINGULAR).
    #[default]
    General,
    /// Only the boundary of the union of interior triangles.
    Regularized,
}

/// Classification of a simplex for the chosen alpha (CGAL's `Classification_type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Classification {
    /// Not in the shape (hidden disks are EXTERIOR too).
    Exterior,
    /// In the shape but not on the boundary of any interior triangle.
    Singular,
    /// On the boundary of the shape.
    Regular,
    /// Inside the shape.
    Interior,
}

/// Why an alpha shape could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum AlphaShapeError {
    /// Disk `index` has a NaN or infinite coordinate.
    NonFiniteCoordinate {
        /// Index of the disk in the input slice.
        index: usize,
    },
    /// Disk `index` has a negative, NaN or infinite radius.
    InvalidRadius {
        /// Index of the disk in the input slice.
        index: usize,
    },
    /// Disk `index` has a coordinate or radius of magnitude above [`MAX_MAGNITUDE`] (m), where
    /// the `f64` alpha values could overflow.
    OutOfRange {
        /// Index of the disk in the input slice.
        index: usize,
    },
    /// `alpha` is negative or NaN (`+∞` is allowed).
    InvalidAlpha(f64),
}

/// Largest accepted magnitude of a coordinate or radius (m).  Alpha values are degree-4
/// expressions divided by degree-2 ones: `(1e60)⁴ = 1e240` stays far below `f64::MAX`.
pub const MAX_MAGNITUDE: f64 = 1e60;

impl fmt::Display for AlphaShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AlphaShapeError::NonFiniteCoordinate { index } => {
                write!(f, "disk {index} has a non-finite coordinate")
            }
            AlphaShapeError::InvalidRadius { index } => {
                write!(f, "disk {index} has a negative or non-finite radius")
            }
            AlphaShapeError::OutOfRange { index } => {
                write!(
                    f,
                    "disk {index} has a coordinate or radius above {MAX_MAGNITUDE:e} m"
                )
            }
            AlphaShapeError::InvalidAlpha(a) => {
                write!(f, "alpha must be a non-negative squared length, got {a}")
            }
        }
    }
}

impl std::error::Error for AlphaShapeError {}

/// The paper's choice of alpha: the square of the mean particle diameter (m²); 0 for no disk.
pub fn default_alpha(disks: &[Disk]) -> f64 {
    if disks.is_empty() {
        return 0.0;
    }
    let mean_d = disks.iter().map(|d| 2.0 * d.radius).sum::<f64>() / disks.len() as f64;
    mean_d * mean_d
}

/// Alpha interval of an edge: `(a_min or undefined, a_mid, a_max or infinite)`.
#[derive(Clone, Copy, Debug)]
struct EdgeInterval {
    min: Option<f64>,
    mid: f64,
    max: Option<f64>,
}

/// The weighted alpha shape of a set of disks for one alpha.
#[derive(Clone, Debug)]
pub struct AlphaShape {
    alpha: f64,
    mode: AlphaMode,
    dim: i32,
    hidden: Vec<bool>,
    vertex_class: Vec<Classification>,
    triangles: Vec<[usize; 3]>,
    triangle_alpha: Vec<f64>,
    boundary_edges: Vec<(usize, usize)>,
}

impl AlphaShape {
    /// Builds the regular triangulation of `disks` (weights `r²`) and classifies it for
    /// `alpha` (a squared length, m²; see [`default_alpha`]).
    pub fn new(disks: &[Disk], alpha: f64, mode: AlphaMode) -> Result<AlphaShape, AlphaShapeError> {
        if alpha.is_nan() || alpha < 0.0 {
            return Err(AlphaShapeError::InvalidAlpha(alpha));
        }
        for (index, d) in disks.iter().enumerate() {
            if !d.x.is_finite() || !d.y.is_finite() {
                return Err(AlphaShapeError::NonFiniteCoordinate { index });
            }
            if !d.radius.is_finite() || d.radius < 0.0 {
                return Err(AlphaShapeError::InvalidRadius { index });
            }
            if d.x.abs() > MAX_MAGNITUDE || d.y.abs() > MAX_MAGNITUDE || d.radius > MAX_MAGNITUDE {
                return Err(AlphaShapeError::OutOfRange { index });
            }
        }
        let n = disks.len();
        let mut hidden = vec![false; n];

        // Duplicate centres: keep the largest weight, then the lowest index.
        let mut by_pos: Vec<usize> = (0..n).collect();
        by_pos.sort_by(|&i, &j| {
            let (a, b) = (&disks[i], &disks[j]);
            a.x.partial_cmp(&b.x)
                .unwrap()
                .then(a.y.partial_cmp(&b.y).unwrap())
                .then(i.cmp(&j))
        });
        let mut kept: Vec<usize> = Vec::with_capacity(n);
        let mut k = 0;
        while k < n {
            let first = by_pos[k];
            let mut best = first;
            let mut m = k + 1;
            while m < n
                && disks[by_pos[m]].x == disks[first].x
                && disks[by_pos[m]].y == disks[first].y
            {
                let c = by_pos[m];
                let (wc, wb) = (
                    disks[c].radius * disks[c].radius,
                    disks[best].radius * disks[best].radius,
                );
                if wc > wb {
                    best = c;
                }
                m += 1;
            }
            for &c in &by_pos[k..m] {
                if c != best {
                    hidden[c] = true;
                }
            }
            kept.push(best);
            k = m;
        }
        kept.sort_unstable();
        let pts: Vec<[f64; 3]> = kept
            .iter()
            .map(|&i| [disks[i].x, disks[i].y, disks[i].radius * disks[i].radius])
            .collect();
        let rt = RegularTriangulation::new(pts);
        for (u, &i) in kept.iter().enumerate() {
            if rt.hidden[u] {
                hidden[i] = true;
            }
        }
        let mut shape = AlphaShape {
            alpha,
            mode,
            dim: rt.dim,
            hidden,
            vertex_class: vec![Classification::Exterior; n],
            triangles: Vec::new(),
            triangle_alpha: Vec::new(),
            boundary_edges: Vec::new(),
        };
        if rt.dim == 2 {
            shape.classify(&rt, &kept);
        }
        Ok(shape)
    }

    fn classify(&mut self, rt: &RegularTriangulation, kept: &[usize]) {
        let alpha = self.alpha;
        let p = |v: u32| rt.pts[v as usize];
        // face alphas (NaN-free: finite triangles are non-degenerate)
        let mut face_alpha = vec![f64::NAN; rt.tris.len()];
        let mut max_face = f64::NEG_INFINITY;
        for (t, tri) in rt.tris.iter().enumerate() {
            if !tri.is_infinite() {
                let a = squared_radius3(p(tri.v[0]), p(tri.v[1]), p(tri.v[2]));
                face_alpha[t] = a;
                max_face = max_face.max(a);
                self.triangles.push(tri.v.map(|v| kept[v as usize]));
                self.triangle_alpha.push(a);
            }
        }
        // the edge (tri.v[ccw(i)], tri.v[cw(i)]) is attached if tri.v[i] is strictly inside
        // its smallest orthogonal circle
        let attached = |t: usize, i: usize| {
            let tri = &rt.tris[t];
            bounded(p(tri.v[(i + 2) % 3]), p(tri.v[(i + 1) % 3]), p(tri.v[i])) > 0
        };
        for (t, tri) in rt.tris.iter().enumerate() {
            for i in 0..3 {
                let nb = tri.n[i] as usize;
                let (a, b) = (tri.v[(i + 1) % 3], tri.v[(i + 2) % 3]);
                if nb < t || a == INF || b == INF {
                    continue;
                }
                let other = &rt.tris[nb];
                let j = other.n.iter().position(|&x| x as usize == t).unwrap();
                let r2 = || squared_radius2(p(a), p(b));
                let interval = match (tri.is_infinite(), other.is_infinite()) {
                    (false, false) => {
                        let (fa, fb) = (face_alpha[t], face_alpha[nb]);
                        EdgeInterval {
                            min: if attached(t, i) || attached(nb, j) {
                                None
                            } else {
                                Some(r2())
                            },
                            mid: fa.min(fb),
                            max: Some(fa.max(fb)),
                        }
                    }
                    (true, false) | (false, true) => {
                        let (f, fi) = if tri.is_infinite() { (nb, j) } else { (t, i) };
                        EdgeInterval {
                            min: if attached(f, fi) { None } else { Some(r2()) },
                            mid: face_alpha[f],
                            max: None,
                        }
                    }
                    (true, true) => unreachable!("a finite edge has a finite face in 2-D"),
                };
                let class = classify_edge(&interval, alpha, self.mode);
                if matches!(class, Classification::Regular | Classification::Singular) {
                    let (ia, ib) = (kept[a as usize], kept[b as usize]);
                    self.boundary_edges.push((ia.min(ib), ia.max(ib)));
                }
            }
        }
        self.boundary_edges.sort_unstable();
        // vertex ranges
        let nu = rt.pts.len();
        let mut vmid = vec![max_face; nu];
        let mut vmax: Vec<Option<f64>> = vec![Some(0.0); nu];
        for (t, tri) in rt.tris.iter().enumerate() {
            let inf = tri.is_infinite();
            for &v in &tri.v {
                if v == INF {
                    continue;
                }
                let v = v as usize;
                if inf {
                    vmax[v] = None;
                } else {
                    vmid[v] = vmid[v].min(face_alpha[t]);
                    if let Some(m) = vmax[v] {
                        vmax[v] = Some(m.max(face_alpha[t]));
                    }
                }
            }
        }
        for u in 0..nu {
            if rt.hidden[u] {
                continue;
            }
            self.vertex_class[kept[u]] = if alpha < vmid[u] {
                match self.mode {
                    AlphaMode::General => Classification::Singular,
                    AlphaMode::Regularized => Classification::Exterior,
                }
            } else {
                match vmax[u] {
                    Some(m) if alpha >= m => Classification::Interior,
                    _ => Classification::Regular,
                }
            };
        }
    }

    /// The alpha (m²) this shape was classified for.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The classification mode.
    pub fn mode(&self) -> AlphaMode {
        self.mode
    }

    /// Dimension of the regular triangulation: −1 (no disk), 0 (one distinct centre), 1 (all
    /// centres collinear; the shape is then empty, as in CGAL) or 2.
    pub fn dimension(&self) -> i32 {
        self.dim
    }

    /// Indices (into the input slice, ascending) of the vertices of the alpha shape: REGULAR
    /// vertices, plus SINGULAR ones in GENERAL mode (CGAL's `alpha_shape_vertices`).  These
    /// are the paper's surface particles.
    pub fn boundary_vertices(&self) -> Vec<usize> {
        (0..self.vertex_class.len())
            .filter(|&i| {
                matches!(
                    self.vertex_class[i],
                    Classification::Regular | Classification::Singular
                )
            })
            .collect()
    }

    /// Edges of the alpha shape as `(i, j)` input indices with `i < j`, sorted: REGULAR edges,
    /// plus SINGULAR ones in GENERAL mode (CGAL's `alpha_shape_edges`).
    pub fn boundary_edges(&self) -> Vec<(usize, usize)> {
        self.boundary_edges.clone()
    }

    /// Whether disk `i` is not a vertex of the regular triangulation (redundant, or a duplicate
    /// centre that lost).  Panics if `i` is out of range.
    pub fn is_hidden(&self, i: usize) -> bool {
        self.hidden[i]
    }

    /// Classification of disk `i` (EXTERIOR for a hidden disk).  Panics if `i` is out of range.
    pub fn vertex_classification(&self, i: usize) -> Classification {
        self.vertex_class[i]
    }

    /// Finite triangles of the regular triangulation, counter-clockwise, as input indices.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// Triangles whose orthogonal circle has squared radius ≤ alpha (the INTERIOR faces).
    pub fn interior_triangles(&self) -> Vec<[usize; 3]> {
        self.triangles
            .iter()
            .zip(&self.triangle_alpha)
            .filter(|(_, &a)| a <= self.alpha)
            .map(|(t, _)| *t)
            .collect()
    }
}

fn classify_edge(e: &EdgeInterval, alpha: f64, mode: AlphaMode) -> Classification {
    if alpha < e.mid {
        match (mode, e.min) {
            (AlphaMode::General, Some(m)) if alpha >= m => Classification::Singular,
            _ => Classification::Exterior,
        }
    } else {
        match e.max {
            Some(m) if alpha >= m => Classification::Interior,
            _ => Classification::Regular,
        }
    }
}

#[cfg(test)]
mod tests;
