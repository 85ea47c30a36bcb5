use super::predicates::{orient, power4};
use super::*;

const MM: f64 = 1e-3;

fn disk(x: f64, y: f64, r: f64) -> Disk {
    Disk {
        x: x * MM,
        y: y * MM,
        radius: r * MM,
    }
}

/// Squared millimetres in m².
fn mm2(a: f64) -> f64 {
    a * MM * MM
}

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_disks(seed: u64, n: usize, rmin: f64, rmax: f64) -> Vec<Disk> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| {
            let (x, y) = (rng.uniform() * 20.0, rng.uniform() * 20.0);
            disk(x, y, rmin + (rmax - rmin) * rng.uniform())
        })
        .collect()
}

fn lattice(nx: usize, ny: usize, r: f64) -> Vec<Disk> {
    let mut v = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            v.push(disk(i as f64, j as f64, r));
        }
    }
    v
}

fn wp(d: &Disk) -> [f64; 3] {
    [d.x, d.y, d.radius * d.radius]
}

// ----------------------------------------------------------------------------------------
// Hand cases with analytic answers.

#[test]
fn three_disks() {
    // Equilateral triangle of side 1 mm, radii 0.4 mm: face alpha = 1/3 − 0.16 = 0.1733 mm²,
    // edge alpha = (1/2)² − 0.16 = 0.09 mm², no edge attached (the third vertex is at distance
    // √3/2 from the edge midpoint, outside the edge's orthogonal circle of radius 0.3).
    let h = 3f64.sqrt() / 2.0;
    let d = [disk(0.0, 0.0, 0.4), disk(1.0, 0.0, 0.4), disk(0.5, h, 0.4)];
    let all = vec![0, 1, 2];
    let sides = vec![(0, 1), (0, 2), (1, 2)];
    // alpha 0: general mode keeps the isolated (singular) vertices, regularized nothing
    let a = AlphaShape::new(&d, 0.0, AlphaMode::General).unwrap();
    assert_eq!(a.boundary_vertices(), all);
    assert!(a.boundary_edges().is_empty());
    assert_eq!(a.vertex_classification(0), Classification::Singular);
    let a = AlphaShape::new(&d, 0.0, AlphaMode::Regularized).unwrap();
    assert!(a.boundary_vertices().is_empty());
    // between the edge and the face alpha: singular edges in general mode only
    let a = AlphaShape::new(&d, mm2(0.12), AlphaMode::General).unwrap();
    assert_eq!(a.boundary_edges(), sides);
    assert!(a.interior_triangles().is_empty());
    let a = AlphaShape::new(&d, mm2(0.12), AlphaMode::Regularized).unwrap();
    assert!(a.boundary_edges().is_empty());
    // above the face alpha: one interior triangle, regular edges and vertices
    for mode in [AlphaMode::General, AlphaMode::Regularized] {
        let a = AlphaShape::new(&d, mm2(0.18), mode).unwrap();
        assert_eq!(a.boundary_edges(), sides);
        assert_eq!(a.boundary_vertices(), all);
        assert_eq!(a.interior_triangles().len(), 1);
        assert_eq!(a.vertex_classification(2), Classification::Regular);
    }
}

#[test]
fn square_of_four() {
    // Unit square, radii 0.3: both triangles have alpha 0.5 − 0.09 = 0.41 mm².  Whichever
    // diagonal the perturbation picks, it is never part of the shape.
    let d = [
        disk(0.0, 0.0, 0.3),
        disk(1.0, 0.0, 0.3),
        disk(1.0, 1.0, 0.3),
        disk(0.0, 1.0, 0.3),
    ];
    for alpha in [0.3, 0.40, 0.42, 10.0] {
        let a = AlphaShape::new(&d, mm2(alpha), AlphaMode::General).unwrap();
        assert_eq!(a.triangles().len(), 2);
        let e = a.boundary_edges();
        assert!(
            !e.contains(&(0, 2)) && !e.contains(&(1, 3)),
            "alpha {alpha}: {e:?}"
        );
        assert_eq!(a.boundary_vertices(), vec![0, 1, 2, 3]);
        if alpha > 0.41 {
            assert_eq!(e, vec![(0, 1), (0, 3), (1, 2), (2, 3)]);
        } else {
            // edge alpha 0.25 − 0.09 = 0.16 < alpha: the sides are singular
            assert_eq!(e.len(), 4);
        }
    }
}

