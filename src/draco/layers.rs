//! Layer reconstruction by simplex aggregation (paper §2.3.2, reference §3.5): for tissues
//! where only the outer layers matter, a valid complex is grown from image adjacencies
//! instead of optimized from the Delaunay complex — the 2D triangle complex of the L1
//! (or L2) cells, or the L1–L2 tetrahedra complex (every tetrahedron spanning both
//! layers).
//!
//! Growth: each candidate simplex (3-clique of the layer's wall graph, or 4-clique of the
//! L1∪L2 graph spanning both layers) gets a weight
//! ω_distance·exp(−longest edge/15 µm) + ω_wall_surface·(smallest normalised wall area),
//! the wall area of (a, b) normalised by mean(V_a, V_b)^(2/3) (−1 for a pair that is a
//! corner neighbour but not a wall). Starting from the best candidate, the free faces
//! (edges with one triangle, triangles with one tetrahedron) are popped by priority =
//! best candidate weight + ω_clique when that candidate is the only one (the reference
//! subtracts ω_clique for ambiguous faces with more than 3 candidates, which contradicts
//! its docstring "process first"; here unambiguous, heavy faces go first). A candidate is
//! added when every face stays in at most 2 simplices and it does not fold over its
//! neighbours (exact orientation tests); new components are seeded the same way.

use crate::analysis::{CellStats, Corner, Wall};
use crate::complex::orient3d;
use crate::draco::AdjacencyComplex;
use crate::geometry::vec::{Vec3, cross, distance, dot, sub};
use crate::{Error, ErrorKind, Result};
use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

/// Weights of the aggregation, with the reference defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerOptions {
    /// Weight of the distance term exp(−length/15 µm). Reference: 1.
    pub omega_distance: f64,
    /// Weight of the normalised wall-area term. Reference: 2.
    pub omega_wall_surface: f64,
    /// Priority bonus of faces with a single candidate. Reference: 10.
    pub omega_clique: f64,
    /// Length scale of the distance term, µm. Reference: 15.
    pub distance_scale: f64,
}

impl Default for LayerOptions {
    fn default() -> Self {
        LayerOptions {
            omega_distance: 1.0,
            omega_wall_surface: 2.0,
            omega_clique: 10.0,
            distance_scale: 15.0,
        }
    }
}

/// A 2D layer complex: triangles over the layer's cells.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LayerTriangles {
    /// Cell label of each vertex.
    pub labels: Vec<u32>,
    /// Position (µm, barycenter) of each vertex.
    pub positions: Vec<[f64; 3]>,
    /// Triangles as sorted vertex indices, sorted.
    pub triangles: Vec<[u32; 3]>,
}

/// The cells of the selected layers with the weighted adjacency graph between them.
struct LayerGraph {
    labels: Vec<u32>,
    positions: Vec<Vec3>,
    layers: Vec<u8>,
    /// Sorted neighbour lists.
    neighbors: Vec<Vec<u32>>,
    /// Normalised wall area of each sorted pair (−1 for a corner-only pair).
    wall_term: BTreeMap<[u32; 2], f64>,
}

impl LayerGraph {
    fn new(
        cells: &[CellStats],
        walls: &[Wall],
        corners: &[Corner],
        keep: impl Fn(u8) -> bool,
        corner_pairs: bool,
    ) -> Self {
        let selected: Vec<&CellStats> = cells.iter().filter(|c| keep(c.layer)).collect();
        let index: BTreeMap<u32, u32> = selected
            .iter()
            .enumerate()
            .map(|(i, c)| (c.label, i as u32))
            .collect();
        let mut wall_term = BTreeMap::new();
        for w in walls {
            let (Some(&a), Some(&b)) = (index.get(&w.labels[0]), index.get(&w.labels[1])) else {
                continue;
            };
            let mean_volume = 0.5 * (selected[a as usize].volume + selected[b as usize].volume);
            let normalised = if mean_volume > 0.0 {
                w.area / mean_volume.powf(2.0 / 3.0)
            } else {
                0.0
            };
            wall_term.insert(sort2(a, b), normalised);
        }
        if corner_pairs {
            for c in corners {
                let ids: Vec<u32> = c
                    .labels
                    .iter()
                    .filter_map(|l| index.get(l).copied())
                    .collect();
                for i in 0..ids.len() {
                    for j in i + 1..ids.len() {
                        wall_term.entry(sort2(ids[i], ids[j])).or_insert(-1.0);
                    }
                }
            }
        }
        let mut neighbors = vec![Vec::new(); selected.len()];
        for &[a, b] in wall_term.keys() {
            neighbors[a as usize].push(b);
            neighbors[b as usize].push(a);
        }
        neighbors.iter_mut().for_each(|n| n.sort_unstable());
        LayerGraph {
            labels: selected.iter().map(|c| c.label).collect(),
            positions: selected.iter().map(|c| c.barycenter).collect(),
            layers: selected.iter().map(|c| c.layer).collect(),
            neighbors,
            wall_term,
        }
    }

