//! Surface particles, angle of repose and surface roughness of one snapshot.
//!
//! The paper identifies the surface particles with the weighted alpha shape (α = squared
//! mean diameter), fits a straight line over their positions, and reports the angle of repose
//! (the slope of that line) and the surface roughness (the standard deviation of the surface
//! points from the line, in mean particle diameters).
//!
//! The alpha shape marks *every* boundary grain: the top free surface, but also the sticky
//! base row, the column along the left wall, the face hanging over the bottom's right end,
//! the rims of holes inside the pile and grains in flight. [`select_top_surface`] keeps only
//! the top free surface; its rule is documented there. It takes the boundary vertex indices
//! as a plain slice, so any boundary finder can feed it.
//!
//! Geometry conventions: x to the right, y up, metres; the pile leans on the left wall and
//! descends to the right, so its surface slope is negative and the angle of repose is
//! `atan(−slope)`.

use std::fmt;

use super::statistics::{fit_line, LineFit, StatsError};
use super::Disk;

/// Box geometry needed to recognise the wall column, the base row and the overhang.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PileGeometry {
    /// x of the left wall (m).
    pub left_wall_x: f64,
    /// y of the (sticky) bottom (m).
    pub bottom_y: f64,
    /// Length of the bottom, from the left wall to its right end (m); 51.25 D in the paper.
    pub bottom_length: f64,
}

/// One snapshot, as the surface selection needs it.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInput<'a> {
    /// All disks of the snapshot (m).
    pub disks: &'a [Disk],
    /// Optional: `frozen[i]` is true if disk i is stuck on the sticky bottom. Same length as
    /// `disks`.
    pub frozen: Option<&'a [bool]>,
    /// Optional: `in_flight[i]` is true if disk i is flying (not in contact with the pile,
    /// e.g. a grain being inserted). Same length as `disks`. Isolated disks are detected
    /// geometrically in any case (see [`SurfaceOptions::isolation_gap_d`]).
    pub in_flight: Option<&'a [bool]>,
    /// Box geometry.
    pub geometry: PileGeometry,
}

/// Tunable margins of the top-surface rule, in units of the mean diameter D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceOptions {
    /// Disks whose centre is closer than this to the left wall are the wall column and are
    /// excluded (D). Default 1.0: the wall column's centres sit at ≈ 0.5 D.
    pub wall_exclusion_d: f64,
    /// Disks whose centre is closer than this to the bottom are the base row and are excluded
    /// (D). Default 1.0: the base row's centres sit at ≈ 0.5 D; grains resting on it
    /// (≈ 1.37 D) are kept.
    pub bottom_exclusion_d: f64,
    /// Disks whose centre is further right than the bottom's right end minus this margin are
    /// the face at (or hanging over) the edge and are excluded (D). Default 1.0: the outermost
    /// column at the edge, whose grains are exposed sideways, not upwards.
    pub right_margin_d: f64,
    /// A disk with no other disk closer than `rᵢ + rⱼ + isolation_gap_d·D` (surface to
    /// surface gap) is isolated, i.e. in flight, and excluded (D). Default 0.1.
    pub isolation_gap_d: f64,
    /// A boundary disk is *covered* (a hole rim or a grain under an overhang) if a non-flying
    /// disk j lies above it with the vertical line through its centre passing within
    /// `cover_fraction·rⱼ` of j's centre (dimensionless). Default 0.5: a neighbour up the
    /// slope on a triangular lattice (offset 0.5 D = rⱼ) does not cover, a grain straight
    /// above does.
    pub cover_fraction: f64,
    /// Fewest surface particles for a line fit (particles). Default 3.
    pub min_points: usize,
}

impl Default for SurfaceOptions {
    fn default() -> Self {
        SurfaceOptions {
            wall_exclusion_d: 1.0,
            bottom_exclusion_d: 1.0,
            right_margin_d: 1.0,
            isolation_gap_d: 0.1,
            cover_fraction: 0.5,
            min_points: 3,
        }
    }
}

/// Errors of the surface measurement.
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceError {
    /// Inconsistent or non-finite input (wrong flag length, index out of range, NaN, …).
    InvalidInput(String),
    /// Fewer surface particles than [`SurfaceOptions::min_points`].
    TooFewSurfaceParticles {
        /// Particles found.
        found: usize,
        /// Particles needed.
        needed: usize,
    },
    /// The line fit failed (e.g. all surface particles in one column).
    Fit(StatsError),
}

