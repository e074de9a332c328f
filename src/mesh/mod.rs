//! [`TissueMesh`]: the triangle mesh of the cell walls. Each triangle knows its two cells
//! (or its cell and the exterior); derived topology (edges, junction lines, corners),
//! invariant checks, orientation repair, geometric properties, curvature and user per-cell
//! properties live here too.

pub mod curvature;
pub mod intersections;
pub mod invariants;
pub mod orient;
pub mod properties;
pub mod repair;
#[cfg(test)]
pub(crate) mod test_meshes;
pub mod topology;
pub mod user_properties;

pub use topology::{Csr, JunctionLines, MeshCorner, Topology};
pub use user_properties::{CellProperties, CellProperty};

use crate::{Error, Result};

/// A non-manifold triangle mesh of cell walls.
///
/// Orientation convention: for triangle `t` with `triangle_cells[t] = [a, b]`, the normal
/// given by the right-hand rule on `triangles[t]` points out of cell `a` into `b`. `a` is
/// always a cell; `b` is a cell or [`TissueMesh::exterior`]. Each cell's triangles, with
/// those where it is `b` reversed, form a closed, outward-oriented surface.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TissueMesh {
    /// Vertex positions, µm.
    pub vertices: Vec<[f64; 3]>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// The two cells on either side of each triangle (see the orientation convention).
    pub triangle_cells: Vec<[u32; 2]>,
    /// The label standing for the exterior (the image background label).
    pub exterior: u32,
}

impl TissueMesh {
    /// Builds a mesh from caller arrays (external meshes, the C API), validating them:
    /// `triangles` and `cells` have the same length, every vertex index is in range, no
    /// triangle repeats a vertex, every coordinate is finite and each triangle's two labels
    /// differ. A triangle given as `[exterior, c]` is stored as `[c, exterior]` with its
    /// vertex order reversed, which keeps the meaning of its orientation.
    ///
    /// The orientation itself is not checked here: call [`TissueMesh::orient_cells`] for
    /// meshes whose triangles are not oriented by the convention, and
    /// [`invariants::check`] to verify the closed-surface invariants.
    pub fn from_arrays(
        vertices: Vec<[f64; 3]>,
        mut triangles: Vec<[u32; 3]>,
        mut cells: Vec<[u32; 2]>,
        exterior: u32,
    ) -> Result<TissueMesh> {
        if triangles.len() != cells.len() {
            return Err(Error::invalid(format!(
                "mesh arrays: {} triangles but {} cell pairs",
                triangles.len(),
                cells.len()
            )));
        }
        if vertices.len() > u32::MAX as usize {
            return Err(Error::invalid(format!(
                "mesh arrays: {} vertices exceed the u32 index range",
                vertices.len()
            )));
        }
        if let Some((v, p)) = vertices
            .iter()
            .enumerate()
            .find(|(_, p)| p.iter().any(|c| !c.is_finite()))
        {
            return Err(Error::invalid(format!(
                "mesh arrays: vertex {v} has a non-finite coordinate {p:?}"
            )));
        }
        let n = vertices.len() as u64;
        for (t, (tri, pair)) in triangles.iter_mut().zip(cells.iter_mut()).enumerate() {
            if let Some(k) = (0..3).find(|&k| u64::from(tri[k]) >= n) {
                return Err(Error::invalid(format!(
                    "mesh arrays: triangle {t} corner {k} has vertex index {} but there are {n} vertices",
                    tri[k]
                )));
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(Error::invalid(format!(
                    "mesh arrays: triangle {t} repeats a vertex: {tri:?}"
                )));
            }
            if pair[0] == pair[1] {
                return Err(Error::invalid(format!(
                    "mesh arrays: triangle {t} has the same label {} on both sides",
                    pair[0]
                )));
            }
            if pair[0] == exterior {
                pair.swap(0, 1);
                tri.swap(1, 2);
            }
        }
        Ok(TissueMesh {
            vertices,
            triangles,
            triangle_cells: cells,
            exterior,
        })
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `t` (µm).
    pub fn triangle_points(&self, t: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Triangle `t` with its vertices ordered so that its normal points out of `cell`
    /// (which must be one of its two labels): reversed when `cell` is its second label.
    pub fn triangle_outward_from(&self, t: usize, cell: u32) -> [u32; 3] {
        let tri = self.triangles[t];
        if self.triangle_cells[t][1] == cell {
            [tri[0], tri[2], tri[1]]
        } else {
            tri
        }
    }

    /// The labels of the mesh's cells (those of its triangles, the exterior aside), sorted
    /// ascending, each once; cheaper than [`TissueMesh::topology`] when that is all.
    pub fn cell_labels(&self) -> Vec<u32> {
        let mut labels: Vec<u32> = self
            .triangle_cells
            .iter()
            .flatten()
            .copied()
            .filter(|&c| c != self.exterior)
            .collect();
        labels.sort_unstable();
        labels.dedup();
        labels
    }

    /// Computes the derived topology (edges, junction lines, corners, per-cell lists...).
    pub fn topology(&self) -> Topology {
        Topology::new(self)
    }

    /// Re-orients the triangles of a mesh whose vertex orders do not follow the convention
    /// (see [`orient::orient_cells`]).
    pub fn orient_cells(&mut self) -> Result<()> {
        orient::orient_cells(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ErrorKind;

    type Arrays = (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[u32; 2]>);

    fn tetra_arrays() -> Arrays {
        (
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            vec![[5, 1]; 4],
        )
    }

    #[test]
    fn from_arrays_accepts_a_valid_mesh() {
        let (v, t, c) = tetra_arrays();
        let mesh = TissueMesh::from_arrays(v, t.clone(), c, 1).unwrap();
        assert_eq!(mesh.triangles, t);
        invariants::check(&mesh).unwrap();
    }

    #[test]
    fn from_arrays_rejects_bad_input_with_context() {
        let (v, mut t, c) = tetra_arrays();
        t[2][1] = 9;
        let err = TissueMesh::from_arrays(v.clone(), t, c.clone(), 1).unwrap_err();
        assert_eq!(err.kind, ErrorKind::InvalidArgument);
        assert!(err.message.contains("triangle 2") && err.message.contains('9'));

        let (_, t, _) = tetra_arrays();
        let err = TissueMesh::from_arrays(v.clone(), t.clone(), c[..3].to_vec(), 1).unwrap_err();
        assert_eq!(err.kind, ErrorKind::InvalidArgument);

        let mut bad = v.clone();
        bad[3][2] = f64::NAN;
        let err = TissueMesh::from_arrays(bad, t.clone(), c.clone(), 1).unwrap_err();
        assert!(err.message.contains("vertex 3"));

        let mut same = c.clone();
        same[1] = [5, 5];
        let err = TissueMesh::from_arrays(v, t, same, 1).unwrap_err();
        assert!(err.message.contains("triangle 1"));
    }

    #[test]
    fn from_arrays_puts_the_exterior_second_and_keeps_the_orientation_meaning() {
        let (v, t, mut c) = tetra_arrays();
        let mut t2 = t.clone();
        // Triangle 0 given from the exterior's side: labels and vertex order both swapped.
        c[0] = [1, 5];
        t2[0] = [0, 1, 2];
        let mesh = TissueMesh::from_arrays(v, t2, c, 1).unwrap();
        assert_eq!(mesh.triangle_cells[0], [5, 1]);
        assert_eq!(mesh.triangles[0], [0, 2, 1]);
        invariants::check(&mesh).unwrap();
    }
}
