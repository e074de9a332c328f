//! The adjacency complex closed by the exterior (reference §3.3): the exterior becomes a
//! virtual vertex E joined to every boundary triangle by a tetrahedron, so every triangle is
//! in exactly two tetrahedra. Tetrahedra are consistently oriented: inner ones positively
//! by exact geometry, exterior ones (p, q, r, E) with pqr the boundary triangle oriented
//! outward, so that E is on the positive side combinatorially.

use std::collections::HashMap;

use super::AdjacencyComplex;
use crate::complex::orient3d;
use crate::{Error, ErrorKind, Result};

/// The closed, consistently oriented adjacency complex.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedComplex {
    /// Index of the first exterior vertex (= the number of cells): every vertex from it on
    /// stands for the exterior. [`close_with_exterior`] adds one; the closure of a cell
    /// sheet (`draco::sheet`) adds several (its two sides and its rim).
    pub exterior: u32,
    /// Oriented tetrahedra: first the inner ones (input order), then one per boundary
    /// triangle with the exterior as last vertex.
    pub tetrahedra: Vec<[u32; 4]>,
    /// Number of inner tetrahedra.
    pub inner_count: usize,
}

/// Faces of a positively oriented tetrahedron, each oriented with its normal pointing out.
pub fn outward_faces(t: [u32; 4]) -> [[u32; 3]; 4] {
    [
        [t[1], t[2], t[3]],
        [t[0], t[3], t[2]],
        [t[0], t[1], t[3]],
        [t[0], t[2], t[1]],
    ]
}

fn sorted3(mut f: [u32; 3]) -> [u32; 3] {
    f.sort_unstable();
    f
}

/// Closes `complex` with the exterior vertex. Fails on a flat tetrahedron or a triangle in
/// more than two tetrahedra.
pub fn close_with_exterior(complex: &AdjacencyComplex) -> Result<ClosedComplex> {
    let p = |v: u32| complex.positions[v as usize];
    let mut tetrahedra = Vec::with_capacity(complex.tetrahedra.len() * 2);
    for t in &complex.tetrahedra {
        let o = orient3d(p(t[0]), p(t[1]), p(t[2]), p(t[3]));
        if o == 0.0 {
            return Err(Error::new(
                ErrorKind::Algorithm,
                format!("adjacency tetrahedron {t:?} is flat"),
            ));
        }
        tetrahedra.push(if o > 0.0 {
            *t
        } else {
            [t[1], t[0], t[2], t[3]]
        });
    }
    let mut face_uses: HashMap<[u32; 3], (u32, [u32; 3])> = HashMap::new();
    let mut counts: HashMap<[u32; 3], u32> = HashMap::new();
    for (i, &t) in tetrahedra.iter().enumerate() {
        for f in outward_faces(t) {
            let key = sorted3(f);
            *counts.entry(key).or_default() += 1;
            face_uses.insert(key, (i as u32, f));
        }
    }
    let mut boundary: Vec<([u32; 3], [u32; 3])> = Vec::new();
    for (key, &n) in &counts {
        match n {
            1 => boundary.push((*key, face_uses[key].1)),
            2 => {}
            _ => {
                return Err(Error::new(
                    ErrorKind::Algorithm,
                    format!("triangle {key:?} is in {n} tetrahedra"),
                ));
            }
        }
    }
    boundary.sort_unstable();
    let exterior = complex.positions.len() as u32;
    let inner_count = tetrahedra.len();
    tetrahedra.extend(boundary.iter().map(|(_, f)| [f[0], f[1], f[2], exterior]));
    Ok(ClosedComplex {
        exterior,
        tetrahedra,
        inner_count,
    })
}