impl fmt::Display for SurfaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SurfaceError::InvalidInput(m) => write!(f, "invalid surface input: {m}"),
            SurfaceError::TooFewSurfaceParticles { found, needed } => {
                write!(f, "{found} surface particles found, {needed} needed")
            }
            SurfaceError::Fit(e) => write!(f, "surface line fit failed: {e}"),
        }
    }
}

impl std::error::Error for SurfaceError {}

/// Mean diameter 2·⟨r⟩ of the disks (m); 0 for no disk.
pub fn mean_diameter(disks: &[Disk]) -> f64 {
    if disks.is_empty() {
        0.0
    } else {
        2.0 * disks.iter().map(|d| d.radius).sum::<f64>() / disks.len() as f64
    }
}

fn validate(input: &SurfaceInput<'_>, boundary: &[usize]) -> Result<(), SurfaceError> {
    let n = input.disks.len();
    for (name, flags) in [("frozen", input.frozen), ("in_flight", input.in_flight)] {
        if let Some(f) = flags {
            if f.len() != n {
                return Err(SurfaceError::InvalidInput(format!(
                    "{name} has {} flags for {n} disks",
                    f.len()
                )));
            }
        }
    }
    if let Some(&i) = boundary.iter().find(|&&i| i >= n) {
        return Err(SurfaceError::InvalidInput(format!(
            "boundary index {i} out of range for {n} disks"
        )));
    }
    if input
        .disks
        .iter()
        .any(|d| !(d.x.is_finite() && d.y.is_finite() && d.radius.is_finite() && d.radius > 0.0))
    {
        return Err(SurfaceError::InvalidInput(
            "disk coordinates must be finite and radii positive".into(),
        ));
    }
    let g = input.geometry;
    if !(g.left_wall_x.is_finite() && g.bottom_y.is_finite() && g.bottom_length > 0.0) {
        return Err(SurfaceError::InvalidInput(
            "geometry must be finite with a positive bottom length".into(),
        ));
    }
    Ok(())
}

/// Which disks are in flight: flagged, or isolated (no neighbour within contact distance
/// plus `gap`). Cell-free O(n²) search with an x-sorted sweep.
fn flying(disks: &[Disk], flags: Option<&[bool]>, gap: f64) -> Vec<bool> {
    let n = disks.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| disks[a].x.total_cmp(&disks[b].x));
    let r_max = disks.iter().map(|d| d.radius).fold(0.0, f64::max);
    let mut has_neighbour = vec![false; n];
    for (k, &i) in order.iter().enumerate() {
        let di = disks[i];
        for &j in &order[k + 1..] {
            let dj = disks[j];
            if dj.x - di.x > di.radius + r_max + gap {
                break;
            }
            let reach = di.radius + dj.radius + gap;
            if (dj.x - di.x).powi(2) + (dj.y - di.y).powi(2) < reach * reach {
                has_neighbour[i] = true;
                has_neighbour[j] = true;
            }
        }
    }
    (0..n)
        .map(|i| !has_neighbour[i] || flags.is_some_and(|f| f[i]))
        .collect()
}

