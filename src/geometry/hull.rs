//! The 3D convex hull of a point set (incremental construction, index-based) and its
//! volume. Every decision (collinearity, coplanarity, face visibility) is taken with
//! Shewchuk's exact predicates, so the hull is correct for any input, including grid-like
//! points with many coplanar and collinear subsets; degenerate inputs (fewer than four
//! points, all collinear or all coplanar) give an empty hull of volume 0.

use std::collections::HashMap;

use robust::{Coord, Coord3D, orient2d, orient3d};

use super::vec::{Vec3, tetra_signed_volume};

/// A convex hull: outward-oriented triangles over the input point indices and its volume.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConvexHull {
    /// Hull triangles (indices into the input points), counter-clockwise seen from outside.
    /// Empty when the input is degenerate (no three-dimensional hull).
    pub faces: Vec<[u32; 3]>,
    /// Enclosed volume (0 for a degenerate input).
    pub volume: f64,
}

/// The convex hull of `points`. Points coplanar with a hull face but not strictly outside
/// the current hull are skipped, so the result never holds zero-area faces.
pub fn convex_hull(points: &[Vec3]) -> ConvexHull {
    let Some(seed) = initial_tetrahedron(points) else {
        return ConvexHull::default();
    };
    let mut faces = seed_faces(points, seed);
    for p in 0..points.len() as u32 {
        if seed.contains(&p) {
            continue;
        }
        add_point(points, &mut faces, p);
    }
    let reference = points[seed[0] as usize];
    let volume = faces
        .iter()
        .map(|f| {
            tetra_signed_volume(
                points[f[0] as usize],
                points[f[1] as usize],
                points[f[2] as usize],
                reference,
            )
        })
        .sum::<f64>()
        .abs();
    ConvexHull { faces, volume }
}

/// The volume of the convex hull of `points` (0 for degenerate inputs).
pub fn convex_hull_volume(points: &[Vec3]) -> f64 {
    convex_hull(points).volume
}

