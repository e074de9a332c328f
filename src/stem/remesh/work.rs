//! The editable mesh behind the remeshing and flip operations: positions, per-vertex kind
//! (wall / feature line / corner) and feature neighbours, triangles with their labels and
//! wall, and vertex → triangle lists kept up to date by every operation.
//!
//! Feature edges (the skeleton that splits and collapses follow as curves):
//! - junction edges (three or more labels),
//! - non-manifold edges (a number of triangles other than two),
//! - creases: two triangles of one wall whose normals differ by more than the feature
//!   angle (the edges of a box cell, say), so that remeshing keeps sharp wall bends.
//!
//! Vertex kinds, refining [`crate::stem::skeleton`]:
//! - [`Kind::Corner`]: every skeleton corner, every fixed vertex, every vertex with a
//!   number of feature edges other than 0 or 2, a feature line turning by more than the
//!   feature angle, or a fan that is not one disk (wall) / one sector per wall (line);
//! - [`Kind::Line`]: exactly two feature edges of the same kind (two junction edges with
//!   the vertex's three labels, or two crease / non-manifold edges in one wall), each of
//!   the vertex's triangle sectors running from one to the other;
//! - [`Kind::Wall`]: no feature edge, two labels, one closed fan.
//!
//! Triangles are edited in place (a split keeps the triangle's index for one half); dead
//! triangles (collapses) stay in the arrays with `talive = false` until [`Work::to_mesh`].

use crate::geometry::vec::{Vec3, cross, dot, norm, sub, triangle_cross};
use crate::mesh::topology::wall_key;
use crate::mesh::{TissueMesh, Topology};
use crate::stem::skeleton::{Skeleton, VertexKind};

/// "No vertex / no triangle" marker.
pub(crate) const NONE: u32 = u32::MAX;

/// What an operation may do with a vertex (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Inside one wall: moves in its tangent plane, may be collapsed within the wall.
    Wall,
    /// Inside a feature line: moves and collapses along it only.
    Line,
    /// Never moves, never removed.
    Corner,
}

/// The editable mesh (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Work {
    /// The exterior label.
    pub exterior: u32,
    /// Vertex positions.
    pub pos: Vec<Vec3>,
    /// Vertex kinds.
    pub kind: Vec<Kind>,
    /// Whether the caller fixed the vertex.
    pub fixed: Vec<bool>,
    /// The input index of each vertex, [`NONE`] for vertices made by splits.
    pub origin: Vec<u32>,
    /// Whether the vertex is still in the mesh.
    pub valive: Vec<bool>,
    /// The live triangles at each vertex.
    pub vtris: Vec<Vec<u32>>,
    /// The feature neighbours of each vertex (the other ends of its feature edges).
    pub feat: Vec<Vec<u32>>,
    /// Triangles, oriented out of `cells[t][0]`.
    pub tris: Vec<[u32; 3]>,
    /// The two labels of each triangle.
    pub cells: Vec<[u32; 2]>,
    /// The wall (index into `walls`) of each triangle.
    pub wall: Vec<u32>,
    /// Whether the triangle is still in the mesh.
    pub talive: Vec<bool>,
    /// Wall keys (see [`crate::mesh::topology::wall_key`]).
    pub walls: Vec<[u32; 2]>,
    /// Live triangles per wall.
    pub wall_count: Vec<u32>,
}