    fn adjacent(&self, a: u32, b: u32) -> bool {
        self.wall_term.contains_key(&sort2(a, b))
    }

    fn p(&self, v: u32) -> Vec3 {
        self.positions[v as usize]
    }

    /// Weight of a simplex: distance term on its longest edge + wall term on its weakest pair.
    fn weight(&self, simplex: &[u32], options: &LayerOptions) -> f64 {
        let mut longest: f64 = 0.0;
        let mut weakest = f64::INFINITY;
        for i in 0..simplex.len() {
            for j in i + 1..simplex.len() {
                let (a, b) = (simplex[i], simplex[j]);
                longest = longest.max(distance(self.p(a), self.p(b)));
                weakest = weakest.min(self.wall_term.get(&sort2(a, b)).copied().unwrap_or(-1.0));
            }
        }
        options.omega_distance * (-longest / options.distance_scale).exp()
            + options.omega_wall_surface * weakest
    }

    /// Vertices adjacent to every vertex of `face`, excluding them, sorted.
    fn common_neighbors(&self, face: &[u32]) -> Vec<u32> {
        let mut out: Vec<u32> = self.neighbors[face[0] as usize].clone();
        for &v in &face[1..] {
            let other = &self.neighbors[v as usize];
            out.retain(|x| other.binary_search(x).is_ok());
        }
        out.retain(|x| !face.contains(x));
        out
    }
}

fn sort2(a: u32, b: u32) -> [u32; 2] {
    if a < b { [a, b] } else { [b, a] }
}

/// A float priority with a total order and a deterministic tie-break on the face.
#[derive(Debug, Clone, PartialEq)]
struct Entry<F: Ord> {
    priority: f64,
    face: F,
}
impl<F: Ord> Eq for Entry<F> {}
impl<F: Ord> PartialOrd for Entry<F> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<F: Ord> Ord for Entry<F> {
    fn cmp(&self, other: &Self) -> Ordering {
        self.priority
            .total_cmp(&other.priority)
            .then_with(|| other.face.cmp(&self.face))
    }
}

/// The simplices being grown: `D`-vertex simplices whose `(D−1)`-faces are the free faces.
trait Growth {
    type Face: Ord + Copy;
    type Simplex: Ord + Copy;
    fn faces_of(s: Self::Simplex) -> Vec<Self::Face>;
    fn extend(f: Self::Face, apex: u32) -> Self::Simplex;
    fn face_vertices(f: &Self::Face) -> Vec<u32>;
    /// Whether `s` may be added on `f` without folding over the simplices already there.
    fn fits(&self, s: Self::Simplex, on: &BTreeMap<Self::Face, Vec<Self::Simplex>>) -> bool;
    /// Whether a face of this simplex may be grown across.
    fn growable(&self, f: Self::Face) -> bool;
    fn graph(&self) -> &LayerGraph;
    fn candidate_ok(&self, s: Self::Simplex) -> bool;
}

