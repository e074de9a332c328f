//! Builders of [`IncidenceComplex`]: from tetrahedra (deduplicating triangles and edges) and
//! from cells given as polygonal faces (cells → faces → edges → vertices).

use std::collections::HashMap;

use super::{Csr, IncidenceComplex};
use crate::{Error, Result};

/// A pure simplicial complex of tetrahedra with its incidence graph and the vertex tuples
/// (sorted) of its edges, triangles and tetrahedra; element `i` of degree d in `complex` is
/// `edges[i]`, `triangles[i]` or `tetrahedra[i]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimplicialComplex {
    /// The incidence graph.
    pub complex: IncidenceComplex,
    /// Edges as sorted vertex pairs, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// Triangles as sorted vertex triples, sorted lexicographically.
    pub triangles: Vec<[u32; 3]>,
    /// Tetrahedra as sorted vertex quadruples, in input order.
    pub tetrahedra: Vec<[u32; 4]>,
}

impl SimplicialComplex {
    /// Index of the triangle with these (any order) vertices.
    pub fn triangle_index(&self, mut t: [u32; 3]) -> Option<u32> {
        t.sort_unstable();
        self.triangles.binary_search(&t).ok().map(|i| i as u32)
    }

    /// Index of the edge with these (any order) vertices.
    pub fn edge_index(&self, mut e: [u32; 2]) -> Option<u32> {
        e.sort_unstable();
        self.edges.binary_search(&e).ok().map(|i| i as u32)
    }
}

/// The faces of a sorted tetrahedron, face k opposite vertex k.
pub(crate) fn tetra_faces(t: [u32; 4]) -> [[u32; 3]; 4] {
    [
        [t[1], t[2], t[3]],
        [t[0], t[2], t[3]],
        [t[0], t[1], t[3]],
        [t[0], t[1], t[2]],
    ]
}

fn triangle_edges(t: [u32; 3]) -> [[u32; 2]; 3] {
    [[t[1], t[2]], [t[0], t[2]], [t[0], t[1]]]
}

/// Builds the simplicial complex of `tetrahedra` over `vertex_count` vertices: each
/// tetrahedron must have 4 distinct vertices below `vertex_count`; duplicated tetrahedra are
/// an error. Triangles and edges are deduplicated.
pub fn from_tetrahedra(tetrahedra: &[[u32; 4]], vertex_count: usize) -> Result<SimplicialComplex> {
    let mut tets = Vec::with_capacity(tetrahedra.len());
    for (i, t) in tetrahedra.iter().enumerate() {
        let mut s = *t;
        s.sort_unstable();
        if s.windows(2).any(|w| w[0] == w[1]) || s[3] as usize >= vertex_count {
            return Err(Error::invalid(format!(
                "tetrahedron {i} {t:?} has repeated or out-of-range vertices ({vertex_count} vertices)"
            )));
        }
        tets.push(s);
    }
    let mut sorted = tets.clone();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(Error::invalid(format!(
            "tetrahedron {:?} is repeated",
            w[0]
        )));
    }
    let mut triangles: Vec<[u32; 3]> = tets.iter().flat_map(|&t| tetra_faces(t)).collect();
    triangles.sort_unstable();
    triangles.dedup();
    let mut edges: Vec<[u32; 2]> = triangles.iter().flat_map(|&t| triangle_edges(t)).collect();
    edges.sort_unstable();
    edges.dedup();
    let find_edge = |e: [u32; 2]| edges.binary_search(&e).expect("edge of a triangle") as u32;
    let find_triangle =
        |t: [u32; 3]| triangles.binary_search(&t).expect("face of a tetrahedron") as u32;
    let edge_rows = Csr::from_rows(edges.iter().copied());
    let triangle_rows = Csr::from_rows(triangles.iter().map(|&t| triangle_edges(t).map(find_edge)));
    let tet_rows = Csr::from_rows(tets.iter().map(|&t| tetra_faces(t).map(find_triangle)));
    let complex = IncidenceComplex::new(vertex_count, [edge_rows, triangle_rows, tet_rows])?;
    Ok(SimplicialComplex {
        complex,
        edges,
        triangles,
        tetrahedra: tets,
    })
}

