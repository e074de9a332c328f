//! Invariant checks on tetrahedrizations: a valid simplicial complex, a manifold
//! tetrahedrization (every inner triangle in exactly two tetrahedra, boundary triangles in
//! one) and no overlapping tetrahedra (exact orientation tests).
//!
//! Why the local overlap test suffices: when every tetrahedron has a non-zero exact
//! orientation, every triangle shared by two tetrahedra has their apexes strictly on
//! opposite sides, and the dihedral angles around every inner edge sum to 2π (not 4π, ...),
//! the union of tetrahedra is locally a single sheet everywhere except possibly at vertices
//! and along the boundary. For a connected pure complex whose boundary surface is embedded
//! (the carved Delaunay complex and the complexes obtained from it by flips), this implies
//! that no two tetrahedra overlap. A double covering around an inner vertex or a folded
//! boundary is not detected by these tests.

use super::build::{SimplicialComplex, from_tetrahedra};
use crate::geometry::vec::{Vec3, cross, dot, norm, sub};
use crate::{Error, ErrorKind, Result};

/// Exact orientation of tetrahedron abcd (the geometry module's predicate, re-exported
/// for the complex checks and their users): positive when d is on the side of the normal
/// of abc (right-hand rule), zero when coplanar.
pub use crate::geometry::predicates::orient3d;

/// Counts of a manifold tetrahedrization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TetrahedrizationStats {
    /// Tetrahedra.
    pub tetrahedra: usize,
    /// Triangles in two tetrahedra.
    pub inner_triangles: usize,
    /// Triangles in one tetrahedron (the boundary, "epidermis").
    pub boundary_triangles: usize,
}

fn algorithm(message: String) -> Error {
    Error::new(ErrorKind::Algorithm, message)
}

/// Checks that `tetrahedra` form a simplicial complex over `vertex_count` vertices (4
/// distinct in-range vertices each, no repeated tetrahedron; triangles and edges are
/// derived, hence consistent) and returns it.
pub fn check_simplicial(tetrahedra: &[[u32; 4]], vertex_count: usize) -> Result<SimplicialComplex> {
    from_tetrahedra(tetrahedra, vertex_count).map_err(|e| algorithm(e.message))
}

/// Checks that every triangle of `complex` is in one (boundary) or two (inner) tetrahedra.
pub fn check_manifold_tetrahedrization(
    complex: &SimplicialComplex,
) -> Result<TetrahedrizationStats> {
    let mut stats = TetrahedrizationStats {
        tetrahedra: complex.tetrahedra.len(),
        inner_triangles: 0,
        boundary_triangles: 0,
    };
    for (t, tri) in complex.triangles.iter().enumerate() {
        match complex.complex.coboundary(2, t as u32).len() {
            1 => stats.boundary_triangles += 1,
            2 => stats.inner_triangles += 1,
            n => return Err(algorithm(format!("triangle {tri:?} is in {n} tetrahedra"))),
        }
    }
    Ok(stats)
}

/// Checks that no two tetrahedra of `complex` overlap, with `positions` indexed by vertex
/// (see the module comment for what the local tests guarantee).
pub fn check_no_overlap(complex: &SimplicialComplex, positions: &[Vec3]) -> Result<()> {
    let n = complex.complex.count(0);
    if positions.len() < n {
        return Err(Error::invalid(format!(
            "{} positions for {n} vertices",
            positions.len()
        )));
    }
    let p = |v: u32| positions[v as usize];
    for t in &complex.tetrahedra {
        if orient3d(p(t[0]), p(t[1]), p(t[2]), p(t[3])) == 0.0 {
            return Err(algorithm(format!("tetrahedron {t:?} is flat")));
        }
    }
    for (i, tri) in complex.triangles.iter().enumerate() {
        let tets = complex.complex.coboundary(2, i as u32);
        if tets.len() != 2 {
            continue;
        }
        let side = |tet: u32| {
            let apex = apex(complex.tetrahedra[tet as usize], *tri);
            orient3d(p(tri[0]), p(tri[1]), p(tri[2]), p(apex)).signum()
        };
        if side(tets[0]) == side(tets[1]) {
            return Err(algorithm(format!(
                "the two tetrahedra on triangle {tri:?} are on the same side: they overlap"
            )));
        }
    }
    check_edge_windings(complex, positions)
}

/// The vertex of `tet` not in `tri`.
fn apex(tet: [u32; 4], tri: [u32; 3]) -> u32 {
    *tet.iter()
        .find(|v| !tri.contains(v))
        .expect("triangle of the tetrahedron")
}

