//! The derived mesh topology the estimators need: sorted cell labels, per-cell triangle
//! lists, per-vertex cell sets and epidermis flags, vertex-triangle incidence, vertex
//! valences and the mesh corners with their label 4-tuples.
//!
//! Kept private to `quality` until the `mesh` module's topology helpers reach main; then
//! this should be replaced by them (dedup note for the integration).

use crate::mesh::TissueMesh;
use crate::{Error, Result};

/// Compressed rows: row `r` is `items[offsets[r]..offsets[r + 1]]`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Csr {
    pub offsets: Vec<u32>,
    pub items: Vec<u32>,
}

impl Csr {
    /// Builds rows from (row, item) pairs, sorting and optionally removing duplicates.
    fn from_pairs(rows: usize, mut pairs: Vec<(u32, u32)>, dedup: bool) -> Csr {
        pairs.sort_unstable();
        if dedup {
            pairs.dedup();
        }
        let mut offsets = vec![0u32; rows + 1];
        for &(r, _) in &pairs {
            offsets[r as usize + 1] += 1;
        }
        for r in 0..rows {
            offsets[r + 1] += offsets[r];
        }
        Csr {
            offsets,
            items: pairs.into_iter().map(|(_, i)| i).collect(),
        }
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[u32] {
        &self.items[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }
}

/// Largest number of labels around one vertex for which corner 4-tuples are enumerated.
const MAX_CORNER_LABELS: usize = 64;

/// Topology derived from a [`TissueMesh`].
#[derive(Debug, Clone)]
pub(crate) struct MeshTopology {
    /// Cell labels (the exterior excluded), ascending.
    pub cells: Vec<u32>,
    /// Per cell index (into `cells`): its triangles.
    pub cell_triangles: Csr,
    /// Per vertex: the cells (labels, ascending, the exterior excluded) of its triangles.
    pub vertex_cells: Csr,
    /// Per vertex: whether it lies on an epidermis triangle (one side is the exterior).
    pub epidermal: Vec<bool>,
    /// Per vertex: its triangles.
    pub vertex_triangles: Csr,
    /// Per vertex: the number of distinct neighbouring vertices.
    pub valence: Vec<u32>,
}

impl MeshTopology {
    /// Checks the mesh and derives its topology.
    pub fn new(mesh: &TissueMesh) -> Result<Self> {
        validate(mesh)?;
        let nv = mesh.vertices.len();
        let ext = mesh.exterior;
        let mut cells: Vec<u32> = mesh
            .triangle_cells
            .iter()
            .flat_map(|c| c.iter().copied())
            .filter(|&c| c != ext)
            .collect();
        cells.sort_unstable();
        cells.dedup();
        let cell_index = |label: u32| cells.binary_search(&label).expect("label collected above");
        let mut cell_pairs = Vec::with_capacity(2 * mesh.triangles.len());
        let mut vertex_pairs = Vec::with_capacity(6 * mesh.triangles.len());
        let mut incidence = Vec::with_capacity(3 * mesh.triangles.len());
        let mut edges = Vec::with_capacity(6 * mesh.triangles.len());
        let mut epidermal = vec![false; nv];
        for (t, (tri, pair)) in mesh.triangles.iter().zip(&mesh.triangle_cells).enumerate() {
            for &c in pair.iter().filter(|&&c| c != ext) {
                cell_pairs.push((cell_index(c) as u32, t as u32));
                vertex_pairs.extend(tri.iter().map(|&v| (v, c)));
            }
            if pair[1] == ext {
                tri.iter().for_each(|&v| epidermal[v as usize] = true);
            }
            for e in 0..3 {
                let (u, v) = (tri[e], tri[(e + 1) % 3]);
                incidence.push((u, t as u32));
                edges.push((u, v));
                edges.push((v, u));
            }
        }
        let neighbours = Csr::from_pairs(nv, edges, true);
        let valence = (0..nv).map(|v| neighbours.row(v).len() as u32).collect();
        Ok(MeshTopology {
            cell_triangles: Csr::from_pairs(cells.len(), cell_pairs, true),
            cells,
            vertex_cells: Csr::from_pairs(nv, vertex_pairs, true),
            epidermal,
            vertex_triangles: Csr::from_pairs(nv, incidence, false),
            valence,
        })
    }

    /// Index of `label` in [`MeshTopology::cells`].
    pub fn cell_index(&self, label: u32) -> Option<usize> {
        self.cells.binary_search(&label).ok()
    }

    /// The labels around vertex `v`: its cells, plus the exterior if it is epidermal,
    /// ascending.
    pub fn vertex_labels(&self, v: usize, exterior: u32) -> Vec<u32> {
        let mut labels = self.vertex_cells.row(v).to_vec();
        if self.epidermal[v] {
            labels.push(exterior);
            labels.sort_unstable();
        }
        labels
    }

    /// The mesh corners: vertices with at least four labels around them (the exterior
    /// counting as a label for epidermal vertices), each with every 4-subset of its
    /// labels (one tuple for a regular corner; several for a clique).
    pub fn corners(&self, exterior: u32) -> Result<Vec<(u32, Vec<[u32; 4]>)>> {
        let mut corners = Vec::new();
        for v in 0..self.epidermal.len() {
            let labels = self.vertex_labels(v, exterior);
            if labels.len() < 4 {
                continue;
            }
            if labels.len() > MAX_CORNER_LABELS {
                return Err(Error::invalid(format!(
                    "vertex {v} touches {} cells; at most {MAX_CORNER_LABELS} are supported",
                    labels.len()
                )));
            }
            corners.push((v as u32, four_subsets(&labels)));
        }
        Ok(corners)
    }
}

/// Every 4-subset of the ascending `labels`, in lexicographic order.
fn four_subsets(labels: &[u32]) -> Vec<[u32; 4]> {
    let n = labels.len();
    let mut out = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    out.push([labels[a], labels[b], labels[c], labels[d]]);
                }
            }
        }
    }
    out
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