/// Generic aggregation loop over candidates sorted by weight.
fn grow<G: Growth>(
    g: &G,
    mut candidates: Vec<(f64, G::Simplex)>,
    options: &LayerOptions,
) -> Vec<G::Simplex> {
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let weight: BTreeMap<G::Simplex, f64> = candidates.iter().map(|&(w, s)| (s, w)).collect();
    let mut on: BTreeMap<G::Face, Vec<G::Simplex>> = BTreeMap::new();
    let mut added: BTreeSet<G::Simplex> = BTreeSet::new();
    let mut heap: BinaryHeap<Entry<G::Face>> = BinaryHeap::new();
    let valid =
        |s: G::Simplex, on: &BTreeMap<G::Face, Vec<G::Simplex>>, added: &BTreeSet<G::Simplex>| {
            !added.contains(&s)
                && G::faces_of(s)
                    .iter()
                    .all(|f| on.get(f).is_none_or(|l| l.len() < 2))
                && g.fits(s, on)
        };
    let options_of =
        |f: G::Face, on: &BTreeMap<G::Face, Vec<G::Simplex>>, added: &BTreeSet<G::Simplex>| {
            let verts = G::face_vertices(&f);
            let mut out: Vec<(f64, G::Simplex)> = g
                .graph()
                .common_neighbors(&verts)
                .into_iter()
                .map(|apex| G::extend(f, apex))
                .filter_map(|s| weight.get(&s).map(|&w| (w, s)))
                .filter(|&(_, s)| valid(s, on, added))
                .collect();
            out.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            out
        };
    let priority = |c: &[(f64, G::Simplex)]| {
        c[0].0
            + if c.len() == 1 {
                options.omega_clique
            } else {
                0.0
            }
    };
    let add = |s: G::Simplex,
               on: &mut BTreeMap<G::Face, Vec<G::Simplex>>,
               added: &mut BTreeSet<G::Simplex>,
               heap: &mut BinaryHeap<Entry<G::Face>>| {
        added.insert(s);
        for f in G::faces_of(s) {
            on.entry(f).or_default().push(s);
        }
        for f in G::faces_of(s) {
            if on[&f].len() == 1 && g.growable(f) {
                let c = options_of(f, on, added);
                if !c.is_empty() {
                    heap.push(Entry {
                        priority: priority(&c),
                        face: f,
                    });
                }
            }
        }
    };
    let mut next_seed = 0;
    loop {
        if let Some(Entry { priority: p, face }) = heap.pop() {
            if on.get(&face).is_none_or(|l| l.len() != 1) {
                continue;
            }
            let c = options_of(face, &on, &added);
            if c.is_empty() {
                continue;
            }
            let now = priority(&c);
            if now < p {
                heap.push(Entry {
                    priority: now,
                    face,
                });
                continue;
            }
            add(c[0].1, &mut on, &mut added, &mut heap);
            continue;
        }
        // New component: the best remaining candidate touching no existing simplex face.
        let seed = candidates[next_seed..].iter().position(|&(_, s)| {
            G::faces_of(s).iter().all(|f| !on.contains_key(f))
                && g.candidate_ok(s)
                && valid(s, &on, &added)
        });
        let Some(offset) = seed else { break };
        next_seed += offset + 1;
        let s = candidates[next_seed - 1].1;
        add(s, &mut on, &mut added, &mut heap);
    }
    added.into_iter().collect()
}

/// Triangles over one layer's cells.
struct TriangleGrowth<'a> {
    graph: &'a LayerGraph,
}

impl Growth for TriangleGrowth<'_> {
    type Face = [u32; 2];
    type Simplex = [u32; 3];
    fn faces_of(s: [u32; 3]) -> Vec<[u32; 2]> {
        vec![[s[0], s[1]], [s[0], s[2]], [s[1], s[2]]]
    }
    fn extend(f: [u32; 2], apex: u32) -> [u32; 3] {
        let mut s = [f[0], f[1], apex];
        s.sort_unstable();
        s
    }
    fn face_vertices(f: &[u32; 2]) -> Vec<u32> {
        f.to_vec()
    }
    /// The new triangle lies on the other side of each shared edge than the triangle
    /// already there (sides measured in the plane of the existing triangle).
    fn fits(&self, s: [u32; 3], on: &BTreeMap<[u32; 2], Vec<[u32; 3]>>) -> bool {
        let p = |v: u32| self.graph.p(v);
        for f in Self::faces_of(s) {
            let apex = s.into_iter().find(|v| !f.contains(v)).expect("apex");
            for &t in on.get(&f).into_iter().flatten() {
                let other = t.into_iter().find(|v| !f.contains(v)).expect("apex");
                let axis = sub(p(f[1]), p(f[0]));
                let normal = cross(axis, sub(p(other), p(f[0])));
                let across = cross(normal, axis);
                let side = |v: u32| dot(sub(p(v), p(f[0])), across);
                if side(apex) * side(other) >= 0.0 {
                    return false;
                }
            }
        }
        true
    }
    fn growable(&self, _: [u32; 2]) -> bool {
        true
    }
    fn graph(&self) -> &LayerGraph {
        self.graph
    }
    fn candidate_ok(&self, _: [u32; 3]) -> bool {
        true
    }
}

