//! Derived topology of a [`TissueMesh`] ([`Topology`]): unique edges with their triangles and
//! label sets, junction edges and junction lines, per-vertex label sets, epidermal
//! (exterior-touching) vertices and triangles, mesh corners with their label 4-tuples,
//! per-cell triangle lists, walls (label pair → triangles) and vertex valences.
//!
//! Everything is built by sorting (in parallel, on unique keys) and counting into compressed
//! rows ([`Csr`]): no per-element allocation, `O(T log T)` for `T` triangles, and
//! deterministic at any thread count (rows are in ascending order of the element they list,
//! label sets are sorted ascending).
//!
//! "Labels" below include the exterior label; "cells" exclude it.

use crate::mesh::TissueMesh;
use rayon::slice::ParallelSliceMut;

pub use crate::complex::Csr;

/// A mesh corner: a vertex and one of the label 4-tuples it stands for (reference §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MeshCorner {
    /// The vertex index.
    pub vertex: u32,
    /// The four labels, sorted ascending (may include the exterior label).
    pub labels: [u32; 4],
}

/// Junction lines: maximal chains of junction edges with the same label set, each a simple
/// path between vertices where the chain ends or branches, or a closed cycle.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct JunctionLines {
    /// Row `i`: the edges of line `i` in chain order.
    pub edges: Csr,
    /// Row `i`: the vertices of line `i` in chain order (`edges + 1` of them; a cycle
    /// repeats its first vertex at the end).
    pub vertices: Csr,
}

impl JunctionLines {
    /// Number of lines.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// Whether there is no line.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }
}

/// Index standing for the exterior in [`Topology::triangle_cell_indices`].
pub const EXTERIOR_INDEX: u32 = u32::MAX;

/// The derived topology of a mesh (see the module documentation). Built by
/// [`Topology::new`] from a mesh whose indices are in range (e.g. one that passed
/// [`TissueMesh::from_arrays`] or [`crate::mesh::invariants::check`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Topology {
    /// The exterior label of the mesh.
    pub exterior: u32,
    /// Cell labels (exterior excluded), ascending. Cell index `i` means `cell_labels[i]`.
    pub cell_labels: Vec<u32>,
    /// The two sides of each triangle as cell indices, [`EXTERIOR_INDEX`] for the exterior.
    pub triangle_cell_indices: Vec<[u32; 2]>,
    /// Row `i`: the triangles of cell index `i`, ascending.
    pub cell_triangles: Csr,
    /// Unique edges `[lo, hi]` (`lo < hi`), in ascending lexicographic order.
    pub edges: Vec<[u32; 2]>,
    /// For triangle `t`, `triangle_edges[t][k]` is the edge from corner `k` to `k + 1`.
    pub triangle_edges: Vec<[u32; 3]>,
    /// Row `e`: the triangles incident to edge `e`, ascending.
    pub edge_triangles: Csr,
    /// Row `e`: the distinct labels (exterior included) of the triangles of edge `e`.
    pub edge_labels: Csr,
    /// Junction edges: edges whose triangles involve at least 3 distinct labels, ascending.
    pub junction_edges: Vec<u32>,
    /// Row `v`: the triangles incident to vertex `v`, ascending.
    pub vertex_triangles: Csr,
    /// Row `v`: the distinct labels (exterior included) around vertex `v`, ascending.
    pub vertex_labels: Csr,
    /// Row `v`: the vertices sharing an edge with `v`, ascending (valence = row length).
    pub vertex_neighbors: Csr,
    /// Triangles touching the exterior (epidermis), ascending.
    pub epidermal_triangles: Vec<u32>,
    /// Whether each vertex belongs to an epidermal triangle.
    pub epidermal_vertices: Vec<bool>,
    /// Walls as label pairs: `[c, exterior]` for an outer wall, `[a, b]` with `a < b` between
    /// two cells; in ascending order of the pair.
    pub walls: Vec<[u32; 2]>,
    /// Row `w`: the triangles of wall `w`, ascending.
    pub wall_triangles: Csr,
    /// The wall of each triangle.
    pub triangle_walls: Vec<u32>,
}

