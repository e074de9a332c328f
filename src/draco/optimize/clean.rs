//! Cleaning of an inner adjacency tetrahedrization (reference `clean_tetrahedrization`):
//! removal of the tetrahedra under a non-manifold surface edge (an edge carrying more
//! than two epidermis triangles) and of the tetrahedra with too few face neighbours.

use super::hash::{FxMap, edge_key, triangle_key};
use super::tetmesh::{edges, faces, sorted4};

/// Cleans inner tetrahedra (sorted vertex indices, exterior not included):
/// 1. while an edge carries more than 2 epidermis triangles (triangles of exactly one
///    tetrahedron), every epidermis triangle on such an edge is deleted with its
///    tetrahedron;
/// 2. with `min_cell_neighbors = Some(k)`, tetrahedra sharing a face with fewer than `k`
///    other tetrahedra are deleted, repeatedly.
///
/// Unlike the reference (one round of each), both rules are repeated until neither
/// applies, since step 2 can expose new non-manifold edges. The result is sorted.
pub fn clean_tetrahedrization(
    tetrahedra: &[[u32; 4]],
    min_cell_neighbors: Option<usize>,
) -> Vec<[u32; 4]> {
    let mut tets: Vec<[u32; 4]> = tetrahedra.iter().map(|&t| sorted4(t)).collect();
    tets.sort_unstable();
    tets.dedup();
    loop {
        let before = tets.len();
        while let Some(kept) = remove_non_manifold_surface(&tets) {
            tets = kept;
        }
        if let Some(k) = min_cell_neighbors {
            tets = remove_poorly_connected(&tets, k);
        }
        if tets.len() == before {
            return tets;
        }
    }
}

fn triangle_counts(tets: &[[u32; 4]]) -> FxMap<u128, u32> {
    let mut counts = FxMap::default();
    for &t in tets {
        for f in faces(t) {
            *counts.entry(triangle_key(f)).or_insert(0) += 1;
        }
    }
    counts
}

/// One round of rule 1; `None` when no edge carries more than 2 epidermis triangles.
fn remove_non_manifold_surface(tets: &[[u32; 4]]) -> Option<Vec<[u32; 4]>> {
    let counts = triangle_counts(tets);
    let mut edge_epidermis: FxMap<u64, u32> = FxMap::default();
    for &t in tets {
        for f in faces(t) {
            if counts[&triangle_key(f)] == 1 {
                for e in [[f[0], f[1]], [f[0], f[2]], [f[1], f[2]]] {
                    *edge_epidermis.entry(edge_key(e)).or_insert(0) += 1;
                }
            }
        }
    }
    let bad = |f: [u32; 3]| {
        counts[&triangle_key(f)] == 1
            && [[f[0], f[1]], [f[0], f[2]], [f[1], f[2]]]
                .iter()
                .any(|&e| edge_epidermis[&edge_key(e)] > 2)
    };
    let kept: Vec<[u32; 4]> = tets
        .iter()
        .copied()
        .filter(|&t| !faces(t).into_iter().any(bad))
        .collect();
    (kept.len() < tets.len()).then_some(kept)
}

/// Rule 2, repeated until every tetrahedron has at least `k` face neighbours.
fn remove_poorly_connected(tets: &[[u32; 4]], k: usize) -> Vec<[u32; 4]> {
    let mut tets = tets.to_vec();
    loop {
        let counts = triangle_counts(&tets);
        let kept: Vec<[u32; 4]> = tets
            .iter()
            .copied()
            .filter(|&t| {
                faces(t)
                    .into_iter()
                    .filter(|&f| counts[&triangle_key(f)] > 1)
                    .count()
                    >= k
            })
            .collect();
        if kept.len() == tets.len() {
            return kept;
        }
        tets = kept;
    }
}

/// Edges of a set of tetrahedra, sorted and unique.
pub fn tetrahedra_edges(tets: &[[u32; 4]]) -> Vec<[u32; 2]> {
    let mut out: Vec<[u32; 2]> = tets.iter().flat_map(|&t| edges(sorted4(t))).collect();
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bow_tie_edge_is_cleaned_and_lonely_tetrahedra_removed() {
        // Two tetrahedra sharing only the edge (0, 1): 4 epidermis triangles on it.
        let tets = [[0, 1, 2, 3], [0, 1, 4, 5]];
        assert!(clean_tetrahedrization(&tets, None).is_empty());
        // A chain of 3 tetrahedra: the ends have 1 face neighbour, the middle 2.
        let chain = [[0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]];
        assert_eq!(clean_tetrahedrization(&chain, None).len(), 3);
        assert!(clean_tetrahedrization(&chain, Some(2)).is_empty());
        // Kept when every tetrahedron has 2 face neighbours? A closed ring of 4 tets around
        // edge (0, 1) — each shares 2 faces.
        let ring = [[0, 1, 2, 3], [0, 1, 3, 4], [0, 1, 4, 5], [0, 1, 2, 5]];
        assert_eq!(clean_tetrahedrization(&ring, Some(2)).len(), 4);
    }
}
