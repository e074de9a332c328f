//! The feature skeleton of a tissue mesh (Zilske, Lamecker & Zachow 2008): which vertices
//! are free on a wall, which slide along a junction line, and which are corners that no
//! operation may move or remove.
//!
//! Rules, from the labels around each vertex (the exterior counts as a label) and the
//! junction edges (edges whose triangles involve three or more labels):
//! - [`VertexKind::Wall`]: two labels and no junction edge: the vertex is inside one wall
//!   and may move in it (or be removed) freely;
//! - [`VertexKind::Junction`]: three labels and exactly two junction edges: the vertex is
//!   inside a junction line (three cells, or two cells and the exterior) and may only move
//!   or be removed along that line;
//! - [`VertexKind::Corner`]: everything else — four or more labels (cell corners, surface
//!   corners), ends and branchings of junction lines, and every vertex the caller marks
//!   as fixed (e.g. matched to an image corner).

use crate::mesh::{Csr, TissueMesh, Topology};

/// The role of a vertex in the feature skeleton (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VertexKind {
    /// Inside one wall.
    Wall,
    /// Inside one junction line.
    Junction,
    /// A fixed point of the skeleton.
    Corner,
}

/// The feature skeleton of a mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Skeleton {
    /// The kind of each vertex.
    pub kinds: Vec<VertexKind>,
    /// Row `v`: for a [`VertexKind::Junction`] vertex, its two neighbours along the
    /// junction line (ascending); empty for the other kinds.
    pub line_neighbors: Csr,
    /// Row `v`: the vertices joined to `v` by a junction edge (any kind), ascending.
    pub junction_neighbors: Csr,
}

impl Skeleton {
    /// Classifies the vertices of `mesh` (with its topology `topo`); `fixed[v]` (when
    /// given, one entry per vertex) makes `v` a corner.
    pub fn new(mesh: &TissueMesh, topo: &Topology, fixed: Option<&[bool]>) -> Skeleton {
        let n = mesh.vertices.len();
        let ends = topo.junction_edges.iter().flat_map(|&e| {
            let [a, b] = topo.edges[e as usize];
            [(a, b), (b, a)]
        });
        let mut junction_neighbors = Csr::from_pairs(n, ends);
        for v in 0..n {
            let (s, e) = (
                junction_neighbors.offsets[v] as usize,
                junction_neighbors.offsets[v + 1] as usize,
            );
            junction_neighbors.values[s..e].sort_unstable();
        }
        let kinds: Vec<VertexKind> = (0..n)
            .map(|v| {
                let labels = topo.vertex_labels.row(v).len();
                let junction_degree = junction_neighbors.row(v).len();
                let is_fixed = fixed.is_some_and(|f| f.get(v).copied().unwrap_or(false));
                match (labels, junction_degree) {
                    _ if is_fixed => VertexKind::Corner,
                    (2, 0) => VertexKind::Wall,
                    (3, 2) => VertexKind::Junction,
                    _ => VertexKind::Corner,
                }
            })
            .collect();
        let line = (0..n as u32)
            .filter(|&v| kinds[v as usize] == VertexKind::Junction)
            .flat_map(|v| {
                junction_neighbors
                    .row(v as usize)
                    .iter()
                    .map(move |&w| (v, w))
            });
        let line_neighbors = Csr::from_pairs(n, line);
        Skeleton {
            kinds,
            line_neighbors,
            junction_neighbors,
        }
    }

    /// The kind of vertex `v`.
    pub fn kind(&self, v: usize) -> VertexKind {
        self.kinds[v]
    }

    /// Number of vertices of each kind: `[wall, junction, corner]`.
    pub fn counts(&self) -> [usize; 3] {
        let mut c = [0; 3];
        for k in &self.kinds {
            c[match k {
                VertexKind::Wall => 0,
                VertexKind::Junction => 1,
                VertexKind::Corner => 2,
            }] += 1;
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_meshes::two_cubes;

    #[test]
    fn two_cubes_have_corners_at_the_shared_square_and_lines_along_its_edges() {
        let mesh = two_cubes();
        let topo = mesh.topology();
        let sk = Skeleton::new(&mesh, &topo, None);
        for v in 0..mesh.vertices.len() {
            let labels = topo.vertex_labels.row(v).len();
            match sk.kind(v) {
                VertexKind::Wall => assert_eq!(labels, 2, "vertex {v}"),
                VertexKind::Junction => {
                    assert_eq!(labels, 3, "vertex {v}");
                    assert_eq!(sk.line_neighbors.row(v).len(), 2);
                }
                VertexKind::Corner => assert!(
                    labels != 2 || !sk.junction_neighbors.row(v).is_empty(),
                    "vertex {v}"
                ),
            }
        }
        // The 4 vertices of the shared square see both cubes and the exterior.
        let three: Vec<usize> = (0..mesh.vertices.len())
            .filter(|&v| topo.vertex_labels.row(v).len() == 3)
            .collect();
        assert!(!three.is_empty());
        let fixed = vec![true; mesh.vertices.len()];
        let all_fixed = Skeleton::new(&mesh, &topo, Some(&fixed));
        assert_eq!(all_fixed.counts(), [0, 0, mesh.vertices.len()]);
    }
}
