//! DRACO: carving of the Delaunay complex, adjacency-complex optimization (energy and
//! simulated annealing), layer aggregation, dualization and interface triangulation.

pub mod attach;
pub mod carve;
pub mod closed;
pub mod dual;
pub mod mask;
pub mod pipeline;
pub mod position;
pub mod sheet;
pub mod triangulate;

/// Vertex index standing for the exterior (a virtual cell) in adjacency tetrahedra.
pub const EXTERIOR_VERTEX: u32 = u32::MAX;

/// A simplicial adjacency complex of the cells: vertex `v` is the cell `labels[v]` at
/// `positions[v]` (its image barycenter, µm, or for a connected cell whose barycenter lies
/// in another label its voxel nearest to it: [`position`]). Tetrahedra hold sorted vertex indices and are
/// inner tetrahedra only: the exterior is added as [`EXTERIOR_VERTEX`] by the steps that
/// need it and removed afterwards.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AdjacencyComplex {
    /// Cell label of each vertex.
    pub labels: Vec<u32>,
    /// Position (µm) of each vertex.
    pub positions: Vec<[f64; 3]>,
    /// Tetrahedra as sorted vertex indices.
    pub tetrahedra: Vec<[u32; 4]>,
}

pub mod layers;
pub mod optimize;