/// Selects the **top free surface** among the boundary vertices of the pile.
///
/// `boundary` holds indices into `input.disks` of the boundary vertices of the (weighted)
/// alpha shape, in any order, duplicates allowed. A boundary disk i is a top-surface particle
/// if and only if all of the following hold (D = mean diameter of all disks):
///
/// 1. it is not frozen on the sticky bottom (`frozen`), and its centre is at least
///    `bottom_exclusion_d·D` above the bottom (the base row);
/// 2. its centre is at least `wall_exclusion_d·D` right of the left wall (the wall column);
/// 3. its centre is left of the bottom's right end minus `right_margin_d·D` (the face that
///    hangs over the edge);
/// 4. it is not in flight: not flagged `in_flight` and not isolated (some disk within
///    `rᵢ + rⱼ + isolation_gap_d·D` of its centre);
/// 5. it is not *covered*: no other disk j that is not in flight has `yⱼ > yᵢ` and
///    `|xⱼ − xᵢ| < cover_fraction·rⱼ`, i.e. the vertical line up from i's centre passes near
///    the middle of a grain above it. This removes the rims of holes inside the pile and the
///    underside of overhangs, which are boundary vertices too.
///
/// Returns the surviving indices sorted by x (ties by index), without duplicates.
///
/// # Errors
/// [`SurfaceError::InvalidInput`] for flags of the wrong length, an index out of range, a
/// non-finite coordinate, a non-positive radius or a bad geometry.
pub fn select_top_surface(
    input: &SurfaceInput<'_>,
    boundary: &[usize],
    options: &SurfaceOptions,
) -> Result<Vec<usize>, SurfaceError> {
    validate(input, boundary)?;
    let disks = input.disks;
    let d = mean_diameter(disks);
    let g = input.geometry;
    let fly = flying(disks, input.in_flight, options.isolation_gap_d * d);
    let right_end = g.left_wall_x + g.bottom_length - options.right_margin_d * d;

    // Non-flying disks sorted by x, for the cover test.
    let mut solid: Vec<usize> = (0..disks.len()).filter(|&j| !fly[j]).collect();
    solid.sort_by(|&a, &b| disks[a].x.total_cmp(&disks[b].x));
    let r_max = disks.iter().map(|d| d.radius).fold(0.0, f64::max);
    let xs: Vec<f64> = solid.iter().map(|&j| disks[j].x).collect();

    let covered = |i: usize| {
        let di = disks[i];
        let reach = options.cover_fraction * r_max;
        let lo = xs.partition_point(|&x| x < di.x - reach);
        solid[lo..]
            .iter()
            .take_while(|&&j| disks[j].x <= di.x + reach)
            .any(|&j| {
                let dj = disks[j];
                j != i && dj.y > di.y && (dj.x - di.x).abs() < options.cover_fraction * dj.radius
            })
    };

    let mut out: Vec<usize> = boundary
        .iter()
        .copied()
        .filter(|&i| {
            let di = disks[i];
            !input.frozen.is_some_and(|f| f[i])
                && di.y - g.bottom_y >= options.bottom_exclusion_d * d
                && di.x - g.left_wall_x >= options.wall_exclusion_d * d
                && di.x <= right_end
                && !fly[i]
                && !covered(i)
        })
        .collect();
    out.sort_by(|&a, &b| disks[a].x.total_cmp(&disks[b].x).then(a.cmp(&b)));
    out.dedup();
    Ok(out)
}

/// Angle of repose and surface roughness of one snapshot.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceMeasurement {
    /// Angle of repose `atan(−slope)` of the fitted surface line (degrees); positive for a pile
    /// descending to the right.
    pub angle_deg: f64,
    /// Surface roughness: standard deviation of the *perpendicular* distances of the surface
    /// particles' centres from the fitted line, divided by the mean diameter (D). With the
    /// residuals' mean zero this is `rms_vertical_residual·cos(angle)/D`, divisor n (it
    /// describes this configuration, it does not estimate a noise parameter).
    pub roughness_d: f64,
    /// Mean diameter of all disks used as the unit of roughness (m).
    pub mean_diameter_m: f64,
    /// The least-squares line y(x) through the surface particles' centres (vertical
    /// residuals; slope dimensionless, lengths in m).
    pub line: LineFit,
    /// Indices of the surface particles, sorted by x.
    pub surface: Vec<usize>,
}

/// Fits the surface line to the given surface particles (indices into `disks`) and returns
/// the angle of repose and the roughness. The line is an ordinary least-squares fit of y on
/// x through the centres.
///
/// # Errors
/// [`SurfaceError::TooFewSurfaceParticles`] below `min_points`; [`SurfaceError::Fit`] if the
/// points are all in one column; [`SurfaceError::InvalidInput`] for an index out of range.
pub fn measure_surface_line(
    disks: &[Disk],
    surface: &[usize],
    min_points: usize,
) -> Result<SurfaceMeasurement, SurfaceError> {
    if let Some(&i) = surface.iter().find(|&&i| i >= disks.len()) {
        return Err(SurfaceError::InvalidInput(format!(
            "surface index {i} out of range"
        )));
    }
    let needed = min_points.max(2);
    if surface.len() < needed {
        return Err(SurfaceError::TooFewSurfaceParticles {
            found: surface.len(),
            needed,
        });
    }
    let x: Vec<f64> = surface.iter().map(|&i| disks[i].x).collect();
    let y: Vec<f64> = surface.iter().map(|&i| disks[i].y).collect();
    let line = fit_line(&x, &y).map_err(SurfaceError::Fit)?;
    let d = mean_diameter(disks);
    let cos = 1.0 / (1.0 + line.slope * line.slope).sqrt();
    Ok(SurfaceMeasurement {
        angle_deg: (-line.slope).atan().to_degrees(),
        roughness_d: line.rms_residual * cos / d,
        mean_diameter_m: d,
        line,
        surface: surface.to_vec(),
    })
}