/// Tetrahedra over L1 ∪ L2 cells spanning both layers.
struct TetraGrowth<'a> {
    graph: &'a LayerGraph,
}

impl TetraGrowth<'_> {
    fn spans_two_layers(&self, vertices: &[u32]) -> bool {
        let first = self.graph.layers[vertices[0] as usize];
        vertices
            .iter()
            .any(|&v| self.graph.layers[v as usize] != first)
    }
}

impl Growth for TetraGrowth<'_> {
    type Face = [u32; 3];
    type Simplex = [u32; 4];
    fn faces_of(s: [u32; 4]) -> Vec<[u32; 3]> {
        vec![
            [s[1], s[2], s[3]],
            [s[0], s[2], s[3]],
            [s[0], s[1], s[3]],
            [s[0], s[1], s[2]],
        ]
    }
    fn extend(f: [u32; 3], apex: u32) -> [u32; 4] {
        let mut s = [f[0], f[1], f[2], apex];
        s.sort_unstable();
        s
    }
    fn face_vertices(f: &[u32; 3]) -> Vec<u32> {
        f.to_vec()
    }
    /// Non-flat, and across each face the tetrahedron already there has its apex on the
    /// other side (exact orientation).
    fn fits(&self, s: [u32; 4], on: &BTreeMap<[u32; 3], Vec<[u32; 4]>>) -> bool {
        let p = |v: u32| self.graph.p(v);
        let side = |f: [u32; 3], v: u32| orient3d(p(f[0]), p(f[1]), p(f[2]), p(v)).signum();
        for f in Self::faces_of(s) {
            let apex = s.into_iter().find(|v| !f.contains(v)).expect("apex");
            let here = side(f, apex);
            if here == 0.0 {
                return false;
            }
            for &t in on.get(&f).into_iter().flatten() {
                let other = t.into_iter().find(|v| !f.contains(v)).expect("apex");
                if side(f, other) == here {
                    return false;
                }
            }
        }
        true
    }
    fn growable(&self, f: [u32; 3]) -> bool {
        self.spans_two_layers(&f)
    }
    fn graph(&self) -> &LayerGraph {
        self.graph
    }
    fn candidate_ok(&self, s: [u32; 4]) -> bool {
        self.spans_two_layers(&s)
    }
}

/// The 2D triangle complex of layer `layer` (1 = L1, 2 = L2) grown from the walls between
/// the layer's cells (reference `layer_triangle_topomesh_construction`).
/// Fails with [`ErrorKind::NoCells`] when the layer has fewer than 3 cells.
pub fn layer_triangle_complex_from(
    cells: &[CellStats],
    walls: &[Wall],
    layer: u8,
    options: &LayerOptions,
) -> Result<LayerTriangles> {
    if layer != 1 && layer != 2 {
        return Err(Error::invalid(format!("layer must be 1 or 2, got {layer}")));
    }
    let graph = LayerGraph::new(cells, walls, &[], |l| l == layer, false);
    if graph.labels.len() < 3 {
        return Err(Error::new(
            ErrorKind::NoCells,
            format!(
                "layer L{layer} has {} cells, at least 3 needed",
                graph.labels.len()
            ),
        ));
    }
    Ok(grow_triangles(graph, options))
}