/// Even permutations of (0, 1, 2, 3) listed as (i, j, k, l): the pairs (i, j) with the
/// ordered remainder (k, l).
fn remainder_in_orientation(t: [u32; 4], a: u32, b: u32) -> Option<[u32; 2]> {
    let ia = t.iter().position(|&v| v == a)?;
    let ib = t.iter().position(|&v| v == b)?;
    let rest: Vec<usize> = (0..4).filter(|&k| k != ia && k != ib).collect();
    let perm = [ia, ib, rest[0], rest[1]];
    let inversions = (0..4)
        .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
        .filter(|&(i, j)| perm[i] > perm[j])
        .count();
    let (x, y) = (t[rest[0]], t[rest[1]]);
    Some(if inversions % 2 == 0 { [x, y] } else { [y, x] })
}

impl ClosedComplex {
    /// Whether vertex `v` stands for the exterior.
    pub fn is_exterior(&self, v: u32) -> bool {
        v >= self.exterior
    }
}

/// One edge of the closed complex with the ring of tetrahedra around it.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeRing {
    /// The edge (a, b), a < b (so b may be the exterior, a never is).
    pub edge: [u32; 2],
    /// Tetrahedra around the edge, turning counter-clockwise about the direction a → b.
    pub tetrahedra: Vec<u32>,
}

/// The rings of tetrahedra around every edge of `closed` with a cell end, sorted by edge
/// (edges between two exterior vertices have no interface and are skipped). Fails when a
/// ring is not a single cycle (a non-manifold edge).
pub fn edge_rings(closed: &ClosedComplex) -> Result<Vec<EdgeRing>> {
    let mut around: HashMap<[u32; 2], Vec<u32>> = HashMap::new();
    let mut across: HashMap<[u32; 3], Vec<u32>> = HashMap::new();
    for (i, t) in closed.tetrahedra.iter().enumerate() {
        for a in 0..4 {
            for b in a + 1..4 {
                let e = [t[a].min(t[b]), t[a].max(t[b])];
                around.entry(e).or_default().push(i as u32);
            }
        }
        for f in outward_faces(*t) {
            across.entry(sorted3(f)).or_default().push(i as u32);
        }
    }
    let mut edges: Vec<[u32; 2]> = around
        .keys()
        .copied()
        .filter(|e| !closed.is_exterior(e[0]))
        .collect();
    edges.sort_unstable();
    let mut rings = Vec::with_capacity(edges.len());
    for [a, b] in edges {
        let tets = &around[&[a, b]];
        let ring = walk_ring(closed, &across, a, b, tets[0])?;
        if ring.len() != tets.len() {
            return Err(Error::new(
                ErrorKind::Algorithm,
                format!(
                    "edge [{a}, {b}] has {} tetrahedra but a ring of {}: non-manifold",
                    tets.len(),
                    ring.len()
                ),
            ));
        }
        rings.push(EdgeRing {
            edge: [a, b],
            tetrahedra: ring,
        });
    }
    Ok(rings)
}

fn walk_ring(
    closed: &ClosedComplex,
    across: &HashMap<[u32; 3], Vec<u32>>,
    a: u32,
    b: u32,
    start: u32,
) -> Result<Vec<u32>> {
    let broken = || {
        Error::new(
            ErrorKind::Algorithm,
            format!("the tetrahedra around edge [{a}, {b}] are not consistently oriented"),
        )
    };
    let mut ring = vec![start];
    let mut current = start;
    loop {
        let [_, y] = remainder_in_orientation(closed.tetrahedra[current as usize], a, b)
            .ok_or_else(broken)?;
        let shared = across.get(&sorted3([a, b, y])).ok_or_else(broken)?;
        let next = *shared.iter().find(|&&t| t != current).ok_or_else(broken)?;
        if next == start {
            return Ok(ring);
        }
        let [x_next, _] =
            remainder_in_orientation(closed.tetrahedra[next as usize], a, b).ok_or_else(broken)?;
        if x_next != y || ring.len() > closed.tetrahedra.len() {
            return Err(broken());
        }
        ring.push(next);
        current = next;
    }
}