/// Builds a cell complex: `faces[f]` is the vertex cycle of polygonal face f (≥ 3 distinct
/// vertices below `vertex_count`), `cells[c]` the faces bounding cell c. Edges are the
/// consecutive vertex pairs of the cycles, deduplicated in order of first appearance; a
/// face's boundary lists its edges in cycle order.
pub fn cell_complex(
    vertex_count: usize,
    faces: &[Vec<u32>],
    cells: &[Vec<u32>],
) -> Result<IncidenceComplex> {
    let mut edge_index: HashMap<[u32; 2], u32> = HashMap::new();
    let mut edges: Vec<[u32; 2]> = Vec::new();
    let mut face_rows = Csr::default();
    for (f, cycle) in faces.iter().enumerate() {
        let mut distinct = cycle.clone();
        distinct.sort_unstable();
        distinct.dedup();
        if cycle.len() < 3 || distinct.len() != cycle.len() {
            return Err(Error::new(
                crate::ErrorKind::Algorithm,
                format!("face {f} is not a polygon of ≥ 3 distinct vertices: {cycle:?}"),
            ));
        }
        let mut row = Vec::with_capacity(cycle.len());
        for k in 0..cycle.len() {
            let (a, b) = (cycle[k], cycle[(k + 1) % cycle.len()]);
            let key = [a.min(b), a.max(b)];
            let next = edges.len() as u32;
            let e = *edge_index.entry(key).or_insert_with(|| {
                edges.push(key);
                next
            });
            row.push(e);
        }
        face_rows.push_row(row.iter().copied());
    }
    let edge_rows = Csr::from_rows(edges.iter().copied());
    let cell_rows = Csr::from_rows(cells.iter());
    IncidenceComplex::new(vertex_count, [edge_rows, face_rows, cell_rows])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tetrahedra_share_one_triangle() {
        let s = from_tetrahedra(&[[0, 1, 2, 3], [4, 3, 2, 1]], 5).unwrap();
        assert_eq!(s.complex.count(3), 2);
        assert_eq!(s.complex.count(2), 7);
        assert_eq!(s.complex.count(1), 9);
        let shared = s.triangle_index([1, 2, 3]).unwrap();
        assert_eq!(s.complex.coboundary(2, shared), &[0, 1]);
        assert_eq!(s.complex.vertices(3, 1), vec![1, 2, 3, 4]);
        let e = s.edge_index([3, 2]).unwrap();
        assert_eq!(s.complex.coboundary(1, e).len(), 3);
        assert_eq!(s.complex.coboundary(0, 4).len(), 3);
    }

    #[test]
    fn bad_tetrahedra_are_rejected() {
        assert!(from_tetrahedra(&[[0, 1, 1, 2]], 3).is_err());
        assert!(from_tetrahedra(&[[0, 1, 2, 7]], 4).is_err());
        assert!(from_tetrahedra(&[[0, 1, 2, 3], [3, 2, 1, 0]], 4).is_err());
    }

    #[test]
    fn cube_cell_complex_has_twelve_edges() {
        // A cube: vertices 0..8 with bit i = coordinate i.
        let faces = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        let c = cell_complex(8, &faces, &[vec![0, 1, 2, 3, 4, 5]]).unwrap();
        assert_eq!(c.count(1), 12);
        assert_eq!(c.count(2), 6);
        assert_eq!(c.vertices(3, 0), (0..8).collect::<Vec<_>>());
        assert_eq!(c.face_vertex_cycle(1), vec![4, 5, 7, 6]);
        for e in 0..12 {
            assert_eq!(c.coboundary(1, e).len(), 2);
        }
        assert!(cell_complex(8, &[vec![0, 1, 1]], &[]).is_err());
    }
}