impl Work {
    /// The editable mesh of `mesh` (which must satisfy [`crate::mesh::invariants::check`]);
    /// `fixed` (empty, or one flag per vertex) marks vertices that become corners; edges
    /// between two triangles of one wall whose normals differ by more than `feature_angle`
    /// (radians) are creases (none when it is ≥ π).
    pub fn new(mesh: &TissueMesh, fixed: &[bool], feature_angle: f64) -> Work {
        let topo = Topology::new(mesh);
        let n = mesh.vertices.len();
        let fixed: Vec<bool> = (0..n)
            .map(|v| fixed.get(v).copied().unwrap_or(false))
            .collect();
        let mut work = Work {
            exterior: mesh.exterior,
            pos: mesh.vertices.clone(),
            kind: vec![Kind::Corner; n],
            fixed,
            origin: (0..n as u32).collect(),
            valive: vec![true; n],
            vtris: topo.vertex_triangles.rows().map(|r| r.to_vec()).collect(),
            feat: vec![Vec::new(); n],
            tris: mesh.triangles.clone(),
            cells: mesh.triangle_cells.clone(),
            wall: topo.triangle_walls.clone(),
            talive: vec![true; mesh.triangles.len()],
            walls: topo.walls.clone(),
            wall_count: topo.wall_triangles.rows().map(|r| r.len() as u32).collect(),
        };
        let cos_feature = feature_angle.cos();
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            if work.is_feature_edge(&topo, e, feature_angle, cos_feature) {
                work.feat[a as usize].push(b);
                work.feat[b as usize].push(a);
            }
        }
        let skeleton = Skeleton::new(mesh, &topo, Some(&work.fixed));
        for v in 0..n {
            work.kind[v] = work.classify(v, skeleton.kind(v), &topo, cos_feature);
        }
        work
    }

    fn is_feature_edge(&self, topo: &Topology, e: usize, angle: f64, cos_angle: f64) -> bool {
        let ts = topo.edge_triangles.row(e);
        if ts.len() != 2 || topo.edge_labels.row(e).len() != 2 {
            return true;
        }
        if angle >= std::f64::consts::PI {
            return false;
        }
        let w = self.walls[self.wall[ts[0] as usize] as usize][0];
        let n0 = self.oriented_cross(ts[0], w);
        let n1 = self.oriented_cross(ts[1], w);
        dot(n0, n1) < cos_angle * norm(n0) * norm(n1)
    }

    fn classify(&self, v: usize, skeleton: VertexKind, topo: &Topology, cos_feature: f64) -> Kind {
        let labels = topo.vertex_labels.row(v).len();
        match (skeleton, self.feat[v].len()) {
            (VertexKind::Corner, _) => Kind::Corner,
            (VertexKind::Wall, 0) if labels == 2 && self.closed_disk(v as u32) => Kind::Wall,
            (VertexKind::Wall | VertexKind::Junction, 2)
                if self.valid_line(v as u32, cos_feature) =>
            {
                Kind::Line
            }
            _ => Kind::Corner,
        }
    }

    /// Whether the triangles at `v` form one closed fan of two-triangle edges.
    fn closed_disk(&self, v: u32) -> bool {
        let ts = &self.vtris[v as usize];
        let Some(&t0) = ts.first() else {
            return false;
        };
        let [x, _] = self.others(t0, v);
        match self.walk(v, t0, x) {
            Walk::Closed(count) => count == ts.len(),
            Walk::Open(..) => false,
        }
    }

    /// Whether the two feature edges of `v` bound every sector of its triangles and the
    /// line does not turn by more than the feature angle there.
    fn valid_line(&self, v: u32, cos_feature: f64) -> bool {
        let [n1, n2] = [self.feat[v as usize][0], self.feat[v as usize][1]];
        let p = self.pos[v as usize];
        let d1 = sub(p, self.pos[n1 as usize]);
        let d2 = sub(self.pos[n2 as usize], p);
        if dot(d1, d2) < cos_feature * norm(d1) * norm(d2) {
            return false;
        }
        let mut visited = 0;
        for t in self.edge_tris(v, n1) {
            match self.walk(v, t, n1) {
                Walk::Open(count, end) if end == n2 => visited += count,
                _ => return false,
            }
        }
        let starts = self.edge_tris(v, n1).count();
        starts == self.edge_tris(v, n2).count() && visited == self.vtris[v as usize].len()
    }

    /// Walks around `v` from triangle `t`, entered across edge (v, `from`), through
    /// non-feature two-triangle edges: `Open(count, w)` when it stops at feature (or
    /// non-manifold) edge (v, w), `Closed(count)` when it comes back to `t`.
    fn walk(&self, v: u32, t: u32, from: u32) -> Walk {
        let (mut cur, mut entry, mut count) = (t, from, 0usize);
        loop {
            count += 1;
            let [x, y] = self.others(cur, v);
            let exit = if x == entry { y } else { x };
            if self.is_feature(v, exit) {
                return Walk::Open(count, exit);
            }
            let mut across = self.edge_tris(v, exit).filter(|&u| u != cur);
            let (Some(next), None) = (across.next(), across.next()) else {
                return Walk::Open(count, exit);
            };
            if next == t || count > self.vtris[v as usize].len() {
                return Walk::Closed(count);
            }
            (cur, entry) = (next, exit);
        }
    }

    /// The two vertices of triangle `t` other than `v`, in the triangle's cyclic order
    /// after `v`.
    pub fn others(&self, t: u32, v: u32) -> [u32; 2] {
        let tri = self.tris[t as usize];
        let k = tri.iter().position(|&x| x == v).unwrap_or(0);
        [tri[(k + 1) % 3], tri[(k + 2) % 3]]
    }

    /// Whether (a, b) is a feature edge.
    pub fn is_feature(&self, a: u32, b: u32) -> bool {
        self.feat[a as usize].contains(&b)
    }

    /// The live triangles containing both `a` and `b`.
    pub fn edge_tris(&self, a: u32, b: u32) -> impl Iterator<Item = u32> + '_ {
        self.vtris[a as usize]
            .iter()
            .copied()
            .filter(move |&t| self.tris[t as usize].contains(&b))
    }

    /// Whether `a` and `b` are joined by an edge.
    pub fn has_edge(&self, a: u32, b: u32) -> bool {
        self.edge_tris(a, b).next().is_some()
    }

    /// The distinct neighbours of `v`, ascending.
    pub fn neighbors(&self, v: u32) -> Vec<u32> {
        let mut out: Vec<u32> = self.vtris[v as usize]
            .iter()
            .flat_map(|&t| self.others(t, v))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Triangle `t`'s corner positions.
    pub fn points(&self, t: u32) -> [Vec3; 3] {
        self.tris[t as usize].map(|v| self.pos[v as usize])
    }

    /// (b − a) × (c − a) of triangle `t` oriented out of label `cell` (one of its two).
    pub fn oriented_cross(&self, t: u32, cell: u32) -> Vec3 {
        let [a, b, c] = self.points(t);
        let n = triangle_cross(a, b, c);
        if self.cells[t as usize][0] == cell {
            n
        } else {
            n.map(|x| -x)
        }
    }

    /// The first label of the wall of triangle `t` (a cell), the side its normals are
    /// compared from.
    pub fn wall_side(&self, t: u32) -> u32 {
        self.walls[self.wall[t as usize] as usize][0]
    }

    /// Appends a vertex; returns its index.
    pub fn push_vertex(&mut self, p: Vec3, kind: Kind, feat: Vec<u32>) -> u32 {
        self.pos.push(p);
        self.kind.push(kind);
        self.fixed.push(false);
        self.origin.push(NONE);
        self.valive.push(true);
        self.vtris.push(Vec::new());
        self.feat.push(feat);
        self.pos.len() as u32 - 1
    }

    /// Appends a triangle with the labels and wall of triangle `like`; returns its index.
    pub fn push_triangle(&mut self, tri: [u32; 3], like: u32) -> u32 {
        let t = self.tris.len() as u32;
        self.tris.push(tri);
        self.cells.push(self.cells[like as usize]);
        let w = self.wall[like as usize];
        self.wall.push(w);
        self.talive.push(true);
        self.wall_count[w as usize] += 1;
        for v in tri {
            self.vtris[v as usize].push(t);
        }
        t
    }

    /// Removes triangle `t` from the mesh.
    pub fn kill_triangle(&mut self, t: u32) {
        self.talive[t as usize] = false;
        self.wall_count[self.wall[t as usize] as usize] -= 1;
        for v in self.tris[t as usize] {
            remove_value(&mut self.vtris[v as usize], t);
        }
    }

    /// Replaces `old` by `new` in the feature list of `v`.
    pub fn replace_feature(&mut self, v: u32, old: u32, new: u32) {
        for x in &mut self.feat[v as usize] {
            if *x == old {
                *x = new;
            }
        }
    }

    /// The unique edges (lo, hi) of the live triangles, ascending: each vertex's higher
    /// neighbours in its star, vertex by vertex (no global sort).
    pub fn edges(&self) -> Vec<[u32; 2]> {
        use rayon::prelude::*;
        const CHUNK: usize = 2048;
        let chunks: Vec<Vec<[u32; 2]>> = (0..self.pos.len().div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut out = Vec::new();
                let mut up: Vec<u32> = Vec::new();
                for v in (c * CHUNK) as u32..((c + 1) * CHUNK).min(self.pos.len()) as u32 {
                    up.clear();
                    for &t in &self.vtris[v as usize] {
                        up.extend(self.tris[t as usize].iter().filter(|&&w| w > v));
                    }
                    up.sort_unstable();
                    up.dedup();
                    out.extend(up.iter().map(|&w| [v, w]));
                }
                out
            })
            .collect();
        chunks.concat()
    }

    /// The mesh of the live vertices and triangles (in index order), with the fixed flag
    /// and input index of each output vertex.
    pub fn to_mesh(&self) -> (TissueMesh, Vec<bool>, Vec<u32>) {
        let mut index = vec![NONE; self.pos.len()];
        let mut vertices = Vec::new();
        let (mut fixed, mut origin) = (Vec::new(), Vec::new());
        for (v, slot) in index.iter_mut().enumerate() {
            if self.valive[v] && !self.vtris[v].is_empty() {
                *slot = vertices.len() as u32;
                vertices.push(self.pos[v]);
                fixed.push(self.fixed[v]);
                origin.push(self.origin[v]);
            }
        }
        let live = (0..self.tris.len()).filter(|&t| self.talive[t]);
        let triangles = live
            .clone()
            .map(|t| self.tris[t].map(|v| index[v as usize]))
            .collect();
        let triangle_cells = live.map(|t| self.cells[t]).collect();
        let mesh = TissueMesh {
            vertices,
            triangles,
            triangle_cells,
            exterior: self.exterior,
        };
        (mesh, fixed, origin)
    }

    /// The wall key of triangle `t`'s labels.
    #[allow(dead_code)]
    pub fn wall_key_of(&self, t: u32) -> [u32; 2] {
        wall_key(self.cells[t as usize], self.exterior)
    }
}