fn c3(p: Vec3) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Exact sign of ((b − a) × (c − a))·(d − a): positive when d is on the side the
/// right-hand normal of abc points to.
fn side(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> f64 {
    -orient3d(c3(a), c3(b), c3(c), c3(d))
}

/// Exact collinearity of three points: all three axis projections have zero area.
fn collinear(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let proj = |p: Vec3, u: usize, v: usize| Coord { x: p[u], y: p[v] };
    [(0, 1), (1, 2), (2, 0)]
        .iter()
        .all(|&(u, v)| orient2d(proj(a, u, v), proj(b, u, v), proj(c, u, v)) == 0.0)
}

/// Four affinely independent points (exact tests), chosen far apart for a well-shaped
/// start, or `None` if the input has no 3D extent.
fn initial_tetrahedron(points: &[Vec3]) -> Option<[u32; 4]> {
    if points.len() < 4 {
        return None;
    }
    let sq = |a: Vec3, b: Vec3| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
    let p0 = (0..points.len()).min_by(|&i, &j| {
        points[i]
            .partial_cmp(&points[j])
            .unwrap_or(std::cmp::Ordering::Equal)
    })?;
    let a = points[p0];
    let p1 = (0..points.len())
        .filter(|&i| points[i] != a)
        .max_by(|&i, &j| sq(points[i], a).total_cmp(&sq(points[j], a)))?;
    let b = points[p1];
    let area = |c: Vec3| super::vec::norm(super::vec::triangle_cross(a, b, c));
    let p2 = (0..points.len())
        .filter(|&i| !collinear(a, b, points[i]))
        .max_by(|&i, &j| area(points[i]).total_cmp(&area(points[j])))?;
    let c = points[p2];
    let p3 = (0..points.len())
        .filter(|&i| side(a, b, c, points[i]) != 0.0)
        .max_by(|&i, &j| {
            let vi = tetra_signed_volume(a, b, c, points[i]).abs();
            let vj = tetra_signed_volume(a, b, c, points[j]).abs();
            vi.total_cmp(&vj)
        })?;
    Some([p0 as u32, p1 as u32, p2 as u32, p3 as u32])
}

/// The four outward faces of the seed tetrahedron.
fn seed_faces(points: &[Vec3], s: [u32; 4]) -> Vec<[u32; 3]> {
    let [a, b, c, d] = s;
    let pt = |i: u32| points[i as usize];
    // Orient abc so that d is below it (on the negative side).
    let (b, c) = if side(pt(a), pt(b), pt(c), pt(d)) > 0.0 {
        (c, b)
    } else {
        (b, c)
    };
    vec![[a, b, c], [a, d, b], [b, d, c], [c, d, a]]
}

/// Adds point `p`: removes the faces that see it strictly and closes the hole with a fan
/// from the horizon to `p`. Points inside or on the hull leave it unchanged.
fn add_point(points: &[Vec3], faces: &mut Vec<[u32; 3]>, p: u32) {
    let pt = |i: u32| points[i as usize];
    let q = pt(p);
    let visible: Vec<bool> = faces
        .iter()
        .map(|f| side(pt(f[0]), pt(f[1]), pt(f[2]), q) > 0.0)
        .collect();
    if !visible.iter().any(|&v| v) {
        return;
    }
    let mut visible_edges: HashMap<(u32, u32), ()> = HashMap::new();
    for (f, _) in faces.iter().zip(&visible).filter(|(_, v)| **v) {
        for e in 0..3 {
            visible_edges.insert((f[e], f[(e + 1) % 3]), ());
        }
    }
    let mut horizon = Vec::new();
    for (f, _) in faces.iter().zip(&visible).filter(|(_, v)| **v) {
        for e in 0..3 {
            let (u, v) = (f[e], f[(e + 1) % 3]);
            if !visible_edges.contains_key(&(v, u)) {
                horizon.push((u, v));
            }
        }
    }
    let mut kept: Vec<[u32; 3]> = faces
        .iter()
        .zip(&visible)
        .filter(|(_, v)| !**v)
        .map(|(f, _)| *f)
        .collect();
    kept.extend(horizon.into_iter().map(|(u, v)| [u, v, p]));
    *faces = kept;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn cube_corners(s: f64) -> Vec<Vec3> {
        let mut v = Vec::new();
        for k in 0..2 {
            for j in 0..2 {
                for i in 0..2 {
                    v.push([i as f64 * s, j as f64 * s, k as f64 * s]);
                }
            }
        }
        v
    }

    /// Every hull face must have all points on its non-positive side (closed convex hull).
    fn assert_convex(points: &[Vec3], hull: &ConvexHull) {
        for f in &hull.faces {
            for p in points {
                let s = side(
                    points[f[0] as usize],
                    points[f[1] as usize],
                    points[f[2] as usize],
                    *p,
                );
                assert!(s <= 0.0, "point {p:?} outside face {f:?}");
            }
        }
        // Closed: every directed edge has its reverse.
        let mut edges = HashMap::new();
        for f in &hull.faces {
            for e in 0..3 {
                *edges.entry((f[e], f[(e + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(u, v), &n) in &edges {
            assert_eq!(n, 1);
            assert_eq!(edges.get(&(v, u)), Some(&1), "edge {u}-{v} unmatched");
        }
    }

    #[test]
    fn cube_with_grid_points_has_volume_of_the_cube() {
        // 5x5x5 lattice: many coplanar and collinear points.
        let mut pts = Vec::new();
        for k in 0..5 {
            for j in 0..5 {
                for i in 0..5 {
                    pts.push([i as f64 * 0.5, j as f64 * 0.5, k as f64 * 0.5]);
                }
            }
        }
        let hull = convex_hull(&pts);
        assert!((hull.volume - 8.0).abs() < 1e-12, "{}", hull.volume);
        assert_convex(&pts, &hull);
        let plain = convex_hull(&cube_corners(3.0));
        assert!((plain.volume - 27.0).abs() < 1e-12);
        assert_eq!(plain.faces.len(), 12);
    }

    #[test]
    fn tetrahedron_and_octahedron_volumes() {
        let tet = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        assert!((convex_hull_volume(&tet) - 1.0 / 6.0).abs() < 1e-15);
        let oct = [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 0.0],
            [0.2, 0.1, -0.3],
        ];
        let hull = convex_hull(&oct);
        assert!((hull.volume - 4.0 / 3.0).abs() < 1e-14);
        assert_eq!(hull.faces.len(), 8);
        assert_convex(&oct, &hull);
    }

    #[test]
    fn points_in_a_ball_stay_below_the_ball_volume_and_approach_it() {
        let mut rng = Rng::new(7);
        let mut pts = Vec::new();
        while pts.len() < 3000 {
            let p = [
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            ];
            let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
            if r2 <= 1.0 && r2 > 0.0 {
                pts.push(p);
            }
        }
        // Add points on the sphere so the hull gets close to the ball.
        for i in 0..2000 {
            let z = rng.uniform(-1.0, 1.0);
            let t = rng.uniform(0.0, std::f64::consts::TAU);
            let r = (1.0 - z * z).sqrt();
            pts.push([r * t.cos(), r * t.sin(), z]);
            let _ = i;
        }
        let hull = convex_hull(&pts);
        let ball = 4.0 / 3.0 * std::f64::consts::PI;
        assert!(hull.volume < ball);
        assert!(hull.volume > 0.98 * ball, "{} vs {}", hull.volume, ball);
        assert_convex(&pts, &hull);
    }

    #[test]
    fn degenerate_inputs_give_zero_volume() {
        assert_eq!(convex_hull_volume(&[]), 0.0);
        assert_eq!(convex_hull_volume(&[[0.0; 3]; 10]), 0.0);
        let line: Vec<Vec3> = (0..10).map(|i| [i as f64, 2.0 * i as f64, 0.5]).collect();
        assert_eq!(convex_hull_volume(&line), 0.0);
        // Coplanar points on a tilted plane x + y + z = 1.
        let plane: Vec<Vec3> = (0..20)
            .map(|i| {
                let (u, v) = ((i % 5) as f64 * 0.25, (i / 5) as f64 * 0.25);
                [u, v, 1.0 - u - v]
            })
            .collect();
        let hull = convex_hull(&plane);
        assert_eq!(hull.volume, 0.0);
        assert!(hull.faces.is_empty());
    }
}