/// The wall key of a triangle's label pair (see [`Topology::walls`]).
pub fn wall_key([a, b]: [u32; 2], exterior: u32) -> [u32; 2] {
    if b == exterior || a == exterior {
        [if a == exterior { b } else { a }, exterior]
    } else {
        [a.min(b), a.max(b)]
    }
}

fn pack(pair: [u32; 2]) -> u64 {
    (u64::from(pair[0]) << 32) | u64::from(pair[1])
}

fn unpack(key: u64) -> [u32; 2] {
    [(key >> 32) as u32, key as u32]
}

impl Topology {
    /// Computes the topology of `mesh`.
    pub fn new(mesh: &TissueMesh) -> Topology {
        let mut topo = Topology {
            exterior: mesh.exterior,
            ..Topology::default()
        };
        topo.build_cells(mesh);
        topo.build_edges(mesh);
        topo.build_vertices(mesh);
        topo.build_walls(mesh);
        topo
    }

    fn build_cells(&mut self, mesh: &TissueMesh) {
        let labels = mesh.cell_labels();
        let index = |c: u32| match labels.binary_search(&c) {
            Ok(i) => i as u32,
            Err(_) => EXTERIOR_INDEX,
        };
        self.triangle_cell_indices = mesh
            .triangle_cells
            .iter()
            .map(|&[a, b]| [index(a), index(b)])
            .collect();
        let sides = self
            .triangle_cell_indices
            .iter()
            .enumerate()
            .flat_map(|(t, pair)| pair.iter().map(move |&c| (c, t as u32)))
            .filter(|&(c, _)| c != EXTERIOR_INDEX);
        self.cell_triangles = Csr::from_pairs(labels.len(), sides);
        self.cell_labels = labels;
    }

