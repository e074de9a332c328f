//! Tests of the 3D Delaunay tetrahedrization.

use super::*;
use crate::geometry::vec::tetra_signed_volume;
use std::collections::{BTreeSet, HashSet};

fn random_points(n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| [rng.next_f64(), rng.next_f64(), rng.next_f64()])
        .collect()
}

fn lattice(n: usize) -> Vec<Vec3> {
    let mut pts = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                pts.push([i as f64, j as f64, k as f64]);
            }
        }
    }
    pts
}

/// The tetrahedra as a set of sorted index quadruples.
fn tet_set(d: &Delaunay3) -> BTreeSet<[u32; 4]> {
    d.tetrahedra
        .iter()
        .map(|t| {
            let mut s = *t;
            s.sort_unstable();
            s
        })
        .collect()
}

fn total_volume(d: &Delaunay3, pts: &[Vec3]) -> f64 {
    d.tetrahedra
        .iter()
        .map(|t| {
            let p = t.map(|v| pts[v as usize]);
            tetra_signed_volume(p[0], p[1], p[2], p[3])
        })
        .sum()
}

/// Volume enclosed by the hull triangles (sum of the cones from the first hull vertex).
fn hull_volume(d: &Delaunay3, pts: &[Vec3]) -> f64 {
    let hull = d.hull_triangles();
    let o = pts[hull[0][0] as usize];
    hull.iter()
        .map(|f| {
            let p = f.map(|v| pts[v as usize]);
            tetra_signed_volume(o, p[0], p[1], p[2])
        })
        .sum()
}

/// Every structural and geometric invariant that does not need a reference.
fn check_invariants(d: &Delaunay3, pts: &[Vec3]) {
    assert_eq!(d.dimension, 3);
    d.validate(pts).unwrap();
    // Every kept point is a vertex, no duplicate is.
    let used: HashSet<u32> = d.tetrahedra.iter().flatten().copied().collect();
    let dups: HashSet<u32> = d.duplicates.iter().map(|p| p.0).collect();
    for i in 0..pts.len() as u32 {
        assert_eq!(used.contains(&i), !dups.contains(&i), "point {i}");
    }
    // Faces: inner ones shared by exactly two tetrahedra, hull ones by one.
    let mut face_count = std::collections::HashMap::new();
    let mut edges = HashSet::new();
    for t in &d.tetrahedra {
        for i in 0..4 {
            let mut f: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| t[k]).collect();
            f.sort_unstable();
            *face_count.entry(f).or_insert(0) += 1;
            for j in i + 1..4 {
                edges.insert((t[i].min(t[j]), t[i].max(t[j])));
            }
        }
    }
    let hull = d.hull_triangles();
    let hull_set: HashSet<Vec<u32>> = hull
        .iter()
        .map(|f| {
            let mut f = f.to_vec();
            f.sort_unstable();
            f
        })
        .collect();
    assert_eq!(hull_set.len(), hull.len());
    for (f, c) in &face_count {
        assert_eq!(*c, if hull_set.contains(f) { 1 } else { 2 }, "face {f:?}");
    }
    // Euler characteristic of a triangulated ball.
    let chi = used.len() as i64 - edges.len() as i64 + face_count.len() as i64
        - d.tetrahedra.len() as i64;
    assert_eq!(chi, 1);
    // The hull is closed (Euler characteristic 2) and convex: no point strictly outside
    // any hull triangle.
    let mut hull_edges = HashSet::new();
    let mut hull_vertices = HashSet::new();
    for f in &hull {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            hull_edges.insert((a.min(b), a.max(b)));
            hull_vertices.insert(a);
        }
    }
    let hull_chi = hull_vertices.len() as i64 - hull_edges.len() as i64 + hull.len() as i64;
    assert_eq!(hull_chi, 2);
    for f in &hull {
        let p = f.map(|v| pts[v as usize]);
        assert!(pts.iter().all(|&q| orient3d(p[0], p[1], p[2], q) <= 0.0));
    }
    // The tetrahedra tile the hull: no overlap, no gap.
    let (vt, vh) = (total_volume(d, pts), hull_volume(d, pts));
    assert!((vt - vh).abs() <= 1e-9 * vh.abs(), "{vt} vs {vh}");
}