/// Around every inner edge (all its triangles inner) the dihedral angles sum to 2π.
fn check_edge_windings(complex: &SimplicialComplex, positions: &[Vec3]) -> Result<()> {
    let c = &complex.complex;
    for (e, &[a, b]) in complex.edges.iter().enumerate() {
        let triangles = c.coboundary(1, e as u32);
        if triangles.iter().any(|&t| c.coboundary(2, t).len() != 2) {
            continue;
        }
        let mut tets: Vec<u32> = triangles
            .iter()
            .flat_map(|&t| c.coboundary(2, t).iter().copied())
            .collect();
        tets.sort_unstable();
        tets.dedup();
        let total: f64 = tets
            .iter()
            .map(|&t| {
                let others: Vec<u32> = complex.tetrahedra[t as usize]
                    .into_iter()
                    .filter(|&v| v != a && v != b)
                    .collect();
                dihedral_angle(positions, [a, b], [others[0], others[1]])
            })
            .sum();
        if (total - std::f64::consts::TAU).abs() > 1e-6 {
            return Err(algorithm(format!(
                "dihedral angles around inner edge [{a}, {b}] sum to {total:.6} rad, not 2π: \
                 tetrahedra overlap"
            )));
        }
    }
    Ok(())
}

/// Angle at edge ab between the half-planes through c and d.
fn dihedral_angle(positions: &[Vec3], [a, b]: [u32; 2], [c, d]: [u32; 2]) -> f64 {
    let (pa, pb) = (positions[a as usize], positions[b as usize]);
    let axis = sub(pb, pa);
    let nc = cross(axis, sub(positions[c as usize], pa));
    let nd = cross(axis, sub(positions[d as usize], pa));
    let cos = dot(nc, nd) / (norm(nc) * norm(nd));
    cos.clamp(-1.0, 1.0).acos()
}

/// Checks every invariant of a tetrahedrization at once: simplicial complex, manifold (each
/// triangle in one or two tetrahedra) and no overlap. The entry point to call after every
/// topology-changing operation.
pub fn check_tetrahedra(
    tetrahedra: &[[u32; 4]],
    positions: &[Vec3],
) -> Result<TetrahedrizationStats> {
    let complex = check_simplicial(tetrahedra, positions.len())?;
    let stats = check_manifold_tetrahedrization(&complex)?;
    check_no_overlap(&complex, positions)?;
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn octahedron() -> (Vec<Vec3>, Vec<[u32; 4]>) {
        // Centre 0 and the 6 axis points; 8 tetrahedra around the centre.
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let mut tets = Vec::new();
        for x in [1, 2] {
            for y in [3, 4] {
                for z in [5, 6] {
                    tets.push([0, x, y, z]);
                }
            }
        }
        (positions, tets)
    }

    #[test]
    fn octahedron_is_a_valid_tetrahedrization() {
        let (positions, tets) = octahedron();
        let stats = check_tetrahedra(&tets, &positions).unwrap();
        assert_eq!(stats.tetrahedra, 8);
        assert_eq!(stats.boundary_triangles, 8);
        assert_eq!(stats.inner_triangles, 12);
    }

    #[test]
    fn overlapping_tetrahedra_are_detected() {
        let (mut positions, tets) = octahedron();
        // Move vertex 1 to the other side: the tetrahedra on +x now fold over those on -x.
        positions[1] = [-0.5, 0.0, 0.0];
        assert!(check_tetrahedra(&tets, &positions).is_err());
        // A third tetrahedron on a shared triangle breaks the manifold check.
        let (positions, mut tets) = octahedron();
        tets.push([1, 3, 5, 2]);
        let err = check_tetrahedra(&tets, &positions).unwrap_err();
        assert_eq!(err.kind, ErrorKind::Algorithm);
    }

    #[test]
    fn flat_tetrahedron_is_detected() {
        let positions = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
        assert!(check_tetrahedra(&[[0, 1, 2, 3]], &positions).is_err());
        assert!(orient3d(positions[0], positions[1], positions[2], [0.0, 0.0, 1.0]) > 0.0);
    }

    #[test]
    fn double_winding_around_an_edge_is_detected() {
        // Six tetrahedra around edge 0-1 whose ring 2..7 winds twice around the z axis.
        let mut positions = vec![[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]];
        for k in 0..6 {
            let a = k as f64 * 2.0 * std::f64::consts::TAU / 6.0 + 0.1;
            positions.push([a.cos(), a.sin(), 0.0]);
        }
        let tets: Vec<[u32; 4]> = (0..6).map(|k| [0, 1, 2 + k, 2 + (k + 1) % 6]).collect();
        assert!(check_tetrahedra(&tets, &positions).is_err());
    }
}
