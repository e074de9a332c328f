//! The incidence complex: elements of degree 0..3 with boundaries and co-boundaries and
//! per-element ids, used for the adjacency complex and the cell complex alike, and the
//! invariant checks on simplicial complexes.
//!
//! Topology is kept apart from geometry (as spade does): an [`IncidenceComplex`] stores
//! incidences only; positions and other per-element properties live beside it in arrays
//! indexed by the element index of their degree (e.g. `positions[v]` for degree 0).

mod build;
mod checks;
mod csr;

pub use build::{SimplicialComplex, cell_complex, from_tetrahedra};
pub use checks::{
    TetrahedrizationStats, check_manifold_tetrahedrization, check_no_overlap, check_simplicial,
    check_tetrahedra, orient3d,
};
pub use csr::Csr;

use crate::{Error, Result};

/// An incidence graph of elements of degree 0 (vertices), 1 (edges), 2 (faces) and
/// 3 (volumes: tetrahedra or cells).
///
/// The boundary of an element of degree d ≥ 1 lists elements of degree d − 1 (for a polygonal
/// face, its edges in cycle order); co-boundaries are derived (sorted). Every element carries
/// an id (by default its index; cell labels for the volumes of a cell complex).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IncidenceComplex {
    counts: [usize; 4],
    boundaries: [Csr; 3],
    coboundaries: [Csr; 3],
    ids: [Vec<u32>; 4],
}

impl IncidenceComplex {
    /// Builds a complex from the vertex count and the boundaries of edges, faces and volumes
    /// (`boundaries[d - 1]` for degree d). Checks every index.
    pub fn new(vertex_count: usize, boundaries: [Csr; 3]) -> Result<Self> {
        let mut counts = [vertex_count, 0, 0, 0];
        for d in 1..=3 {
            counts[d] = boundaries[d - 1].len();
            let below = counts[d - 1];
            if let Some(bad) = boundaries[d - 1]
                .items()
                .iter()
                .find(|&&i| i as usize >= below)
            {
                return Err(Error::invalid(format!(
                    "element of degree {d} refers to element {bad} of degree {} (only {below})",
                    d - 1
                )));
            }
        }
        if counts.iter().any(|&c| c > u32::MAX as usize) {
            return Err(Error::invalid("too many elements for u32 indices"));
        }
        let coboundaries = [
            boundaries[0].transpose(counts[0]),
            boundaries[1].transpose(counts[1]),
            boundaries[2].transpose(counts[2]),
        ];
        let ids = counts.map(|c| (0..c as u32).collect());
        Ok(IncidenceComplex {
            counts,
            boundaries,
            coboundaries,
            ids,
        })
    }

    /// Number of elements of `degree` (0..=3; 0 for higher degrees).
    pub fn count(&self, degree: usize) -> usize {
        self.counts.get(degree).copied().unwrap_or(0)
    }

    /// The boundary of element `element` of `degree` (1..=3): elements of degree − 1.
    pub fn boundary(&self, degree: usize, element: u32) -> &[u32] {
        match degree {
            1..=3 => self.boundaries[degree - 1].row(element as usize),
            _ => &[],
        }
    }

    /// The co-boundary of element `element` of `degree` (0..=2): elements of degree + 1,
    /// sorted.
    pub fn coboundary(&self, degree: usize, element: u32) -> &[u32] {
        match degree {
            0..=2 => self.coboundaries[degree].row(element as usize),
            _ => &[],
        }
    }

    /// The id of element `element` of `degree`.
    pub fn id(&self, degree: usize, element: u32) -> u32 {
        self.ids[degree][element as usize]
    }

    /// All ids of `degree`.
    pub fn ids(&self, degree: usize) -> &[u32] {
        &self.ids[degree]
    }

    /// Replaces the ids of `degree` (one per element).
    pub fn set_ids(&mut self, degree: usize, ids: Vec<u32>) -> Result<()> {
        if degree > 3 || ids.len() != self.counts[degree] {
            return Err(Error::invalid(format!(
                "{} ids given for degree {degree}",
                ids.len()
            )));
        }
        self.ids[degree] = ids;
        Ok(())
    }

    /// The vertices (degree 0) of element `element` of `degree`, sorted and unique.
    pub fn vertices(&self, degree: usize, element: u32) -> Vec<u32> {
        let mut current = vec![element];
        for d in (1..=degree.min(3)).rev() {
            let mut next: Vec<u32> = current
                .iter()
                .flat_map(|&e| self.boundary(d, e).iter().copied())
                .collect();
            next.sort_unstable();
            next.dedup();
            current = next;
        }
        current
    }

    /// The vertices of face `face` in the cycle order of its boundary edges.
    pub fn face_vertex_cycle(&self, face: u32) -> Vec<u32> {
        let edges = self.boundary(2, face);
        let mut cycle = Vec::with_capacity(edges.len());
        for (k, &e) in edges.iter().enumerate() {
            let ends = self.boundary(1, e);
            let next = self.boundary(1, edges[(k + 1) % edges.len()]);
            // The vertex of this edge not shared with the next edge starts the step.
            let start = if next.contains(&ends[1]) {
                ends[0]
            } else {
                ends[1]
            };
            cycle.push(start);
        }
        cycle
    }
}