/// No point strictly inside any circumsphere (brute force, small inputs).
fn check_empty_spheres(d: &Delaunay3, pts: &[Vec3]) {
    for t in &d.tetrahedra {
        let p = t.map(|v| pts[v as usize]);
        for &q in pts {
            assert!(insphere(p[0], p[1], p[2], p[3], q) <= 0.0, "tet {t:?}");
        }
    }
}

#[test]
fn random_points_satisfy_all_invariants() {
    let pts = random_points(3000, 1);
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    // About 6.5 tetrahedra per point for uniform random points.
    let ratio = d.tetrahedra.len() as f64 / pts.len() as f64;
    assert!((5.5..7.0).contains(&ratio), "{ratio}");
}

#[test]
fn small_random_sets_have_empty_circumspheres() {
    for seed in 0..5 {
        let pts = random_points(80, seed);
        let d = delaunay_3d(&pts).unwrap();
        check_invariants(&d, &pts);
        check_empty_spheres(&d, &pts);
    }
}

#[test]
fn cubic_lattice_is_a_delaunay_triangulation_of_the_cube() {
    let pts = lattice(5);
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    check_empty_spheres(&d, &pts);
    assert!((total_volume(&d, &pts) - 64.0).abs() < 1e-9);
    // Each unit cube splits into tetrahedra of total volume 1: 4 × 4 faces per side,
    // two triangles per square on the hull.
    assert_eq!(d.hull_triangles().len(), 6 * 16 * 2);
}

#[test]
fn exactly_cospherical_points() {
    // All integer points at distance 3 from the origin: (±3,0,0)... and (±2,±2,±1)...
    let mut pts = Vec::new();
    for x in -3i32..=3 {
        for y in -3i32..=3 {
            for z in -3i32..=3 {
                if x * x + y * y + z * z == 9 {
                    pts.push([x as f64, y as f64, z as f64]);
                }
            }
        }
    }
    assert_eq!(pts.len(), 30);
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    check_empty_spheres(&d, &pts);
    // With the centre added, every tetrahedron has the centre as a vertex.
    pts.push([0.0, 0.0, 0.0]);
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    check_empty_spheres(&d, &pts);
    assert!(d.tetrahedra.iter().all(|t| t.contains(&30)));
}

#[test]
fn points_on_a_sphere_are_all_on_the_hull() {
    let mut rng = Rng::new(5);
    let pts: Vec<Vec3> = (0..300)
        .map(|_| {
            let v = [rng.normal(), rng.normal(), rng.normal()];
            crate::geometry::vec::normalize(v)
        })
        .collect();
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    let hull_vertices: HashSet<u32> = d.hull_triangles().into_iter().flatten().collect();
    assert_eq!(hull_vertices.len(), pts.len());
}

#[test]
fn coplanar_hull_facet_with_cocircular_points() {
    // A pyramid whose base is a 6×6 grid in z = 0 and an apex above its centre.
    let mut pts: Vec<Vec3> = Vec::new();
    for j in 0..6 {
        for i in 0..6 {
            pts.push([i as f64, j as f64, 0.0]);
        }
    }
    pts.push([2.5, 2.5, 3.0]);
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    check_empty_spheres(&d, &pts);
    assert!((total_volume(&d, &pts) - 25.0).abs() < 1e-9);
}

#[test]
fn result_does_not_depend_on_input_order() {
    for pts in [lattice(4), random_points(500, 3)] {
        let d = delaunay_3d(&pts).unwrap();
        let mut rng = Rng::new(11);
        let mut perm: Vec<usize> = (0..pts.len()).collect();
        for i in (1..perm.len()).rev() {
            perm.swap(i, rng.below(i as u64 + 1) as usize);
        }
        let shuffled: Vec<Vec3> = perm.iter().map(|&i| pts[i]).collect();
        let e = delaunay_3d(&shuffled).unwrap();
        let mapped: BTreeSet<[u32; 4]> = e
            .tetrahedra
            .iter()
            .map(|t| {
                let mut s = t.map(|v| perm[v as usize] as u32);
                s.sort_unstable();
                s
            })
            .collect();
        assert_eq!(mapped, tet_set(&d));
        // And the same input twice gives the same output, bit for bit.
        assert_eq!(delaunay_3d(&pts).unwrap(), d);
    }
}