#[test]
fn square_lattice_boundary_is_the_perimeter() {
    // 6 × 5 lattice, spacing 1 mm, touching disks (r = 0.5): every triangle has alpha
    // 0.5 − 0.25 = 0.25 mm², the paper's alpha (mean diameter)² = 1 mm² makes them interior.
    let d = lattice(6, 5, 0.5);
    let alpha = default_alpha(&d);
    assert!((alpha - mm2(1.0)).abs() < 1e-20);
    for mode in [AlphaMode::General, AlphaMode::Regularized] {
        let a = AlphaShape::new(&d, alpha, mode).unwrap();
        let perimeter: Vec<usize> = (0..d.len())
            .filter(|&k| {
                let (i, j) = (k % 6, k / 6);
                i == 0 || i == 5 || j == 0 || j == 4
            })
            .collect();
        assert_eq!(a.boundary_vertices(), perimeter);
        assert_eq!(a.boundary_edges().len(), perimeter.len());
        assert_eq!(a.triangles().len(), 2 * 5 * 4);
        assert_eq!(a.interior_triangles().len(), 2 * 5 * 4);
    }
}

#[test]
fn collinear_row_and_tiny_inputs_are_empty() {
    let row = lattice(7, 1, 0.5);
    let a = AlphaShape::new(&row, 1.0, AlphaMode::General).unwrap();
    assert_eq!(a.dimension(), 1);
    assert!(a.boundary_vertices().is_empty() && a.boundary_edges().is_empty());
    assert!(a.triangles().is_empty());
    assert_eq!(
        AlphaShape::new(&[], 1.0, AlphaMode::General)
            .unwrap()
            .dimension(),
        -1
    );
    let one = AlphaShape::new(&row[..1], 1.0, AlphaMode::General).unwrap();
    assert_eq!(one.dimension(), 0);
    assert!(one.boundary_vertices().is_empty());
    let two = AlphaShape::new(&row[..2], 1.0, AlphaMode::General).unwrap();
    assert_eq!(two.dimension(), 1);
    // a small disk between two big ones on a row is hidden (1-D regular triangulation):
    // smallest orthogonal circle of the outer two has R² = 1 − 1.44 < 0 at x = 1
    let row = [
        disk(0.0, 0.0, 1.2),
        disk(1.0, 0.0, 0.1),
        disk(2.0, 0.0, 1.2),
    ];
    let a = AlphaShape::new(&row, 1.0, AlphaMode::General).unwrap();
    assert!(a.is_hidden(1) && !a.is_hidden(0) && !a.is_hidden(2));
}

#[test]
fn duplicates() {
    let base = [
        disk(0.0, 0.0, 0.4),
        disk(1.0, 0.0, 0.4),
        disk(0.5, 0.9, 0.4),
    ];
    // equal weights: the first one stays
    let mut d = base.to_vec();
    d.push(base[1]);
    let a = AlphaShape::new(&d, mm2(1.0), AlphaMode::General).unwrap();
    assert!(!a.is_hidden(1) && a.is_hidden(3));
    assert_eq!(a.boundary_vertices(), vec![0, 1, 2]);
    // the larger weight wins, wherever it is in the input
    let mut d = base.to_vec();
    d.push(disk(1.0, 0.0, 0.45));
    let a = AlphaShape::new(&d, mm2(1.0), AlphaMode::General).unwrap();
    assert!(a.is_hidden(1) && !a.is_hidden(3));
    assert_eq!(a.boundary_vertices(), vec![0, 2, 3]);
    // negative zero is the same position
    let d = [
        disk(0.0, 0.0, 0.4),
        Disk {
            x: -0.0,
            y: 0.0,
            radius: 0.4e-3,
        },
        base[1],
        base[2],
    ];
    let a = AlphaShape::new(&d, mm2(1.0), AlphaMode::General).unwrap();
    assert!(a.is_hidden(1));
    // all duplicates: dimension 0
    let a = AlphaShape::new(&[base[0]; 5], mm2(1.0), AlphaMode::General).unwrap();
    assert_eq!(a.dimension(), 0);
    assert_eq!((0..5).filter(|&i| a.is_hidden(i)).count(), 4);
}