/// [`select_top_surface`] followed by [`measure_surface_line`].
///
/// # Errors
/// As those two functions.
pub fn measure_surface(
    input: &SurfaceInput<'_>,
    boundary: &[usize],
    options: &SurfaceOptions,
) -> Result<SurfaceMeasurement, SurfaceError> {
    let surface = select_top_surface(input, boundary, options)?;
    measure_surface_line(input.disks, &surface, options.min_points)
}

/// The paper's measurement on one snapshot: boundary vertices of the weighted alpha shape
/// (weights r², `alpha` in m², `None` for the paper's α = D̄², in `mode`), then
/// [`select_top_surface`] and [`measure_surface_line`].
///
/// # Errors
/// [`SurfaceError::InvalidInput`] if the alpha shape rejects the disks or α, else as
/// [`measure_surface`].
pub fn measure_surface_alpha(
    input: &SurfaceInput<'_>,
    alpha: Option<f64>,
    mode: super::alpha_shape::AlphaMode,
    options: &SurfaceOptions,
) -> Result<SurfaceMeasurement, SurfaceError> {
    use super::alpha_shape::{default_alpha, AlphaShape};
    let alpha = alpha.unwrap_or_else(|| default_alpha(input.disks));
    let shape = AlphaShape::new(input.disks, alpha, mode)
        .map_err(|e| SurfaceError::InvalidInput(format!("alpha shape: {e}")))?;
    measure_surface(input, &shape.boundary_vertices(), options)
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: f64 = 0.8e-3;
    const R: f64 = 0.4e-3;

    fn geometry() -> PileGeometry {
        PileGeometry {
            left_wall_x: 0.0,
            bottom_y: 0.0,
            bottom_length: 51.25 * D,
        }
    }

    /// A triangular-lattice pile (horizontal rows, spacing D, rows √3/2·D apart) filling the
    /// region under the line y = h − x·tanθ, from the wall to the bottom's right end.
    /// Returns the disks and the index of the base row flag.
    fn lattice_pile(h: f64, theta_deg: f64) -> (Vec<Disk>, Vec<bool>) {
        let t = theta_deg.to_radians().tan();
        let dy = 3f64.sqrt() / 2.0 * D;
        let mut disks = Vec::new();
        let mut frozen = Vec::new();
        for row in 0..200 {
            let y = R + row as f64 * dy;
            let offset = if row % 2 == 0 { R } else { D };
            for col in 0..200 {
                let x = offset + col as f64 * D;
                if x > geometry().bottom_length - R {
                    break;
                }
                if y + R <= h - x * t {
                    disks.push(Disk { x, y, radius: R });
                    frozen.push(row == 0);
                }
            }
        }
        (disks, frozen)
    }

    /// Stand-in for the alpha-shape boundary: disks with fewer than 6 touching neighbours
    /// (on a full triangular lattice every interior disk has 6). This marks the top, the wall
    /// column, the base row, the right face and hole rims, like the alpha shape would.
    fn lattice_boundary(disks: &[Disk]) -> Vec<usize> {
        (0..disks.len())
            .filter(|&i| {
                let n = disks
                    .iter()
                    .filter(|d| {
                        let r2 = (d.x - disks[i].x).powi(2) + (d.y - disks[i].y).powi(2);
                        r2 > 0.0 && r2 < (1.05 * D).powi(2)
                    })
                    .count();
                n < 6
            })
            .collect()
    }

    fn input<'a>(disks: &'a [Disk], frozen: &'a [bool]) -> SurfaceInput<'a> {
        SurfaceInput {
            disks,
            frozen: Some(frozen),
            in_flight: None,
            geometry: geometry(),
        }
    }

    /// Bound on the angle error of an OLS line through points whose vertical distances from
    /// the true line lie in [lo, hi]: the slope error is Σ(xᵢ−x̄)eᵢ/Sxx with |eᵢ − (lo+hi)/2|
    /// ≤ (hi−lo)/2, hence |Δm| ≤ (hi−lo)/2·Σ|xᵢ−x̄|/Sxx; the angle error is ≤ |Δm| (rad),
    /// since d(atan m)/dm ≤ 1.
    fn angle_error_bound_deg(disks: &[Disk], surface: &[usize], h: f64, t: f64) -> f64 {
        let e: Vec<f64> = surface
            .iter()
            .map(|&i| h - disks[i].x * t - disks[i].y)
            .collect();
        let (lo, hi) = e
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let x: Vec<f64> = surface.iter().map(|&i| disks[i].x).collect();
        let mx = x.iter().sum::<f64>() / x.len() as f64;
        let sabs: f64 = x.iter().map(|v| (v - mx).abs()).sum();
        let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
        (0.5 * (hi - lo) * sabs / sxx).to_degrees()
    }

    #[test]
    fn lattice_pile_at_25_degrees_gives_25_degrees() {
        let theta = 25.0;
        let h = 24.0 * D;
        let (mut disks, mut frozen) = lattice_pile(h, theta);
        // A tower of 4 grains on the wall above the pile (wall column) and two touching grains
        // falling past the bottom's right end: both are boundary, neither is top surface.
        let n0 = disks.len();
        for k in 0..4 {
            disks.push(Disk {
                x: R,
                y: h + 2.0 * D + k as f64 * D,
                radius: R,
            });
        }
        let xr = geometry().bottom_length + 0.6 * D;
        disks.push(Disk {
            x: xr,
            y: -2.0 * D,
            radius: R,
        });
        disks.push(Disk {
            x: xr,
            y: -2.0 * D - D,
            radius: R,
        });
        frozen.resize(disks.len(), false);
        let boundary = lattice_boundary(&disks);
        assert!(boundary.iter().any(|&i| i >= n0)); // the extras are boundary candidates
        let m = measure_surface(
            &input(&disks, &frozen),
            &boundary,
            &SurfaceOptions::default(),
        )
        .unwrap();
        assert!(m.surface.iter().all(|&i| i < n0));
        // Every selected disk is a top-of-column disk: nothing of the pile above it within
        // half a radius horizontally; and they span the pile from near the wall to the foot.
        let t = theta.to_radians().tan();
        let bound = angle_error_bound_deg(&disks, &m.surface, h, t);
        // The staircase quantization bounds the error (worst case over all sawtooth patterns;
        // here ≈ 2°); the bound itself must be small for the test to mean anything. The exact
        // line test below checks the fit to 0.05°.
        assert!(bound < 2.5, "bound {bound}");
        assert!(
            (m.angle_deg - theta).abs() <= bound,
            "{} vs {theta} ± {bound}",
            m.angle_deg
        );
        // Surface points lie within one row spacing (0.87 D) below the line: roughness is a
        // fraction of that band, and not zero for a staircase.
        assert!(
            m.roughness_d > 0.05 && m.roughness_d < 0.87 / 2.0,
            "{}",
            m.roughness_d
        );
        assert!((m.mean_diameter_m - D).abs() < 1e-15);
        // The surface runs along the whole slope: from within 3 D of the wall to within 3 D
        // of the foot (where the slope meets the base-row exclusion band).
        let first = disks[m.surface[0]].x;
        assert!(first < 3.0 * D, "{first}");
        assert!(m.surface.len() > 30);
    }

    #[test]
    fn chain_on_a_known_line_gives_its_angle_and_perpendicular_roughness() {
        // 40 disks spaced D along the line y = 30 D − x·tan25°, starting at x = 2 D, displaced
        // alternately by ±δ = ±0.1 D perpendicular to it.
        let theta = 25f64.to_radians();
        let (c, s) = (theta.cos(), theta.sin());
        let delta = 0.1 * D;
        let disks: Vec<Disk> = (0..40)
            .map(|k| {
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                let (x, y) = (
                    2.0 * D + k as f64 * D * c,
                    30.0 * D - (2.0 * D + k as f64 * D * c) * theta.tan(),
                );
                // Unit normal (sin θ, cos θ) points up-right, away from the slope.
                Disk {
                    x: x + sign * delta * s,
                    y: y + sign * delta * c,
                    radius: R,
                }
            })
            .collect();
        let frozen = vec![false; disks.len()];
        let all: Vec<usize> = (0..disks.len()).collect();
        let m = measure_surface(&input(&disks, &frozen), &all, &SurfaceOptions::default()).unwrap();
        assert_eq!(m.surface, all);
        // The alternating pattern tilts an OLS line by about 6δ/(n²·D cosθ) ≈ 4e-4 rad =
        // 0.02° for n = 40; 0.05° allows for that.
        assert!((m.angle_deg - 25.0).abs() < 0.05, "{}", m.angle_deg);
        // Perpendicular distances are ±δ: roughness 0.1 D. The same tilt changes it by far
        // less than 2 %; vertical distances would give δ/cos25° = 0.110 D, 10 % off.
        assert!((m.roughness_d - 0.1).abs() < 0.002, "{}", m.roughness_d);
    }

    #[test]
    fn flat_pile_gives_zero_angle_and_roughness() {
        // Flat top at 6 rows: a rectangle of lattice.
        let (disks, frozen) = lattice_pile(6.0 * 0.866 * D + D, 0.0);
        let boundary = lattice_boundary(&disks);
        let m = measure_surface(
            &input(&disks, &frozen),
            &boundary,
            &SurfaceOptions::default(),
        )
        .unwrap();
        let top = disks.iter().map(|d| d.y).fold(0.0, f64::max);
        assert!(m.surface.iter().all(|&i| disks[i].y == top));
        // All points at the same height: exact to rounding of the sums (1e-12 of a degree).
        assert!(m.angle_deg.abs() < 1e-9);
        assert!(m.roughness_d < 1e-9);
    }

    #[test]
    fn hole_and_grain_in_flight_are_ignored() {
        let (disks, frozen) = lattice_pile(24.0 * D, 25.0);
        let boundary = lattice_boundary(&disks);
        let reference = measure_surface(
            &input(&disks, &frozen),
            &boundary,
            &SurfaceOptions::default(),
        )
        .unwrap();

        // Remove a cluster of 7 grains deep inside the pile (a hole) and add a flying grain
        // 3 D above the surface at mid-slope, and one flagged in flight resting on the surface.
        let centre = disks
            .iter()
            .map(|d| (d.x, d.y))
            .min_by(|a, b| {
                let da = (a.0 - 12.0 * D).powi(2) + (a.1 - 5.0 * D).powi(2);
                let db = (b.0 - 12.0 * D).powi(2) + (b.1 - 5.0 * D).powi(2);
                da.total_cmp(&db)
            })
            .unwrap();
        let mut holed: Vec<Disk> = Vec::new();
        let mut fr = Vec::new();
        for (d, &f) in disks.iter().zip(&frozen) {
            if (d.x - centre.0).powi(2) + (d.y - centre.1).powi(2) > (1.1 * D).powi(2) {
                holed.push(*d);
                fr.push(f);
            }
        }
        assert_eq!(disks.len() - holed.len(), 7);
        let top_mid = reference
            .surface
            .iter()
            .map(|&i| disks[i])
            .min_by(|a, b| (a.x - 25.0 * D).abs().total_cmp(&(b.x - 25.0 * D).abs()))
            .unwrap();
        holed.push(Disk {
            x: top_mid.x,
            y: top_mid.y + 3.0 * D,
            radius: R,
        });
        holed.push(Disk {
            x: top_mid.x + 0.1 * D,
            y: top_mid.y + D,
            radius: R,
        });
        fr.extend([false, false]);
        let mut flight = vec![false; holed.len()];
        *flight.last_mut().unwrap() = true;

        let boundary = lattice_boundary(&holed);
        // The hole rim is part of the boundary candidates.
        let rim = boundary
            .iter()
            .filter(|&&i| {
                let d = holed[i];
                (d.x - centre.0).powi(2) + (d.y - centre.1).powi(2) < (2.1 * D).powi(2)
            })
            .count();
        assert!(rim >= 6, "rim {rim}");
        let inp = SurfaceInput {
            disks: &holed,
            frozen: Some(&fr),
            in_flight: Some(&flight),
            geometry: geometry(),
        };
        let m = measure_surface(&inp, &boundary, &SurfaceOptions::default()).unwrap();
        // Same surface particles (compare positions, indices shifted) and same line.
        let pos = |ds: &[Disk], s: &[usize]| -> Vec<(f64, f64)> {
            s.iter().map(|&i| (ds[i].x, ds[i].y)).collect()
        };
        assert_eq!(pos(&holed, &m.surface), pos(&disks, &reference.surface));
        assert!((m.angle_deg - reference.angle_deg).abs() < 1e-9);
    }

    #[test]
    fn bad_input_is_rejected() {
        let (disks, frozen) = lattice_pile(10.0 * D, 20.0);
        let opts = SurfaceOptions::default();
        assert!(select_top_surface(&input(&disks, &frozen), &[disks.len()], &opts).is_err());
        let short = vec![false; 3];
        assert!(select_top_surface(&input(&disks, &short), &[0], &opts).is_err());
        assert!(matches!(
            measure_surface(&input(&disks, &frozen), &[], &opts),
            Err(SurfaceError::TooFewSurfaceParticles { found: 0, .. })
        ));
    }
}