/// The 2D triangle complex over every cell of `cells` (whatever their layer), grown from
/// the `walls` between them and the pairs of cells in a common image corner of `corners`
/// (wall term −1, as the L1–L2 complex does) as [`layer_triangle_complex_from`] grows a
/// layer's: the complex of a one-cell-thick sheet of cells (`draco::sheet`), where four
/// cells meeting along a line (a corner of 5 labels) have no wall across the diagonal.
/// With fewer than 3 cells or no 3 mutually adjacent cells it has no triangle. Walls of
/// zero area count as adjacencies with a zero wall term (so the weights are geometric only
/// when every area is 0 and `corners` is empty).
pub fn triangle_complex_over(
    cells: &[CellStats],
    walls: &[Wall],
    corners: &[Corner],
    options: &LayerOptions,
) -> LayerTriangles {
    grow_triangles(
        LayerGraph::new(cells, walls, corners, |_| true, true),
        options,
    )
}

/// Grows the triangles of the 3-cliques of `graph`'s adjacencies.
fn grow_triangles(graph: LayerGraph, options: &LayerOptions) -> LayerTriangles {
    let mut candidates = Vec::new();
    for a in 0..graph.labels.len() as u32 {
        for &b in graph.neighbors[a as usize].iter().filter(|&&b| b > a) {
            for c in graph
                .common_neighbors(&[a, b])
                .into_iter()
                .filter(|&c| c > b)
            {
                candidates.push((graph.weight(&[a, b, c], options), [a, b, c]));
            }
        }
    }
    let triangles = grow(&TriangleGrowth { graph: &graph }, candidates, options);
    LayerTriangles {
        labels: graph.labels,
        positions: graph.positions,
        triangles,
    }
}

