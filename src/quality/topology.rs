//! The derived mesh topology the estimators need: sorted cell labels, per-cell triangle
//! lists, per-vertex cell counts and epidermis flags, vertex-triangle incidence, vertex
//! valences and the mesh corners with their label 4-tuples.
//!
//! A thin view over [`crate::mesh::topology::Topology`] (the `mesh` module owns the
//! topology); this module adds the input checks the estimators need.

use crate::mesh::TissueMesh;
use crate::mesh::topology::Topology;
use crate::{Error, Result};

/// The mesh topology as the estimators read it, over [`Topology`].
#[derive(Debug, Clone)]
pub(crate) struct MeshTopology {
    topo: Topology,
}

impl MeshTopology {
    /// Checks the mesh and derives its topology.
    pub fn new(mesh: &TissueMesh) -> Result<Self> {
        validate(mesh)?;
        Ok(MeshTopology {
            topo: Topology::new(mesh),
        })
    }

    /// Cell labels (the exterior excluded), ascending.
    pub fn cells(&self) -> &[u32] {
        &self.topo.cell_labels
    }

    /// The triangles of cell index `c`.
    pub fn cell_triangles(&self, c: usize) -> &[u32] {
        self.topo.cell_triangles.row(c)
    }

    /// Σ over cells of their triangle counts (inner wall triangles count twice).
    pub fn total_cell_triangles(&self) -> usize {
        self.topo.cell_triangles.values.len()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.topo.epidermal_vertices.len()
    }

    /// Number of cells (the exterior excluded) around vertex `v`.
    pub fn cell_count(&self, v: usize) -> usize {
        self.topo.vertex_cells(v).count()
    }

    /// Whether vertex `v` lies on an epidermis triangle.
    pub fn epidermal(&self, v: usize) -> bool {
        self.topo.epidermal_vertices[v]
    }

    /// The triangles of vertex `v`.
    pub fn vertex_triangles(&self, v: usize) -> &[u32] {
        self.topo.vertex_triangles.row(v)
    }

    /// Number of distinct neighbouring vertices of `v`.
    pub fn valence(&self, v: usize) -> usize {
        self.topo.valence(v)
    }

    /// Index of `label` in [`MeshTopology::cells`].
    pub fn cell_index(&self, label: u32) -> Option<usize> {
        self.topo.cell_index(label)
    }

    /// The mesh corners (reference §5, [`Topology::corners`]) grouped per vertex:
    /// (vertex, its label 4-tuples), by ascending vertex.
    pub fn corners(&self) -> Vec<(u32, Vec<[u32; 4]>)> {
        let mut out: Vec<(u32, Vec<[u32; 4]>)> = Vec::new();
        for c in self.topo.corners() {
            match out.last_mut() {
                Some(last) if last.0 == c.vertex => last.1.push(c.labels),
                _ => out.push((c.vertex, vec![c.labels])),
            }
        }
        out
    }
}

/// Rejects meshes the estimators cannot read: mismatched arrays, out-of-range vertex
/// indices, non-finite positions, triangles whose first cell is the exterior or whose two
/// cells are equal.
pub(crate) fn validate(mesh: &TissueMesh) -> Result<()> {
    if mesh.triangles.len() != mesh.triangle_cells.len() {
        return Err(Error::invalid(format!(
            "mesh has {} triangles but {} triangle cell pairs",
            mesh.triangles.len(),
            mesh.triangle_cells.len()
        )));
    }
    if mesh.triangles.is_empty() {
        return Err(Error::new(
            crate::ErrorKind::NoCells,
            "mesh has no triangle",
        ));
    }
    if mesh.vertices.len() > u32::MAX as usize {
        return Err(Error::invalid("mesh has more than 2^32 vertices"));
    }
    if let Some(v) = mesh
        .vertices
        .iter()
        .position(|p| p.iter().any(|x| !x.is_finite()))
    {
        return Err(Error::invalid(format!(
            "vertex {v} has a non-finite coordinate"
        )));
    }
    let nv = mesh.vertices.len() as u32;
    for (t, (tri, cells)) in mesh.triangles.iter().zip(&mesh.triangle_cells).enumerate() {
        if tri.iter().any(|&v| v >= nv) {
            return Err(Error::invalid(format!(
                "triangle {t} refers to a vertex beyond the {nv} vertices"
            )));
        }
        if cells[0] == mesh.exterior || cells[0] == cells[1] {
            return Err(Error::invalid(format!(
                "triangle {t} has cells {cells:?}: the first must be a cell (not the exterior {}) and differ from the second",
                mesh.exterior
            )));
        }
    }
    Ok(())
}