#[test]
fn hidden_point() {
    // Heavily overlapping big disks (side 1, r = 0.7): orthogonal circle R² = 1/3 − 0.49 < 0,
    // a small disk at the centre (w = 0.01) is outside it: hidden.  A large one is not.
    let h = 3f64.sqrt() / 2.0;
    let big = [disk(0.0, 0.0, 0.7), disk(1.0, 0.0, 0.7), disk(0.5, h, 0.7)];
    let mut d = big.to_vec();
    d.push(disk(0.5, h / 3.0, 0.1));
    let a = AlphaShape::new(&d, mm2(1.0), AlphaMode::General).unwrap();
    assert!(a.is_hidden(3));
    assert_eq!(a.vertex_classification(3), Classification::Exterior);
    assert_eq!(a.triangles().len(), 1);
    assert_eq!(a.boundary_vertices(), vec![0, 1, 2]);
    d[3] = disk(0.5, h / 3.0, 0.5);
    let a = AlphaShape::new(&d, mm2(1.0), AlphaMode::General).unwrap();
    assert!(!a.is_hidden(3));
    assert_eq!(a.triangles().len(), 3);
    assert_eq!(a.vertex_classification(3), Classification::Interior);
}

/// Convex hull vertices by brute force (exact orientation).
fn hull_vertices(d: &[Disk]) -> Vec<usize> {
    let n = d.len();
    let p = |i: usize| [d[i].x, d[i].y];
    (0..n)
        .filter(|&i| {
            // i is a hull vertex iff some line through it has all other points on one side:
            // test with each other point j as the line's direction
            (0..n)
                .filter(|&j| j != i)
                .any(|j| (0..n).all(|k| k == i || k == j || orient(p(i), p(j), p(k)) > 0))
        })
        .collect()
}

#[test]
fn alpha_huge_gives_the_convex_hull() {
    let d = random_disks(11, 60, 0.2, 0.5);
    for mode in [AlphaMode::General, AlphaMode::Regularized] {
        let a = AlphaShape::new(&d, 1.0, mode).unwrap();
        let hull: Vec<usize> = hull_vertices(&d)
            .into_iter()
            .filter(|&i| !a.is_hidden(i))
            .collect();
        assert_eq!(a.boundary_vertices(), hull);
        assert_eq!(a.boundary_edges().len(), hull.len());
        let inf = AlphaShape::new(&d, f64::INFINITY, mode).unwrap();
        assert_eq!(inf.boundary_vertices(), hull);
    }
}

#[test]
fn alpha_zero() {
    // Disjoint small disks: every triangle has a positive alpha, so at alpha 0 no triangle is
    // interior: GENERAL keeps every vertex (singular), REGULARIZED none.
    let d = random_disks(12, 80, 0.05, 0.1);
    let g = AlphaShape::new(&d, 0.0, AlphaMode::General).unwrap();
    let r = AlphaShape::new(&d, 0.0, AlphaMode::Regularized).unwrap();
    assert!(g.interior_triangles().is_empty());
    let visible: Vec<usize> = (0..d.len()).filter(|&i| !g.is_hidden(i)).collect();
    assert_eq!(g.boundary_vertices(), visible);
    assert!(r.boundary_vertices().is_empty() && r.boundary_edges().is_empty());
}