/// The L1–L2 tetrahedra complex (reference `layered_tetrahedra_topomesh_construction`):
/// tetrahedra over L1 ∪ L2 cells, each spanning both layers, grown from the 4-cliques of
/// the graph of walls plus corner pairs (pairs of L1/L2 cells in a common image corner).
/// Fails with [`ErrorKind::NoCells`] when L1 or L2 is empty.
pub fn layered_tetrahedra_complex_from(
    cells: &[CellStats],
    walls: &[Wall],
    corners: &[Corner],
    options: &LayerOptions,
) -> Result<AdjacencyComplex> {
    let graph = LayerGraph::new(cells, walls, corners, |l| l == 1 || l == 2, true);
    for layer in [1u8, 2] {
        if !graph.layers.contains(&layer) {
            return Err(Error::new(
                ErrorKind::NoCells,
                format!("layer L{layer} is empty"),
            ));
        }
    }
    let growth = TetraGrowth { graph: &graph };
    let mut candidates = Vec::new();
    for a in 0..graph.labels.len() as u32 {
        for &b in graph.neighbors[a as usize].iter().filter(|&&b| b > a) {
            for c in graph
                .common_neighbors(&[a, b])
                .into_iter()
                .filter(|&c| c > b)
            {
                for d in graph
                    .common_neighbors(&[a, b, c])
                    .into_iter()
                    .filter(|&d| d > c)
                {
                    let s = [a, b, c, d];
                    if growth.spans_two_layers(&s) {
                        candidates.push((graph.weight(&s, options), s));
                    }
                }
            }
        }
    }
    let tetrahedra = grow(&growth, candidates, options);
    debug_assert!(tetrahedra.iter().all(|t| graph.adjacent(t[0], t[1])));
    Ok(AdjacencyComplex {
        labels: graph.labels,
        positions: graph.positions,
        tetrahedra,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two stacked hexagonal-ish layers of cells on a jittered triangular lattice: L1 at
    /// z = 10, L2 at z = 0; walls between lattice neighbours in a layer and between each
    /// L1 cell and the L2 cells of its lattice triangle fan.
    fn layered_tissue(n: usize) -> (Vec<CellStats>, Vec<Wall>, Vec<Corner>) {
        let mut rng = crate::rng::Rng::new(4);
        let mut cells = Vec::new();
        let lattice =
            |i: usize, j: usize| [10.0 * (i as f64 + 0.5 * j as f64), 10.0 * 0.866 * j as f64];
        for layer in [1u8, 2] {
            for j in 0..n {
                for i in 0..n {
                    let [x, y] = lattice(i, j);
                    let shift = if layer == 2 { 3.3 } else { 0.0 };
                    cells.push(CellStats {
                        label: cells.len() as u32 + 2,
                        voxel_count: 1000,
                        volume: 1000.0,
                        barycenter: [
                            x + shift + rng.uniform(-1.0, 1.0),
                            y + shift * 0.5 + rng.uniform(-1.0, 1.0),
                            if layer == 1 { 10.0 } else { 0.0 } + rng.uniform(-0.5, 0.5),
                        ],
                        layer,
                        at_margin: false,
                        components: 1,
                    });
                }
            }
        }
        let label = |layer: usize, i: usize, j: usize| (layer * n * n + j * n + i) as u32 + 2;
        let mut walls = Vec::new();
        let mut push = |a: u32, b: u32, area: f64| {
            walls.push(Wall {
                labels: [a.min(b), a.max(b)],
                face_counts: [0; 3],
                area,
            })
        };
        for layer in 0..2 {
            for j in 0..n {
                for i in 0..n {
                    for (di, dj) in [(1i64, 0i64), (0, 1), (-1, 1)] {
                        let (i2, j2) = (i as i64 + di, j as i64 + dj);
                        if (0..n as i64).contains(&i2) && (0..n as i64).contains(&j2) {
                            push(
                                label(layer, i, j),
                                label(layer, i2 as usize, j2 as usize),
                                60.0,
                            );
                        }
                    }
                }
            }
        }
        // Vertical walls: each L1 cell touches the L2 cells whose (shifted) centres are
        // within 9 µm in the plane.
        for a in 0..n * n {
            for b in n * n..2 * n * n {
                let (pa, pb) = (cells[a].barycenter, cells[b].barycenter);
                if (pa[0] - pb[0]).hypot(pa[1] - pb[1]) < 9.0 {
                    push(cells[a].label, cells[b].label, 30.0);
                }
            }
        }
        walls.sort_by_key(|w| w.labels);
        walls.dedup_by_key(|w| w.labels);
        (cells, walls, Vec::new())
    }

    #[test]
    fn l1_triangles_form_a_manifold_surface_over_the_lattice() {
        let n = 6;
        let (cells, walls, _) = layered_tissue(n);
        let result =
            layer_triangle_complex_from(&cells, &walls, 1, &LayerOptions::default()).unwrap();
        assert_eq!(result.labels.len(), n * n);
        // The lattice triangulation of an n×n rhombus has 2(n−1)² triangles.
        assert_eq!(result.triangles.len(), 2 * (n - 1) * (n - 1));
        let mut edge_use: BTreeMap<[u32; 2], usize> = BTreeMap::new();
        for t in &result.triangles {
            for e in [[t[0], t[1]], [t[0], t[2]], [t[1], t[2]]] {
                *edge_use.entry(e).or_default() += 1;
            }
        }
        assert!(edge_use.values().all(|&c| c <= 2));
        let err =
            layer_triangle_complex_from(&cells, &walls, 3, &LayerOptions::default()).unwrap_err();
        assert_eq!(err.kind, ErrorKind::InvalidArgument);
    }

    #[test]
    fn l1_l2_tetrahedra_are_a_valid_two_layer_complex() {
        let (cells, walls, corners) = layered_tissue(6);
        let complex =
            layered_tetrahedra_complex_from(&cells, &walls, &corners, &LayerOptions::default())
                .unwrap();
        eprintln!("{} L1-L2 tetrahedra", complex.tetrahedra.len());
        assert!(
            complex.tetrahedra.len() > 50,
            "{} tetrahedra",
            complex.tetrahedra.len()
        );
        let layer_of = |v: u32| {
            cells
                .iter()
                .find(|c| c.label == complex.labels[v as usize])
                .unwrap()
                .layer
        };
        for t in &complex.tetrahedra {
            let l1 = t.iter().filter(|&&v| layer_of(v) == 1).count();
            assert!((1..=3).contains(&l1), "tetrahedron {t:?} within one layer");
        }
        crate::complex::check_tetrahedra(&complex.tetrahedra, &complex.positions).unwrap();
        let only_l1: Vec<CellStats> = cells.iter().filter(|c| c.layer == 1).cloned().collect();
        let err =
            layered_tetrahedra_complex_from(&only_l1, &walls, &corners, &LayerOptions::default())
                .unwrap_err();
        assert_eq!(err.kind, ErrorKind::NoCells);
    }
}
