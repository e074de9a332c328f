//! The mutable tetrahedrization the optimization works on: the inner adjacency tetrahedra
//! plus the exterior as a virtual vertex (one tetrahedron `(t, ext)` per epidermis
//! triangle `t`), so that every triangle has exactly two tetrahedra. Incidences are kept
//! up to date (vertex → tetrahedra, triangle → tetrahedra, edge → tetrahedron count,
//! neighbour counts) so that a move is local.

use super::hash::{FxMap, edge_key, triangle_key};
use crate::geometry::vec::{Vec3, add, normalize, scale, sub, triangle_cross};
use crate::{Error, ErrorKind, Result};
use rayon::slice::ParallelSliceMut;

/// No tetrahedron in a triangle slot.
const NO_TET: u32 = u32::MAX;

/// Sorted copy of a tetrahedron.
pub(crate) fn sorted4(mut t: [u32; 4]) -> [u32; 4] {
    t.sort_unstable();
    t
}

/// The 4 faces of a sorted tetrahedron, each sorted (face `i` omits vertex `i`).
pub(crate) fn faces(t: [u32; 4]) -> [[u32; 3]; 4] {
    [
        [t[1], t[2], t[3]],
        [t[0], t[2], t[3]],
        [t[0], t[1], t[3]],
        [t[0], t[1], t[2]],
    ]
}

/// The 6 edges of a sorted tetrahedron, each sorted.
pub(crate) fn edges(t: [u32; 4]) -> [[u32; 2]; 6] {
    [
        [t[0], t[1]],
        [t[0], t[2]],
        [t[0], t[3]],
        [t[1], t[2]],
        [t[1], t[3]],
        [t[2], t[3]],
    ]
}

/// A closed tetrahedrization (inner tetrahedra + exterior tetrahedra) with incidences.
#[derive(Debug, Clone)]
pub(crate) struct TetMesh {
    /// Positions of the cells; `positions[ext]` is a placeholder (the tissue centroid):
    /// moves give the exterior a virtual position of their own.
    pub positions: Vec<Vec3>,
    /// Index of the exterior vertex (= number of cells).
    pub ext: u32,
    tets: Vec<[u32; 4]>,
    alive: Vec<bool>,
    free: Vec<u32>,
    vertex_tets: Vec<Vec<u32>>,
    triangle_tets: FxMap<u128, [u32; 2]>,
    edge_tets: FxMap<u64, u32>,
    neighbor_count: Vec<u32>,
    /// Whether each vertex has an edge to the exterior.
    epidermal: Vec<bool>,
    /// The edges that appeared or disappeared since the last [`TetMesh::take_flipped_edges`].
    flipped: Vec<u64>,
}

impl TetMesh {
    /// Builds the closed complex from inner tetrahedra over `positions.len()` cells: each
    /// triangle of exactly one inner tetrahedron gets the exterior tetrahedron.
    /// Fails when a triangle lies in more than two tetrahedra or an index is out of range.
    pub fn with_exterior(positions: &[Vec3], inner: &[[u32; 4]]) -> Result<Self> {
        let n = positions.len();
        let ext = u32::try_from(n)
            .ok()
            .filter(|&e| e < u32::MAX)
            .ok_or_else(|| Error::invalid("too many cells for the adjacency complex"))?;
        let mut all_positions = positions.to_vec();
        all_positions.push(crate::geometry::vec::centroid(positions.iter().copied()));
        let mut mesh = TetMesh {
            positions: all_positions,
            ext,
            tets: Vec::new(),
            alive: Vec::new(),
            free: Vec::new(),
            vertex_tets: vec![Vec::new(); n + 1],
            triangle_tets: FxMap::default(),
            edge_tets: FxMap::default(),
            neighbor_count: vec![0; n + 1],
            epidermal: vec![false; n + 1],
            flipped: Vec::new(),
        };
        for &t in inner {
            let t = sorted4(t);
            if t[3] as usize >= n || t[0] == t[1] || t[1] == t[2] || t[2] == t[3] {
                return Err(Error::invalid(format!(
                    "adjacency tetrahedron {t:?} has a repeated or out-of-range vertex"
                )));
            }
            mesh.add_tet(t)?;
        }
        let mut epidermis: Vec<[u32; 3]> = mesh
            .triangle_tets
            .iter()
            .filter(|(_, s)| s[1] == NO_TET)
            .map(|(&k, _)| super::hash::triangle_from_key(k))
            .collect();
        epidermis.sort_unstable();
        for f in epidermis {
            mesh.add_tet([f[0], f[1], f[2], ext])?;
        }
        Ok(mesh)
    }