#[test]
fn invalid_input() {
    let ok = disk(0.0, 0.0, 0.4);
    let bad_x = Disk { x: f64::NAN, ..ok };
    let bad_y = Disk {
        y: f64::INFINITY,
        ..ok
    };
    let bad_r = Disk {
        radius: -1e-3,
        ..ok
    };
    let nan_r = Disk {
        radius: f64::NAN,
        ..ok
    };
    let far = Disk { x: 1e70, ..ok };
    let g = AlphaMode::General;
    assert_eq!(
        AlphaShape::new(&[ok, bad_x], 1.0, g).unwrap_err(),
        AlphaShapeError::NonFiniteCoordinate { index: 1 }
    );
    assert_eq!(
        AlphaShape::new(&[bad_y], 1.0, g).unwrap_err(),
        AlphaShapeError::NonFiniteCoordinate { index: 0 }
    );
    assert_eq!(
        AlphaShape::new(&[bad_r], 1.0, g).unwrap_err(),
        AlphaShapeError::InvalidRadius { index: 0 }
    );
    assert_eq!(
        AlphaShape::new(&[nan_r], 1.0, g).unwrap_err(),
        AlphaShapeError::InvalidRadius { index: 0 }
    );
    assert_eq!(
        AlphaShape::new(&[far], 1.0, g).unwrap_err(),
        AlphaShapeError::OutOfRange { index: 0 }
    );
    assert!(matches!(
        AlphaShape::new(&[ok], -1.0, g),
        Err(AlphaShapeError::InvalidAlpha(_))
    ));
    assert!(matches!(
        AlphaShape::new(&[ok], f64::NAN, g),
        Err(AlphaShapeError::InvalidAlpha(_))
    ));
    assert_eq!(default_alpha(&[]), 0.0);
    let e = AlphaShapeError::InvalidRadius { index: 3 };
    assert!(e.to_string().contains("disk 3"));
}

// ----------------------------------------------------------------------------------------
// Invariants of the regular triangulation.

fn check_invariants(d: &[Disk], a: &AlphaShape) {
    let tris = a.triangles();
    let p = |i: usize| [d[i].x, d[i].y];
    // every triangle counter-clockwise (exact predicate: no tolerance)
    for t in tris {
        assert_eq!(
            orient(p(t[0]), p(t[1]), p(t[2])),
            1,
            "triangle {t:?} not ccw"
        );
    }
    // manifold: each directed edge at most once; boundary edges form the hull
    let mut directed = std::collections::BTreeSet::new();
    for t in tris {
        for k in 0..3 {
            assert!(directed.insert((t[k], t[(k + 1) % 3])), "edge used twice");
        }
    }
    let hull_edges = directed
        .iter()
        .filter(|&&(u, v)| !directed.contains(&(v, u)))
        .count();
    // vertices = non-hidden disks, and they are exactly the triangle corners
    let verts: std::collections::BTreeSet<usize> = tris.iter().flatten().copied().collect();
    let visible: std::collections::BTreeSet<usize> =
        (0..d.len()).filter(|&i| !a.is_hidden(i)).collect();
    assert_eq!(verts, visible);
    // Euler for a triangulated convex polygon with V vertices, h of them on the hull
    // (the hull cycle has as many edges as vertices): T = 2V − h − 2
    assert_eq!(tris.len(), 2 * verts.len() - hull_edges - 2);
    // regular (power-empty): no disk, hidden or not, is in conflict with any triangle, i.e.
    // no disk has a power distance to a triangle's orthogonal circle smaller than its weight.
    // Exact predicate, zero allowed (degenerate ties): no tolerance needed.
    for t in tris {
        for (k, dk) in d.iter().enumerate() {
            if t.contains(&k) {
                continue;
            }
            let s = power4(wp(&d[t[0]]), wp(&d[t[1]]), wp(&d[t[2]]), wp(dk));
            assert!(s <= 0, "disk {k} in conflict with {t:?}");
        }
    }
    // hidden disks are exterior, and the boundary vertices are non-hidden
    for v in a.boundary_vertices() {
        assert!(!a.is_hidden(v));
    }
}

#[test]
fn regular_triangulation_invariants_random() {
    for seed in 0..6 {
        // radii from tiny to large compared with the spacing: many hidden disks
        let d = random_disks(100 + seed, 200, 0.01, 2.5);
        let a = AlphaShape::new(&d, default_alpha(&d), AlphaMode::General).unwrap();
        check_invariants(&d, &a);
        assert!(
            (0..d.len()).any(|i| a.is_hidden(i)),
            "seed {seed}: test has no hidden disk"
        );
    }
}

