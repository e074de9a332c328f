//! [`TissueMesh`]: the triangle mesh of the cell walls. Each triangle knows its two cells
//! (or its cell and the exterior); derived topology (edges, junction lines, corners),
//! invariant checks and geometric properties live here too.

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