    /// Inserts a sorted tetrahedron, returning its id.
    pub fn add_tet(&mut self, t: [u32; 4]) -> Result<u32> {
        debug_assert!(t.windows(2).all(|w| w[0] < w[1]));
        for f in faces(t) {
            let slot = self
                .triangle_tets
                .entry(triangle_key(f))
                .or_insert([NO_TET; 2]);
            if slot[1] != NO_TET {
                return Err(Error::new(
                    ErrorKind::Algorithm,
                    format!("triangle {f:?} would lie in more than two tetrahedra"),
                ));
            }
        }
        let id = match self.free.pop() {
            Some(id) => {
                self.tets[id as usize] = t;
                self.alive[id as usize] = true;
                id
            }
            None => {
                self.tets.push(t);
                self.alive.push(true);
                (self.tets.len() - 1) as u32
            }
        };
        for f in faces(t) {
            let slot = self.triangle_tets.get_mut(&triangle_key(f)).expect("slot");
            if slot[0] == NO_TET {
                slot[0] = id;
            } else {
                slot[1] = id;
            }
        }
        for e in edges(t) {
            let count = self.edge_tets.entry(edge_key(e)).or_insert(0);
            *count += 1;
            if *count == 1 {
                self.flipped.push(edge_key(e));
                if e[1] != self.ext {
                    self.neighbor_count[e[0] as usize] += 1;
                    self.neighbor_count[e[1] as usize] += 1;
                } else {
                    self.epidermal[e[0] as usize] = true;
                }
            }
        }
        for v in t {
            self.vertex_tets[v as usize].push(id);
        }
        Ok(id)
    }

    /// Removes the tetrahedron `id` (which must be alive).
    pub fn remove_tet(&mut self, id: u32) {
        let t = self.tets[id as usize];
        debug_assert!(self.alive[id as usize]);
        self.alive[id as usize] = false;
        self.free.push(id);
        for f in faces(t) {
            let key = triangle_key(f);
            let slot = self
                .triangle_tets
                .get_mut(&key)
                .expect("triangle of a live tet");
            if slot[0] == id {
                slot[0] = slot[1];
            }
            slot[1] = NO_TET;
            if slot[0] == NO_TET {
                self.triangle_tets.remove(&key);
            }
        }
        for e in edges(t) {
            let key = edge_key(e);
            let count = self.edge_tets.get_mut(&key).expect("edge of a live tet");
            *count -= 1;
            if *count == 0 {
                self.edge_tets.remove(&key);
                self.flipped.push(key);
                if e[1] != self.ext {
                    self.neighbor_count[e[0] as usize] -= 1;
                    self.neighbor_count[e[1] as usize] -= 1;
                } else {
                    self.epidermal[e[0] as usize] = false;
                }
            }
        }
        for v in t {
            let list = &mut self.vertex_tets[v as usize];
            let at = list
                .iter()
                .position(|&x| x == id)
                .expect("vertex incidence");
            list.swap_remove(at);
        }
    }

    /// The keys ([`edge_key`]) of the edges that appeared or disappeared (possibly both)
    /// since the last call, which empties the log.
    pub fn take_flipped_edges(&mut self) -> Vec<u64> {
        std::mem::take(&mut self.flipped)
    }

    /// The tetrahedron `id` (sorted vertices).
    pub fn tet(&self, id: u32) -> [u32; 4] {
        self.tets[id as usize]
    }

    /// Whether `id` is a live tetrahedron equal to `t`.
    pub fn is_live(&self, id: u32, t: [u32; 4]) -> bool {
        self.alive.get(id as usize) == Some(&true) && self.tets[id as usize] == t
    }

    /// Number of tetrahedra on edge (a, b) (0 when the edge does not exist).
    pub fn edge_tet_count(&self, a: u32, b: u32) -> u32 {
        self.edge_tet_count_by_key(edge_key(sort2(a, b)))
    }

    /// Number of tetrahedra on the edge of [`edge_key`] `key` (0 when it does not exist).
    pub fn edge_tet_count_by_key(&self, key: u64) -> u32 {
        self.edge_tets.get(&key).copied().unwrap_or(0)
    }