#[test]
fn regular_triangulation_invariants_degenerate() {
    // square lattice with equal radii: every quad is co-orthogonal (perturbation decides)
    let d = lattice(12, 9, 0.5);
    check_invariants(&d, &AlphaShape::new(&d, 0.0, AlphaMode::General).unwrap());
    // lattice with alternating radii (still many ties) and duplicated points
    let mut d = lattice(9, 9, 0.3);
    for (k, x) in d.iter_mut().enumerate() {
        if k % 2 == 0 {
            x.radius *= 1.5;
        }
    }
    let mut with_dups = d.clone();
    with_dups.extend_from_slice(&d[..20]);
    let a = AlphaShape::new(&with_dups, 0.0, AlphaMode::General).unwrap();
    for k in 81..101 {
        assert!(a.is_hidden(k));
    }
    let a = AlphaShape::new(&d, 0.0, AlphaMode::General).unwrap();
    check_invariants(&d, &a);
    // collinear prefix followed by off-line points (initial triangle search)
    let mut d = lattice(30, 1, 0.5);
    d.push(disk(3.3, 2.0, 0.5));
    d.push(disk(7.7, -1.5, 0.4));
    check_invariants(&d, &AlphaShape::new(&d, 1.0, AlphaMode::General).unwrap());
    // points of very different magnitudes of radius, tiny coordinates offsets (one ulp)
    let base = 1.0e-3;
    let ulp = f64::EPSILON * base;
    let d: Vec<Disk> = (0..40)
        .map(|k| Disk {
            x: base + (k % 7) as f64 * ulp,
            y: base + (k / 7) as f64 * ulp,
            radius: if k % 3 == 0 { 1e-9 } else { 1e-12 },
        })
        .collect();
    check_invariants(&d, &AlphaShape::new(&d, 0.0, AlphaMode::General).unwrap());
}

/// A 1000-disk pile: jittered triangular heap of the paper's size distribution.
fn pile_1000() -> Vec<Disk> {
    let mut rng = Rng(7);
    let mut v = Vec::new();
    let mut row = 0;
    while v.len() < 1000 {
        let count = 60usize.saturating_sub(row);
        for i in 0..count {
            let dm = (0..4).map(|_| 0.7 + 0.2 * rng.uniform()).sum::<f64>() / 4.0;
            let x = (i as f64 + 0.5 * row as f64) * 0.8 + 0.05 * (rng.uniform() - 0.5);
            let y = row as f64 * 0.8 * 0.866 + 0.05 * (rng.uniform() - 0.5);
            v.push(disk(x, y, dm / 2.0));
        }
        row += 1;
    }
    v.truncate(1000);
    v
}

#[test]
fn pile_invariants() {
    let d = pile_1000();
    let a = AlphaShape::new(&d, default_alpha(&d), AlphaMode::General).unwrap();
    let tris = a.triangles();
    for t in tris {
        assert_eq!(
            orient(
                [d[t[0]].x, d[t[0]].y],
                [d[t[1]].x, d[t[1]].y],
                [d[t[2]].x, d[t[2]].y]
            ),
            1
        );
    }
    // a compact heap: its surface is a small fraction of the grains
    let b = a.boundary_vertices().len();
    assert!(b > 60 && b < 250, "{b} boundary vertices");
}

#[test]
#[ignore = "timing report, run with --release -- --ignored --nocapture"]
fn alpha_shape_timing() {
    let d = pile_1000();
    let alpha = default_alpha(&d);
    let reps = 200;
    let t0 = std::time::Instant::now();
    let mut total = 0;
    for _ in 0..reps {
        total += AlphaShape::new(&d, alpha, AlphaMode::General)
            .unwrap()
            .boundary_vertices()
            .len();
    }
    let per = t0.elapsed().as_secs_f64() / reps as f64;
    println!(
        "alpha shape of {} disks: {:.1} µs per analysis ({} boundary vertices)",
        d.len(),
        per * 1e6,
        total / reps
    );
    let lat = lattice(32, 32, 0.5);
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        AlphaShape::new(&lat, mm2(1.0), AlphaMode::General).unwrap();
    }
    let per = t0.elapsed().as_secs_f64() / reps as f64;
    println!(
        "square lattice of {} disks (all ties, exact fallback): {:.1} µs per analysis",
        lat.len(),
        per * 1e6
    );
}