#[test]
fn duplicates_are_reported_and_left_out() {
    let base = random_points(200, 7);
    let mut pts = base.clone();
    pts.insert(0, base[10]); // the copy comes first: it is the one kept
    pts.extend_from_slice(&[base[3], base[3], base[50]]);
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    assert_eq!(d.duplicates, vec![(11, 0), (201, 4), (202, 4), (203, 51)]);
    // Same tetrahedra as the set without duplicates (indices shifted by the leading copy).
    let reference = delaunay_3d(&base).unwrap();
    let shifted: BTreeSet<[u32; 4]> = tet_set(&d)
        .into_iter()
        .map(|t| {
            let mut s = t.map(|v| if v == 0 { 10 } else { v - 1 });
            s.sort_unstable();
            s
        })
        .collect();
    assert_eq!(shifted, tet_set(&reference));
    // Signed zeros are the same position.
    let z = delaunay_3d(&[[0.0, 0.0, 0.0], [-0.0, 0.0, -0.0]]).unwrap();
    assert_eq!(z.duplicates, vec![(1, 0)]);
}

#[test]
fn degenerate_inputs_have_lower_dimension_and_no_tetrahedra() {
    let cases: Vec<(Vec<Vec3>, u8)> = vec![
        (vec![], 0),
        (vec![[1.0, 2.0, 3.0]], 0),
        (vec![[1.0, 2.0, 3.0]; 5], 0),
        (vec![[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]], 1),
        ((0..50).map(|i| [i as f64 * 0.1, 0.0, 1.0]).collect(), 1),
        (vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 2),
        // A tilted plane, exactly: integer coordinates with z = x + 2y.
        (
            random_points(100, 2)
                .into_iter()
                .map(|p| {
                    let (x, y) = ((p[0] * 1000.0).floor(), (p[1] * 1000.0).floor());
                    [x, y, x + 2.0 * y]
                })
                .collect(),
            2,
        ),
    ];
    for (pts, dim) in cases {
        let d = delaunay_3d(&pts).unwrap();
        assert_eq!(d.dimension, dim, "{} points", pts.len());
        assert!(d.tetrahedra.is_empty() && d.neighbors.is_empty());
    }
    let d = delaunay_3d(&[[1.0, 2.0, 3.0]; 3]).unwrap();
    assert_eq!(d.duplicates, vec![(1, 0), (2, 0)]);
}

#[test]
fn four_and_five_points() {
    let pts = vec![
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let d = delaunay_3d(&pts).unwrap();
    check_invariants(&d, &pts);
    assert_eq!(d.tetrahedra.len(), 1);
    assert_eq!(d.neighbors, vec![[NO_NEIGHBOR; 4]]);
    assert_eq!(d.hull_triangles().len(), 4);
    // A fifth point inside splits it into four.
    let mut five = pts.clone();
    five.push([0.1, 0.1, 0.1]);
    let d = delaunay_3d(&five).unwrap();
    check_invariants(&d, &five);
    assert_eq!(d.tetrahedra.len(), 4);
    assert!(d.tetrahedra.iter().all(|t| t.contains(&4)));
}

#[test]
fn bad_coordinates_are_rejected() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e70] {
        let pts = vec![[0.0, 0.0, 0.0], [1.0, bad, 0.0]];
        let err = delaunay_3d(&pts).unwrap_err();
        assert_eq!(err.kind, ErrorKind::InvalidArgument);
    }
}

#[test]
fn hilbert_curve_visits_neighbouring_cells_in_order() {
    let bits = 3;
    let side = 1u32 << bits;
    let mut cells = vec![[0u32; 3]; (side * side * side) as usize];
    let mut seen = vec![false; cells.len()];
    for x in 0..side {
        for y in 0..side {
            for z in 0..side {
                let k = hilbert_key([x, y, z], bits) as usize;
                assert!(!seen[k], "key {k} twice");
                seen[k] = true;
                cells[k] = [x, y, z];
            }
        }
    }
    for w in cells.windows(2) {
        let dist: u32 = (0..3).map(|a| w[0][a].abs_diff(w[1][a])).sum();
        assert_eq!(dist, 1, "{:?} -> {:?}", w[0], w[1]);
    }
}

#[test]
fn validate_detects_a_non_delaunay_configuration() {
    let pts = lattice(3);
    let mut d = delaunay_3d(&pts).unwrap();
    d.validate(&pts).unwrap();
    d.tetrahedra[0].swap(0, 1);
    assert_eq!(d.validate(&pts).unwrap_err().kind, ErrorKind::Algorithm);
}
