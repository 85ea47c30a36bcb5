//! Regular (weighted Delaunay) triangulation of distinct weighted points, built by incremental
//! Bowyer–Watson insertion in Hilbert order with a visibility walk from the last created
//! triangle.
//!
//! The triangulation is closed with an infinite vertex [`INF`], as in CGAL: every convex hull
//! edge `a→b` (finite side on its left) has an infinite triangle `(b, a, INF)` behind it.  In
//! the lifting picture (point `(x, y, x² + y² − w)`), the finite triangles are the lower convex
//! hull and the triangles in conflict with a new point are the hull facets it sees; the union of
//! these is a topological disk that is star-shaped from the new point, so re-triangulating it as
//! a star is valid.  Vertices strictly inside that disk drop off the lower hull: they become
//! *hidden*.  Conflicts are decided with CGAL's predicates, including its symbolic perturbation
//! of the four-point power test (`Regular_triangulation_2::power_test(.., perturb = true)`), so
//! ties are broken the way CGAL breaks them and the result is unique.

use super::predicates::{orient, power3, power4};

/// The infinite vertex.
pub(crate) const INF: u32 = u32::MAX;
/// Marks a triangle slot that is free for reuse.
const DEAD: u32 = u32::MAX - 1;

/// A triangle: vertices counter-clockwise, `n[i]` is the neighbour opposite `v[i]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tri {
    pub v: [u32; 3],
    pub n: [u32; 3],
}

impl Tri {
    pub(crate) fn is_infinite(&self) -> bool {
        self.v.contains(&INF)
    }
}

/// The triangulation of `pts` (distinct positions, `[x, y, w]`).
pub(crate) struct RegularTriangulation {
    pub pts: Vec<[f64; 3]>,
    /// Live triangles, finite and infinite (only when `dim == 2`).
    pub tris: Vec<Tri>,
    /// `hidden[i]`: point `i` is not a vertex.
    pub hidden: Vec<bool>,
    /// Dimension of the affine hull of the input (−1 for no point).
    pub dim: i32,
}

/// Lexicographic comparison of positions (CGAL's `compare_xy`).
fn less_xy(a: &[f64; 3], b: &[f64; 3]) -> bool {
    a[0] < b[0] || (a[0] == b[0] && a[1] < b[1])
}

fn xy(p: &[f64; 3]) -> [f64; 2] {
    [p[0], p[1]]
}