    /// Ids of the tetrahedra on a sorted triangle (none, one or two).
    pub fn tets_on_triangle(&self, f: [u32; 3]) -> impl Iterator<Item = u32> + '_ {
        self.triangle_tets
            .get(&triangle_key(f))
            .into_iter()
            .flat_map(|s| s.iter().copied().filter(|&id| id != NO_TET))
    }

    /// Whether cells `a` and `b` are adjacent in the complex.
    pub fn has_edge(&self, a: u32, b: u32) -> bool {
        self.edge_tet_count(a, b) > 0
    }

    /// Whether the sorted triangle exists.
    pub fn has_triangle(&self, f: [u32; 3]) -> bool {
        self.triangle_tets.contains_key(&triangle_key(f))
    }

    /// The two tetrahedra of a sorted triangle (`None` when it is not in exactly two).
    pub fn triangle_tets(&self, f: [u32; 3]) -> Option<[u32; 2]> {
        self.triangle_tets
            .get(&triangle_key(f))
            .copied()
            .filter(|s| s[1] != NO_TET)
    }

    /// Whether `v` is an epidermal cell (adjacent to the exterior).
    pub fn is_epidermal(&self, v: u32) -> bool {
        v != self.ext && self.epidermal[v as usize]
    }

    /// Number of cell neighbours of `v`, the exterior not counted.
    pub fn neighbor_count(&self, v: u32) -> u32 {
        self.neighbor_count[v as usize]
    }

    /// Ids of the tetrahedra containing edge (a, b), in increasing id order.
    pub fn tets_around_edge(&self, a: u32, b: u32) -> Vec<u32> {
        let (la, lb) = (&self.vertex_tets[a as usize], &self.vertex_tets[b as usize]);
        let (list, other) = if la.len() <= lb.len() {
            (la, b)
        } else {
            (lb, a)
        };
        let mut ids: Vec<u32> = list
            .iter()
            .copied()
            .filter(|&id| self.tets[id as usize].contains(&other))
            .collect();
        ids.sort_unstable();
        ids
    }

    /// All live tetrahedra, sorted.
    pub fn all_tets(&self) -> Vec<[u32; 4]> {
        let mut out: Vec<[u32; 4]> = self
            .tets
            .iter()
            .zip(&self.alive)
            .filter(|(_, a)| **a)
            .map(|(t, _)| *t)
            .collect();
        out.sort_unstable();
        out
    }

    /// Live inner tetrahedra (without the exterior), sorted.
    pub fn inner_tets(&self) -> Vec<[u32; 4]> {
        let ext = self.ext;
        self.all_tets()
            .into_iter()
            .filter(|t| t[3] != ext)
            .collect()
    }

    /// Every edge's [`edge_key`], sorted (the order of the sorted edges).
    pub fn edge_keys(&self) -> Vec<u64> {
        let mut out: Vec<u64> = self.edge_tets.keys().copied().collect();
        out.par_sort_unstable();
        out
    }

    /// Every triangle's [`triangle_key`], sorted (the order of the sorted triangles).
    pub fn triangle_keys(&self) -> Vec<u128> {
        let mut out: Vec<u128> = self.triangle_tets.keys().copied().collect();
        out.par_sort_unstable();
        out
    }

    /// Outward unit normals of the epidermal cells (zero for inner cells): the
    /// area-weighted mean of the epidermis triangle normals, each oriented away from
    /// the inner tetrahedron's fourth vertex.
    pub fn vertex_normals(&self) -> Vec<Vec3> {
        let mut normals = vec![[0.0; 3]; self.positions.len()];
        let ext = self.ext;
        let mut ext_tets = self.vertex_tets[ext as usize].clone();
        ext_tets.sort_unstable();
        for id in ext_tets {
            let t = self.tets[id as usize];
            let f = [t[0], t[1], t[2]];
            let Some(pair) = self.triangle_tets(f) else {
                continue;
            };
            let inner = if pair[0] == id { pair[1] } else { pair[0] };
            let apex = self.tets[inner as usize]
                .into_iter()
                .find(|v| !f.contains(v))
                .expect("apex");
            let p = |v: u32| self.positions[v as usize];
            let mut n = triangle_cross(p(f[0]), p(f[1]), p(f[2]));
            if crate::geometry::vec::dot(n, sub(p(apex), p(f[0]))) > 0.0 {
                n = scale(n, -1.0);
            }
            for v in f {
                normals[v as usize] = add(normals[v as usize], n);
            }
        }
        normals.into_iter().map(normalize).collect()
    }

    /// Checks the incidences against a recomputation from the live tetrahedra and the
    /// closedness of the complex (every triangle in two tetrahedra, every edge in at
    /// least three). Used by tests after every pass.
    pub fn check(&self) -> Result<()> {
        let fail = |m: String| Err(Error::new(ErrorKind::Algorithm, m));
        let tets = self.all_tets();
        if tets.windows(2).any(|w| w[0] == w[1]) {
            return fail("duplicate tetrahedron".into());
        }
        let rebuilt = TetMesh::rebuild_counts(&tets);
        if rebuilt.0.len() != self.triangle_tets.len() || rebuilt.1.len() != self.edge_tets.len() {
            return fail("incidence maps out of date".into());
        }
        for (k, c) in &rebuilt.0 {
            if *c != 2 {
                return fail(format!(
                    "triangle {:?} in {c} tetrahedra",
                    super::hash::triangle_from_key(*k)
                ));
            }
        }
        for (k, c) in &rebuilt.1 {
            if self.edge_tets.get(k) != Some(c) {
                return fail("edge counts out of date".into());
            }
            if *c < 3 {
                return fail(format!(
                    "edge {:?} in {c} tetrahedra",
                    super::hash::edge_from_key(*k)
                ));
            }
        }
        Ok(())
    }

    fn rebuild_counts(tets: &[[u32; 4]]) -> (FxMap<u128, u32>, FxMap<u64, u32>) {
        let mut tri = FxMap::default();
        let mut edge = FxMap::default();
        for &t in tets {
            for f in faces(t) {
                *tri.entry(triangle_key(f)).or_insert(0) += 1;
            }
            for e in edges(t) {
                *edge.entry(edge_key(e)).or_insert(0) += 1;
            }
        }
        (tri, edge)
    }
}

/// (min, max) of two indices.
pub(crate) fn sort2(a: u32, b: u32) -> [u32; 2] {
    if a < b { [a, b] } else { [b, a] }
}