    fn build_edges(&mut self, mesh: &TissueMesh) {
        let mut corners: Vec<(u64, u32)> = Vec::with_capacity(mesh.triangles.len() * 3);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let (u, v) = (tri[k], tri[(k + 1) % 3]);
                corners.push((pack([u.min(v), u.max(v)]), (t * 3 + k) as u32));
            }
        }
        corners.par_sort_unstable();
        self.triangle_edges = vec![[0; 3]; mesh.triangles.len()];
        let mut edge_triangles = Csr::with_capacity(corners.len() / 2, corners.len());
        let mut edge_labels = Csr::with_capacity(corners.len() / 2, corners.len());
        let mut scratch: Vec<u32> = Vec::new();
        for group in corners.chunk_by(|x, y| x.0 == y.0) {
            let e = self.edges.len() as u32;
            self.edges.push(unpack(group[0].0));
            for &(_, slot) in group {
                self.triangle_edges[slot as usize / 3][slot as usize % 3] = e;
            }
            edge_triangles.push_row(group.iter().map(|&(_, slot)| slot / 3));
            scratch.clear();
            scratch.extend(
                group
                    .iter()
                    .flat_map(|&(_, slot)| mesh.triangle_cells[slot as usize / 3]),
            );
            scratch.sort_unstable();
            scratch.dedup();
            if scratch.len() >= 3 {
                self.junction_edges.push(e);
            }
            edge_labels.push_row(scratch.iter().copied());
        }
        self.edge_triangles = edge_triangles;
        self.edge_labels = edge_labels;
    }

    fn build_vertices(&mut self, mesh: &TissueMesh) {
        let n = mesh.vertices.len();
        let corners = mesh
            .triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| tri.iter().map(move |&v| (v, t as u32)));
        self.vertex_triangles = Csr::from_pairs(n, corners);
        let mut labels = Csr::with_capacity(n, self.vertex_triangles.values.len());
        let mut scratch: Vec<u32> = Vec::new();
        for row in self.vertex_triangles.rows() {
            scratch.clear();
            scratch.extend(row.iter().flat_map(|&t| mesh.triangle_cells[t as usize]));
            scratch.sort_unstable();
            scratch.dedup();
            labels.push_row(scratch.iter().copied());
        }
        self.vertex_labels = labels;
        let ends = self
            .edges
            .iter()
            .flat_map(|&[a, b]| [(a, b), (b, a)].into_iter());
        self.vertex_neighbors = Csr::from_pairs(n, ends);
        self.epidermal_triangles = (0..mesh.triangles.len() as u32)
            .filter(|&t| mesh.triangle_cells[t as usize][1] == mesh.exterior)
            .collect();
        self.epidermal_vertices = vec![false; n];
        for &t in &self.epidermal_triangles {
            for v in mesh.triangles[t as usize] {
                self.epidermal_vertices[v as usize] = true;
            }
        }
    }

    fn build_walls(&mut self, mesh: &TissueMesh) {
        let mut keyed: Vec<(u64, u32)> = mesh
            .triangle_cells
            .iter()
            .enumerate()
            .map(|(t, &pair)| (pack(wall_key(pair, mesh.exterior)), t as u32))
            .collect();
        keyed.par_sort_unstable();
        self.triangle_walls = vec![0; mesh.triangles.len()];
        let mut wall_triangles = Csr::with_capacity(keyed.len(), keyed.len());
        for group in keyed.chunk_by(|x, y| x.0 == y.0) {
            let w = self.walls.len() as u32;
            self.walls.push(unpack(group[0].0));
            for &(_, t) in group {
                self.triangle_walls[t as usize] = w;
            }
            wall_triangles.push_row(group.iter().map(|&(_, t)| t));
        }
        self.wall_triangles = wall_triangles;
    }

    /// Number of distinct vertex neighbours of `v`.
    pub fn valence(&self, v: usize) -> usize {
        self.vertex_neighbors.row(v).len()
    }

    /// The cell labels (exterior excluded) around vertex `v`.
    pub fn vertex_cells(&self, v: usize) -> impl Iterator<Item = u32> + '_ {
        let ext = self.exterior;
        self.vertex_labels
            .row(v)
            .iter()
            .copied()
            .filter(move |&c| c != ext)
    }

    /// The index of cell `label` in [`Topology::cell_labels`], if it is a cell of the mesh.
    pub fn cell_index(&self, label: u32) -> Option<usize> {
        self.cell_labels.binary_search(&label).ok()
    }

    /// The distinct neighbouring cell labels of cell index `i` (exterior excluded), ascending.
    pub fn cell_neighbors(&self, i: usize) -> Vec<u32> {
        let own = self.cell_labels[i];
        let mut out: Vec<u32> = self
            .cell_triangles
            .row(i)
            .iter()
            .map(|&t| {
                let [a, b] = self.triangle_cell_indices[t as usize];
                if a as usize == i { b } else { a }
            })
            .filter(|&c| c != EXTERIOR_INDEX)
            .map(|c| self.cell_labels[c as usize])
            .filter(|&c| c != own)
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Mesh corners and their label 4-tuples exactly as reference §5: with `n` the number of
    /// cells around a vertex (exterior excluded) and "epidermal" meaning it touches the
    /// exterior,
    /// - `n = 4`: the 4 cells; if epidermal, also the exterior with every 3-subset;
    /// - `n = 3` and epidermal: the exterior with the 3 cells;
    /// - `n = 5`: every 4-subset of the cells;
    /// - otherwise no corner.
    ///
    /// Ordered by vertex, then tuple; each tuple sorted ascending.
    pub fn corners(&self) -> Vec<MeshCorner> {
        let mut out = Vec::new();
        let ext = self.exterior;
        for v in 0..self.vertex_labels.len() {
            let mut cells = [0u32; 5];
            let mut n = 0;
            for c in self.vertex_cells(v) {
                if n < 5 {
                    cells[n] = c;
                }
                n += 1;
            }
            let epidermal = self.epidermal_vertices[v];
            let start = out.len();
            let vertex = v as u32;
            let push = |out: &mut Vec<MeshCorner>, mut labels: [u32; 4]| {
                labels.sort_unstable();
                out.push(MeshCorner { vertex, labels });
            };
            match (n, epidermal) {
                (4, _) => {
                    push(&mut out, [cells[0], cells[1], cells[2], cells[3]]);
                    if epidermal {
                        for skip in 0..4 {
                            let mut it = (0..4).filter(|&k| k != skip).map(|k| cells[k]);
                            let t = [0; 3].map(|_| it.next().unwrap_or(0));
                            push(&mut out, [ext, t[0], t[1], t[2]]);
                        }
                    }
                }
                (3, true) => push(&mut out, [ext, cells[0], cells[1], cells[2]]),
                (5, _) => {
                    for skip in 0..5 {
                        let mut it = (0..5).filter(|&k| k != skip).map(|k| cells[k]);
                        let t = [0; 4].map(|_| it.next().unwrap_or(0));
                        push(&mut out, t);
                    }
                }
                _ => {}
            }
            out[start..].sort_unstable();
        }
        out
    }

    /// Junction lines (see [`JunctionLines`]); the label set of line `i` is
    /// `edge_labels.row(lines.edges.row(i)[0])`. Lines are ordered by label set, then by
    /// their first edge.
    pub fn junction_lines(&self) -> JunctionLines {
        let n = self.vertex_labels.len();
        let ends = self.junction_edges.iter().flat_map(|&e| {
            let [a, b] = self.edges[e as usize];
            [(a, e), (b, e)].into_iter()
        });
        let vertex_junctions = Csr::from_pairs(n, ends);
        let mut order = self.junction_edges.clone();
        order.sort_by(|&x, &y| {
            self.edge_labels
                .row(x as usize)
                .cmp(self.edge_labels.row(y as usize))
                .then(x.cmp(&y))
        });
        let same_set =
            |x: u32, y: u32| self.edge_labels.row(x as usize) == self.edge_labels.row(y as usize);
        let degree = |v: u32, e: u32| {
            vertex_junctions
                .row(v as usize)
                .iter()
                .filter(|&&f| same_set(e, f))
                .count()
        };
        let mut visited = vec![false; self.edges.len()];
        let mut lines = JunctionLines {
            edges: Csr::with_capacity(0, order.len()),
            vertices: Csr::with_capacity(0, order.len() * 2),
        };
        for group in order.chunk_by(|&x, &y| same_set(x, y)) {
            // Open chains start at vertices where the chain ends or branches.
            for &e in group {
                for start in self.edges[e as usize] {
                    if !visited[e as usize] && degree(start, e) != 2 {
                        self.walk_chain(start, e, &vertex_junctions, &mut visited, &mut lines);
                    }
                }
            }
            // What is left are closed cycles.
            for &e in group {
                if !visited[e as usize] {
                    let start = self.edges[e as usize][0];
                    self.walk_chain(start, e, &vertex_junctions, &mut visited, &mut lines);
                }
            }
        }
        lines
    }

    /// Walks from `start` along `first` and on through degree-2 vertices of the same label
    /// set, appending one line to `lines`.
    fn walk_chain(
        &self,
        start: u32,
        first: u32,
        vertex_junctions: &Csr,
        visited: &mut [bool],
        lines: &mut JunctionLines,
    ) {
        let labels = self.edge_labels.row(first as usize);
        lines.vertices.values.push(start);
        let (mut v, mut e) = (start, first);
        loop {
            visited[e as usize] = true;
            lines.edges.values.push(e);
            let [a, b] = self.edges[e as usize];
            v = if a == v { b } else { a };
            lines.vertices.values.push(v);
            let mut candidates = vertex_junctions
                .row(v as usize)
                .iter()
                .copied()
                .filter(|&f| self.edge_labels.row(f as usize) == labels);
            let (Some(x), Some(y), None) =
                (candidates.next(), candidates.next(), candidates.next())
            else {
                break;
            };
            let next = if x == e { y } else { x };
            if visited[next as usize] {
                break;
            }
            e = next;
        }
        lines.edges.offsets.push(lines.edges.values.len() as u32);
        lines
            .vertices
            .offsets
            .push(lines.vertices.values.len() as u32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_meshes::two_cubes;

    #[test]
    fn two_cubes_edges_walls_and_junctions() {
        let mesh = two_cubes();
        let topo = Topology::new(&mesh);
        assert_eq!(topo.cell_labels, vec![2, 3]);
        // 12 vertices; walls: outer_2, outer_3, wall_2_3.
        assert_eq!(topo.walls, vec![[2, 1], [2, 3], [3, 1]]);
        assert_eq!(topo.wall_triangles.row(1).len(), 2);
        assert_eq!(topo.wall_triangles.row(0).len(), 10);
        // Euler: each cube surface has 8 vertices, 18 edges, 12 triangles; the shared
        // square's 4 vertices and 5 edges (4 sides + diagonal) are shared.
        assert_eq!(topo.edges.len(), 18 + 18 - 5);
        // Junction edges: the 4 sides of the shared square (labels 1, 2, 3).
        assert_eq!(topo.junction_edges.len(), 4);
        for &e in &topo.junction_edges {
            assert_eq!(topo.edge_labels.row(e as usize), &[1, 2, 3]);
        }
        let lines = topo.junction_lines();
        // One closed cycle of 4 edges.
        assert_eq!(lines.len(), 1);
        assert_eq!(lines.edges.row(0).len(), 4);
        let vs = lines.vertices.row(0);
        assert_eq!(vs.len(), 5);
        assert_eq!(vs[0], vs[4]);
        // Every triangle's edges are consistent with its vertices.
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let [a, b] = topo.edges[topo.triangle_edges[t][k] as usize];
                let (u, v) = (tri[k], tri[(k + 1) % 3]);
                assert_eq!([a, b], [u.min(v), u.max(v)]);
                assert!(
                    topo.edge_triangles
                        .row(topo.triangle_edges[t][k] as usize)
                        .contains(&(t as u32))
                );
            }
        }
        assert_eq!(topo.epidermal_triangles.len(), 20);
        assert!(topo.epidermal_vertices.iter().all(|&e| e));
        assert_eq!(topo.cell_neighbors(0), vec![3]);
        // The corners of the two cubes are epidermal vertices in 1 or 2 cells: none is a
        // mesh corner.
        assert!(topo.corners().is_empty());
    }

    #[test]
    fn valences_and_vertex_labels() {
        let mesh = two_cubes();
        let topo = Topology::new(&mesh);
        for v in 0..mesh.vertices.len() {
            let n = topo.vertex_neighbors.row(v);
            assert!(n.windows(2).all(|w| w[0] < w[1]));
            assert_eq!(topo.valence(v), n.len());
            assert!(topo.vertex_labels.row(v).contains(&1));
        }
        let shared: usize = (0..mesh.vertices.len())
            .filter(|&v| topo.vertex_labels.row(v) == [1, 2, 3])
            .count();
        assert_eq!(shared, 4);
    }

    fn topology_with_vertex_labels(rows: &[(&[u32], bool)]) -> Topology {
        let mut labels = Csr::with_capacity(rows.len(), 0);
        for (row, _) in rows {
            labels.push_row(row.iter().copied());
        }
        Topology {
            exterior: 1,
            vertex_labels: labels,
            epidermal_vertices: rows.iter().map(|r| r.1).collect(),
            ..Topology::default()
        }
    }

    #[test]
    fn corner_tuples_follow_the_reference_rules() {
        let topo = topology_with_vertex_labels(&[
            (&[2, 3, 4, 5], false),
            (&[1, 2, 3, 4], true),
            (&[1, 2, 3, 4, 5], true),
            (&[2, 3, 4, 5, 6], false),
            (&[2, 3, 4], false),
            (&[1, 2, 3], true),
        ]);
        let corners = topo.corners();
        let of = |v: u32| -> Vec<[u32; 4]> {
            corners
                .iter()
                .filter(|c| c.vertex == v)
                .map(|c| c.labels)
                .collect()
        };
        assert_eq!(of(0), vec![[2, 3, 4, 5]]);
        assert_eq!(of(1), vec![[1, 2, 3, 4]]);
        assert_eq!(
            of(2),
            vec![
                [1, 2, 3, 4],
                [1, 2, 3, 5],
                [1, 2, 4, 5],
                [1, 3, 4, 5],
                [2, 3, 4, 5]
            ]
        );
        assert_eq!(
            of(3),
            vec![
                [2, 3, 4, 5],
                [2, 3, 4, 6],
                [2, 3, 5, 6],
                [2, 4, 5, 6],
                [3, 4, 5, 6]
            ]
        );
        assert!(of(4).is_empty());
        assert!(of(5).is_empty());
    }
}