/// Hilbert-curve index of `(x, y)` on a `2^16 × 2^16` grid.
fn hilbert_index(mut x: u32, mut y: u32) -> u64 {
    let n: u32 = 1 << 16;
    let mut d: u64 = 0;
    let mut s = n / 2;
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d += s as u64 * s as u64 * ((3 * rx) ^ ry) as u64;
        if ry == 0 {
            if rx == 1 {
                x = n - 1 - x;
                y = n - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

fn hilbert_order(pts: &[[f64; 3]]) -> Vec<u32> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    let span = (x1 - x0).max(y1 - y0);
    let scale = if span > 0.0 { 65535.0 / span } else { 0.0 };
    let mut keyed: Vec<(u64, u32)> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let gx = (((p[0] - x0) * scale) as u32).min(65535);
            let gy = (((p[1] - y0) * scale) as u32).min(65535);
            (hilbert_index(gx, gy), i as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

impl RegularTriangulation {
    /// Builds the regular triangulation of distinct points.
    pub(crate) fn new(pts: Vec<[f64; 3]>) -> RegularTriangulation {
        let n = pts.len();
        let mut rt = RegularTriangulation {
            pts,
            tris: Vec::new(),
            hidden: vec![false; n],
            dim: match n {
                0 => -1,
                1 => 0,
                _ => 1,
            },
        };
        if n < 2 {
            return rt;
        }
        let order = hilbert_order(&rt.pts);
        let a = order[0];
        let b = order[1];
        let Some(kc) = (2..n).find(|&k| {
            orient(
                xy(&rt.pts[a as usize]),
                xy(&rt.pts[b as usize]),
                xy(&rt.pts[order[k] as usize]),
            ) != 0
        }) else {
            rt.hide_collinear();
            return rt;
        };
        rt.dim = 2;
        let c = order[kc];
        let mut builder = Builder::new(n);
        rt.init_triangle(a, b, c);
        let mut last = 0u32;
        for (k, &p) in order.iter().enumerate() {
            if k == 0 || k == 1 || k == kc {
                continue;
            }
            last = rt.insert(p, last, &mut builder);
        }
        rt.compact();
        rt
    }

    /// One-dimensional regular triangulation of collinear points: a point is hidden when it is
    /// outside the smallest orthogonal circle of its two surviving neighbours (lower envelope
    /// of the power functions, computed with a stack in lexicographic order).
    fn hide_collinear(&mut self) {
        let mut idx: Vec<u32> = (0..self.pts.len() as u32).collect();
        idx.sort_by(|&i, &j| {
            let (p, q) = (&self.pts[i as usize], &self.pts[j as usize]);
            p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1]))
        });
        let mut stack: Vec<u32> = Vec::new();
        for &c in &idx {
            while stack.len() >= 2 {
                let b = stack[stack.len() - 1];
                let a = stack[stack.len() - 2];
                let (pa, pb, pc) = (
                    self.pts[a as usize],
                    self.pts[b as usize],
                    self.pts[c as usize],
                );
                if power3(pa, pc, pb) < 0 {
                    self.hidden[b as usize] = true;
                    stack.pop();
                } else {
                    break;
                }
            }
            stack.push(c);
        }
    }

    fn init_triangle(&mut self, a: u32, b: u32, c: u32) {
        let (b, c) = if orient(
            xy(&self.pts[a as usize]),
            xy(&self.pts[b as usize]),
            xy(&self.pts[c as usize]),
        ) > 0
        {
            (b, c)
        } else {
            (c, b)
        };
        let v = [a, b, c];
        self.tris.push(Tri { v, n: [1, 2, 3] });
        for i in 0..3 {
            // infinite triangle behind the edge opposite v[i]
            let (ea, eb) = (v[(i + 1) % 3], v[(i + 2) % 3]);
            self.tris.push(Tri {
                v: [eb, ea, INF],
                n: [0; 3],
            });
        }
        self.relink();
    }

    /// Drops the free slots and renumbers the neighbour indices.
    fn compact(&mut self) {
        let mut map = vec![DEAD; self.tris.len()];
        let mut k = 0u32;
        for (t, tri) in self.tris.iter().enumerate() {
            if tri.v[0] != DEAD {
                map[t] = k;
                k += 1;
            }
        }
        self.tris.retain(|t| t.v[0] != DEAD);
        for tri in &mut self.tris {
            tri.n = tri.n.map(|x| map[x as usize]);
        }
    }

    /// Recomputes every neighbour index from the vertex triples.
    fn relink(&mut self) {
        let mut edges: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(self.tris.len() * 3);
        for (t, tri) in self.tris.iter().enumerate() {
            for i in 0..3 {
                let a = tri.v[(i + 1) % 3];
                let b = tri.v[(i + 2) % 3];
                edges.push((a, b, t as u32, i as u8));
            }
        }
        edges.sort_unstable();
        for k in 0..edges.len() {
            let (a, b, t, i) = edges[k];
            let pos = edges
                .binary_search_by(|e| (e.0, e.1).cmp(&(b, a)))
                .expect("triangulation is a closed manifold");
            self.tris[t as usize].n[i as usize] = edges[pos].2;
        }
    }

    fn p(&self, v: u32) -> [f64; 3] {
        self.pts[v as usize]
    }

    /// CGAL's perturbed power test of `p` against the finite ccw triangle `t`:
    /// +1 conflict, −1 no conflict (never 0).
    fn power_test_perturbed(&self, t: &Tri, p: u32) -> i32 {
        let [i0, i1, i2] = t.v;
        let (p0, p1, p2, pp) = (self.p(i0), self.p(i1), self.p(i2), self.p(p));
        let s = power4(p0, p1, p2, pp);
        if s != 0 {
            return s;
        }
        let mut ids = [i0, i1, i2, p];
        ids.sort_by(|&a, &b| {
            let (x, y) = (self.p(a), self.p(b));
            if less_xy(&x, &y) {
                std::cmp::Ordering::Less
            } else if less_xy(&y, &x) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        });
        for k in [3usize, 2] {
            let id = ids[k];
            if id == p {
                return -1;
            }
            let o = if id == i2 {
                orient(xy(&p0), xy(&p1), xy(&pp))
            } else if id == i1 {
                orient(xy(&p0), xy(&pp), xy(&p2))
            } else {
                orient(xy(&pp), xy(&p1), xy(&p2))
            };
            if o != 0 {
                return o;
            }
        }
        -1
    }

    /// Whether triangle `t` (finite or infinite) is in conflict with point `p`.
    fn in_conflict(&self, t: &Tri, p: u32) -> bool {
        if let Some(i) = t.v.iter().position(|&v| v == INF) {
            let a = self.p(t.v[(i + 1) % 3]);
            let b = self.p(t.v[(i + 2) % 3]);
            let pp = self.p(p);
            match orient(xy(&a), xy(&b), xy(&pp)) {
                0 => power3(a, b, pp) > 0,
                o => o > 0,
            }
        } else {
            self.power_test_perturbed(t, p) > 0
        }
    }

    /// Visibility walk: a finite triangle containing `p` in its closure, or an infinite
    /// triangle whose finite edge has `p` strictly on its outer side.
    fn locate(&self, p: u32, start: u32) -> u32 {
        let pp = xy(&self.p(p));
        let mut t = start;
        if self.tris[t as usize].is_infinite() {
            let tri = &self.tris[t as usize];
            let i = tri.v.iter().position(|&v| v == INF).unwrap_or(0);
            t = tri.n[i];
        }
        let mut steps = 0usize;
        let mut rot = 0usize;
        loop {
            let tri = &self.tris[t as usize];
            let mut next = None;
            rot = (rot + 1) % 3;
            for k in 0..3 {
                let i = (rot + k) % 3;
                let a = tri.v[(i + 1) % 3];
                let b = tri.v[(i + 2) % 3];
                if orient(xy(&self.p(a)), xy(&self.p(b)), pp) < 0 {
                    next = Some(tri.n[i]);
                    break;
                }
            }
            match next {
                None => return t,
                Some(nt) => {
                    t = nt;
                    if self.tris[t as usize].is_infinite() {
                        return t;
                    }
                }
            }
            steps += 1;
            if steps > 4 * self.tris.len() + 16 {
                // Cannot happen for a regular triangulation (the visibility relation is
                // acyclic); kept as a safety net against an internal inconsistency.
                return self.locate_brute(p);
            }
        }
    }

    fn locate_brute(&self, p: u32) -> u32 {
        let pp = xy(&self.p(p));
        for (t, tri) in self.tris.iter().enumerate() {
            if tri.v[0] == DEAD || tri.is_infinite() {
                continue;
            }
            if (0..3).all(|i| {
                orient(
                    xy(&self.p(tri.v[(i + 1) % 3])),
                    xy(&self.p(tri.v[(i + 2) % 3])),
                    pp,
                ) >= 0
            }) {
                return t as u32;
            }
        }
        for (t, tri) in self.tris.iter().enumerate() {
            if tri.v[0] != DEAD && tri.is_infinite() && self.in_conflict(tri, p) {
                return t as u32;
            }
        }
        unreachable!("every point lies in a finite triangle or outside the hull")
    }

    /// Inserts point `p`; returns a live triangle near it (hint for the next walk).
    fn insert(&mut self, p: u32, hint: u32, b: &mut Builder) -> u32 {
        let t0 = self.locate(p, hint);
        let tri0 = self.tris[t0 as usize];
        if !tri0.is_infinite() && self.power_test_perturbed(&tri0, p) < 0 {
            self.hidden[p as usize] = true;
            return t0;
        }
        // cavity: triangles in conflict, grown from t0
        b.stamp += 1;
        let stamp = b.stamp;
        b.cavity.clear();
        b.cavity.push(t0);
        b.tri_mark_resize(self.tris.len());
        b.tri_mark[t0 as usize] = stamp;
        let mut k = 0;
        while k < b.cavity.len() {
            let t = b.cavity[k];
            k += 1;
            for i in 0..3 {
                let nb = self.tris[t as usize].n[i];
                if b.tri_mark[nb as usize] == stamp {
                    continue;
                }
                if self.in_conflict(&self.tris[nb as usize], p) {
                    b.tri_mark[nb as usize] = stamp;
                    b.cavity.push(nb);
                }
            }
        }
        // boundary edges (a, b, outer neighbour, index of the cavity triangle in it)
        b.boundary.clear();
        for &t in &b.cavity {
            let tri = self.tris[t as usize];
            for i in 0..3 {
                let nb = tri.n[i];
                if b.tri_mark[nb as usize] != stamp {
                    let j = self.tris[nb as usize]
                        .n
                        .iter()
                        .position(|&x| x == t)
                        .expect("neighbour relation is symmetric");
                    b.boundary
                        .push((tri.v[(i + 1) % 3], tri.v[(i + 2) % 3], nb, j as u8));
                }
            }
        }
        // vertices on the boundary survive; the others inside the cavity become hidden
        let ns = self.pts.len();
        let slot = move |v: u32| if v == INF { ns } else { v as usize };
        for &(a, _, _, _) in &b.boundary {
            b.vmark[slot(a)] = stamp;
        }
        for &t in &b.cavity {
            for &v in &self.tris[t as usize].v {
                if v != INF && b.vmark[slot(v)] != stamp {
                    self.hidden[v as usize] = true;
                    b.vmark[slot(v)] = stamp;
                }
            }
        }
        // new triangles (p, a, b), reusing cavity slots first
        let mut reuse = b.cavity.len();
        b.new_ids.clear();
        for &(va, vb, nb, j) in &b.boundary {
            let id = if reuse > 0 {
                reuse -= 1;
                b.cavity[reuse]
            } else if let Some(f) = b.free.pop() {
                f
            } else {
                self.tris.push(Tri {
                    v: [DEAD; 3],
                    n: [0; 3],
                });
                (self.tris.len() - 1) as u32
            };
            self.tris[id as usize] = Tri {
                v: [p, va, vb],
                n: [nb, 0, 0],
            };
            self.tris[nb as usize].n[j as usize] = id;
            b.start_at[slot(va)] = id;
            b.new_ids.push(id);
        }
        for k in 0..reuse {
            let id = b.cavity[k];
            self.tris[id as usize].v = [DEAD; 3];
            b.free.push(id);
        }
        for &id in &b.new_ids {
            let vb = self.tris[id as usize].v[2];
            let nxt = b.start_at[slot(vb)];
            self.tris[id as usize].n[1] = nxt;
            self.tris[nxt as usize].n[2] = id;
        }
        b.new_ids[0]
    }
}

/// Scratch buffers reused across insertions.
struct Builder {
    stamp: u32,
    tri_mark: Vec<u32>,
    vmark: Vec<u32>,
    start_at: Vec<u32>,
    cavity: Vec<u32>,
    boundary: Vec<(u32, u32, u32, u8)>,
    new_ids: Vec<u32>,
    free: Vec<u32>,
}

impl Builder {
    fn new(n: usize) -> Builder {
        Builder {
            stamp: 0,
            tri_mark: Vec::with_capacity(2 * n + 8),
            vmark: vec![0; n + 1],
            start_at: vec![0; n + 1],
            cavity: Vec::new(),
            boundary: Vec::new(),
            new_ids: Vec::new(),
            free: Vec::new(),
        }
    }

    fn tri_mark_resize(&mut self, len: usize) {
        if self.tri_mark.len() < len {
            self.tri_mark.resize(len + 64, 0);
        }
    }
}