/// Result of [`Work::walk`].
enum Walk {
    Open(usize, u32),
    Closed(usize),
}

/// Removes the first occurrence of `x` from `list` (order of the others kept).
pub(crate) fn remove_value(list: &mut Vec<u32>, x: u32) {
    if let Some(i) = list.iter().position(|&y| y == x) {
        list.remove(i);
    }
}

/// Sine of the smallest angle of triangle `p` (0 when degenerate).
pub(crate) fn min_sine(p: [Vec3; 3]) -> f64 {
    let l = [0, 1, 2].map(|k| norm(sub(p[(k + 1) % 3], p[k])));
    let twice_area = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
    // The smallest angle is opposite the shortest edge: sin = 2A / (product of the others).
    let (mut lo, mut mid, mut hi) = (l[0], l[1], l[2]);
    if lo > mid {
        std::mem::swap(&mut lo, &mut mid);
    }
    if mid > hi {
        std::mem::swap(&mut mid, &mut hi);
    }
    if lo > mid {
        std::mem::swap(&mut lo, &mut mid);
    }
    let d = mid * hi;
    if d > 0.0 { twice_area / d } else { 0.0 }
}

/// Sine eccentricity of triangle `p`: 1 − 2(sin α₀ + sin α₁ + sin α₂)/(3√3), 0 for an
/// equilateral triangle, 1 for a degenerate one (the quality module's estimator).
pub(crate) fn eccentricity(p: [Vec3; 3]) -> f64 {
    let l = [0, 1, 2].map(|k| norm(sub(p[(k + 1) % 3], p[k])));
    if l.contains(&0.0) {
        return 1.0;
    }
    let twice_area = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
    let sines = twice_area * (1.0 / (l[0] * l[1]) + 1.0 / (l[1] * l[2]) + 1.0 / (l[2] * l[0]));
    1.0 - 2.0 * sines / (3.0 * 3f64.sqrt())
}
