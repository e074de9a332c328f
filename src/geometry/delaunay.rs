//! 3D Delaunay tetrahedrization of a point set on exact predicates.
//!
//! Algorithm: incremental Bowyer–Watson with an infinite vertex (hull facets are the finite
//! faces of "infinite" tetrahedra, so inside and outside insertions are handled alike),
//! insertion in BRIO order (random rounds of doubling size, each sorted along a 3D Hilbert
//! curve), point location by a visibility walk from the last created tetrahedron, the
//! conflict region grown by a depth-first search with [`insphere`] (finite tetrahedra) and
//! [`orient3d`] (infinite ones: the point is beyond the hull facet, or in its plane and
//! inside its circumcircle). Every decision is an exact predicate sign, no epsilon.
//!
//! Degeneracies (co-spherical / co-circular points): symbolic perturbation of the lifting
//! heights, the same one as CGAL's `Delaunay_triangulation_3` (Devillers & Teillaud): each
//! point is lifted by an infinitesimal that is larger for lexicographically larger points
//! (compare x, then y, then z). The perturbed triangulation is unique, is a valid
//! triangulation of the convex hull using every distinct point, and is a Delaunay
//! triangulation of the unperturbed points (every circumsphere is empty of points in its
//! interior). It does not depend on the input order; on any input it is the
//! triangulation CGAL builds.
//!
//! Duplicates: the first occurrence (lowest index) is kept and triangulated, the later
//! ones are reported in [`Delaunay3::duplicates`] and belong to no tetrahedron.
//! Affinely degenerate input (fewer than 4 distinct points, or all collinear/coplanar):
//! [`Delaunay3::dimension`] < 3 and no tetrahedra; the caller decides what to do.

use super::predicates::{insphere, orient2d, orient3d};
use super::vec::Vec3;
use crate::rng::Rng;
use crate::{Error, ErrorKind, Result};
use std::cmp::Ordering;

/// Marker in [`Delaunay3::neighbors`] for a face on the convex hull.
pub const NO_NEIGHBOR: u32 = u32::MAX;

/// Largest accepted coordinate magnitude: the in-sphere determinant is of degree 5 in the
/// coordinates and must not overflow.
pub const MAX_COORDINATE: f64 = 1e60;

/// The infinite vertex, used only inside the builder.
const INFINITE: u32 = u32::MAX;
/// `verts[t][0]` of a free tetrahedron slot.
const FREE: u32 = u32::MAX - 1;
/// Seed of the insertion-order shuffle (the result does not depend on it, the speed does).
const BRIO_SEED: u64 = 0x0DE1_A0A7;
/// Rounds smaller than this are not split further.
const BRIO_MIN_ROUND: usize = 64;
/// Bits per axis of the Hilbert keys.
const HILBERT_BITS: u32 = 21;

/// Vertices of the face opposite vertex `i` of a positively oriented tetrahedron, ordered so
/// that the face normal (right-hand rule) points away from vertex `i`.
pub const OUTWARD_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// A 3D Delaunay tetrahedrization.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Delaunay3 {
    /// Finite tetrahedra as indices into the input points, each positively oriented
    /// (`orient3d(p[t[0]], p[t[1]], p[t[2]], p[t[3]]) > 0`).
    pub tetrahedra: Vec<[u32; 4]>,
    /// `neighbors[t][i]`: the tetrahedron sharing the face opposite vertex `i` of `t`, or
    /// [`NO_NEIGHBOR`] when that face is on the convex hull.
    pub neighbors: Vec<[u32; 4]>,
    /// Affine dimension of the input: 0 (empty or one distinct point), 1 (collinear),
    /// 2 (coplanar) or 3. Tetrahedra exist only in dimension 3.
    pub dimension: u8,
    /// `(duplicate index, index of the kept point at the same position)`, by duplicate index.
    pub duplicates: Vec<(u32, u32)>,
}

impl Delaunay3 {
    /// The convex hull triangles (faces of a tetrahedron without neighbour), oriented with
    /// their normal (right-hand rule) pointing outwards.
    pub fn hull_triangles(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        for (tet, nbr) in self.tetrahedra.iter().zip(&self.neighbors) {
            for (i, face) in OUTWARD_FACES.iter().enumerate() {
                if nbr[i] == NO_NEIGHBOR {
                    out.push(face.map(|k| tet[k]));
                }
            }
        }
        out
    }

    /// Checks the structure against `points` with exact predicates: indices in range,
    /// positive orientation, symmetric neighbour links across identical faces, and the
    /// local Delaunay property (no neighbour's opposite vertex strictly inside a
    /// circumsphere), which for a triangulation implies the global one.
    /// Returns an [`ErrorKind::Algorithm`] error describing the first violation.
    pub fn validate(&self, points: &[Vec3]) -> Result<()> {
        let fail = |msg: String| Err(Error::new(ErrorKind::Algorithm, msg));
        if self.neighbors.len() != self.tetrahedra.len() {
            return fail("neighbors and tetrahedra differ in length".into());
        }
        let n = points.len();
        for (t, tet) in self.tetrahedra.iter().enumerate() {
            if tet.iter().any(|&v| v as usize >= n) {
                return fail(format!("tetrahedron {t} has a vertex out of range"));
            }
            let p = tet.map(|v| points[v as usize]);
            if orient3d(p[0], p[1], p[2], p[3]) <= 0.0 {
                return fail(format!("tetrahedron {t} is not positively oriented"));
            }
            for i in 0..4 {
                let u = self.neighbors[t][i];
                if u == NO_NEIGHBOR {
                    continue;
                }
                let Some(other) = self.tetrahedra.get(u as usize) else {
                    return fail(format!("tetrahedron {t} has a neighbour out of range"));
                };
                let Some(j) = self.neighbors[u as usize]
                    .iter()
                    .position(|&x| x == t as u32)
                else {
                    return fail(format!("neighbour link {t} -> {u} is not symmetric"));
                };
                let mut face_t: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| tet[k]).collect();
                let mut face_u: Vec<u32> = (0..4).filter(|&k| k != j).map(|k| other[k]).collect();
                face_t.sort_unstable();
                face_u.sort_unstable();
                if face_t != face_u {
                    return fail(format!("tetrahedra {t} and {u} do not share a face"));
                }
                if insphere(p[0], p[1], p[2], p[3], points[other[j] as usize]) > 0.0 {
                    return fail(format!("tetrahedron {t} is not locally Delaunay"));
                }
            }
        }
        Ok(())
    }
}

/// Builds the Delaunay tetrahedrization of `points` (see the module documentation for the
/// tie-break, duplicates and degenerate input).
///
/// Errors: [`ErrorKind::InvalidArgument`] for a NaN or infinite coordinate or one larger than
/// [`MAX_COORDINATE`] in magnitude, [`ErrorKind::TooLarge`] for more than 2³¹ − 2 points,
/// [`ErrorKind::Algorithm`] if an internal invariant fails (a bug, never silently ignored).
pub fn delaunay_3d(points: &[Vec3]) -> Result<Delaunay3> {
    validate_input(points)?;
    let (unique, duplicates) = deduplicate(points);
    let order = brio_order(points, &unique);
    let Some(simplex) = initial_simplex(points, &order) else {
        return Ok(Delaunay3 {
            dimension: affine_dimension(points, &order),
            duplicates,
            ..Delaunay3::default()
        });
    };
    let mut builder = Builder::new(points, simplex)?;
    for &p in &order {
        if !simplex.contains(&p) {
            builder.insert(p)?;
        }
    }
    let (tetrahedra, neighbors) = builder.finish();
    Ok(Delaunay3 {
        tetrahedra,
        neighbors,
        dimension: 3,
        duplicates,
    })
}

fn validate_input(points: &[Vec3]) -> Result<()> {
    if points.len() > (i32::MAX as usize) - 1 {
        return Err(Error::new(
            ErrorKind::TooLarge,
            format!("{} points: at most 2^31 - 2 are supported", points.len()),
        ));
    }
    for (i, p) in points.iter().enumerate() {
        if p.iter().any(|c| !c.is_finite() || c.abs() > MAX_COORDINATE) {
            return Err(Error::invalid(format!(
                "point {i} has a non-finite or too large coordinate: {p:?}"
            )));
        }
    }
    Ok(())
}

/// Lexicographic order on coordinates (x, then y, then z); inputs are finite.
fn lex_cmp(a: &Vec3, b: &Vec3) -> Ordering {
    a[0].total_cmp(&b[0])
        .then(a[1].total_cmp(&b[1]))
        .then(a[2].total_cmp(&b[2]))
}

/// Splits the point indices into the kept ones (ascending) and the duplicates.
fn deduplicate(points: &[Vec3]) -> (Vec<u32>, Vec<(u32, u32)>) {
    let mut sorted: Vec<u32> = (0..points.len() as u32).collect();
    // -0.0 and 0.0 are the same position: normalise before comparing.
    let key = |i: u32| points[i as usize].map(|c| if c == 0.0 { 0.0 } else { c });
    sorted.sort_unstable_by(|&a, &b| lex_cmp(&key(a), &key(b)).then(a.cmp(&b)));
    let mut unique = Vec::with_capacity(points.len());
    let mut duplicates = Vec::new();
    let mut kept = u32::MAX;
    for (k, &i) in sorted.iter().enumerate() {
        if k > 0 && key(i) == key(sorted[k - 1]) {
            duplicates.push((i, kept));
        } else {
            kept = i;
            unique.push(i);
        }
    }
    unique.sort_unstable();
    duplicates.sort_unstable();
    (unique, duplicates)
}

/// Biased randomized insertion order: a seeded shuffle cut into rounds of doubling size
/// (the last round holds half of the points), each round sorted along a Hilbert curve.
fn brio_order(points: &[Vec3], unique: &[u32]) -> Vec<u32> {
    let mut order = unique.to_vec();
    let mut rng = Rng::new(BRIO_SEED);
    for i in (1..order.len()).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        order.swap(i, j);
    }
    let keys = hilbert_keys(points, unique);
    let key_of = |i: u32| keys[unique.binary_search(&i).unwrap_or(0)];
    let mut end = order.len();
    while end > 0 {
        let start = if end > BRIO_MIN_ROUND { end / 2 } else { 0 };
        order[start..end].sort_by_cached_key(|&i| key_of(i));
        end = start;
    }
    order
}

/// Hilbert keys of `points[unique[k]]` on a 2^21 grid over the bounding cube.
fn hilbert_keys(points: &[Vec3], unique: &[u32]) -> Vec<u64> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &i in unique {
        for a in 0..3 {
            lo[a] = lo[a].min(points[i as usize][a]);
            hi[a] = hi[a].max(points[i as usize][a]);
        }
    }
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    let cells = ((1u32 << HILBERT_BITS) - 1) as f64;
    let scale = if extent > 0.0 { cells / extent } else { 0.0 };
    unique
        .iter()
        .map(|&i| {
            let p = points[i as usize];
            let q = [0, 1, 2].map(|a| (((p[a] - lo[a]) * scale) as u32).min(cells as u32));
            hilbert_key(q, HILBERT_BITS)
        })
        .collect()
}

/// Position along the 3D Hilbert curve of grid point `x` (`bits` bits per axis), after
/// Skilling, "Programming the Hilbert curve" (2004).
fn hilbert_key(mut x: [u32; 3], bits: u32) -> u64 {
    let top = 1u32 << (bits - 1);
    let mut q = top;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = top;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    let mut key = 0u64;
    for b in (0..bits).rev() {
        for c in x {
            key = (key << 1) | (((c ^ t) >> b) & 1) as u64;
        }
    }
    key
}

/// Whether a, b, c are collinear (exactly: the three components of (b−a)×(c−a) vanish).
fn collinear(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let yz = |p: Vec3| [p[1], p[2], 0.0];
    let zx = |p: Vec3| [p[2], p[0], 0.0];
    orient2d(a, b, c) == 0.0 && orient2d(yz(a), yz(b), yz(c)) == 0.0 && {
        orient2d(zx(a), zx(b), zx(c)) == 0.0
    }
}

/// Four affinely independent points of `order` (positively oriented), if any.
fn initial_simplex(points: &[Vec3], order: &[u32]) -> Option<[u32; 4]> {
    let p = |i: u32| points[i as usize];
    let (&a, &b) = (order.first()?, order.get(1)?);
    let c = *order.iter().find(|&&c| !collinear(p(a), p(b), p(c)))?;
    let d = *order
        .iter()
        .find(|&&d| orient3d(p(a), p(b), p(c), p(d)) != 0.0)?;
    if orient3d(p(a), p(b), p(c), p(d)) > 0.0 {
        Some([a, b, c, d])
    } else {
        Some([a, c, b, d])
    }
}

/// Affine dimension (0..=2) of a set of distinct points known not to span 3D.
fn affine_dimension(points: &[Vec3], order: &[u32]) -> u8 {
    let p = |i: u32| points[i as usize];
    match order {
        [] | [_] => 0,
        [a, b, rest @ ..] => {
            if rest.iter().any(|&c| !collinear(p(*a), p(*b), p(c))) {
                2
            } else {
                1
            }
        }
    }
}

/// The incremental triangulation with its infinite tetrahedra.
struct Builder<'a> {
    points: &'a [Vec3],
    /// Vertices of every tetrahedron slot (`verts[t][0] == FREE` for a free slot);
    /// infinite tetrahedra hold [`INFINITE`] once. All positively oriented, an infinite one
    /// as if its infinite vertex were a point far beyond its hull facet.
    verts: Vec<[u32; 4]>,
    nbrs: Vec<[u32; 4]>,
    /// Per-slot visit mark: `2·stamp` in conflict, `2·stamp + 1` tested not in conflict.
    mark: Vec<u32>,
    stamp: u32,
    free: Vec<u32>,
    /// A recently created tetrahedron, where the next walk starts.
    last: u32,
    /// State of the cheap generator choosing the first face tried by the walk.
    walk_state: u32,
    stack: Vec<u32>,
    conflicts: Vec<u32>,
    boundary: Vec<(u32, u8)>,
    edges: Vec<(u64, u32, u8)>,
}

impl<'a> Builder<'a> {
    /// The triangulation of one positively oriented tetrahedron and its four infinite ones.
    fn new(points: &'a [Vec3], simplex: [u32; 4]) -> Result<Self> {
        let mut b = Builder {
            points,
            verts: Vec::with_capacity(7 * points.len() + 8),
            nbrs: Vec::with_capacity(7 * points.len() + 8),
            mark: Vec::with_capacity(7 * points.len() + 8),
            stamp: 0,
            free: Vec::new(),
            last: 0,
            walk_state: 0x9E37_79B9,
            stack: Vec::new(),
            conflicts: Vec::new(),
            boundary: Vec::new(),
            edges: Vec::new(),
        };
        b.alloc(simplex);
        for (i, face) in OUTWARD_FACES.iter().enumerate() {
            let [f0, f1, f2] = face.map(|k| simplex[k]);
            let t = b.alloc([f0, f1, f2, INFINITE]);
            b.nbrs[0][i] = t;
            b.nbrs[t as usize][3] = 0;
        }
        b.edges.clear();
        for t in 1..5u32 {
            b.push_edges(t, 3);
        }
        b.link_edges()?;
        Ok(b)
    }

    fn pos(&self, v: u32) -> Vec3 {
        self.points[v as usize]
    }

    fn alloc(&mut self, v: [u32; 4]) -> u32 {
        if let Some(t) = self.free.pop() {
            self.verts[t as usize] = v;
            self.nbrs[t as usize] = [NO_NEIGHBOR; 4];
            t
        } else {
            self.verts.push(v);
            self.nbrs.push([NO_NEIGHBOR; 4]);
            self.mark.push(0);
            (self.verts.len() - 1) as u32
        }
    }

    /// Orientation of tetrahedron `t` with its vertex `i` replaced by point `p`.
    fn orient_with(&self, t: u32, i: usize, p: Vec3) -> f64 {
        let mut q =
            self.verts[t as usize].map(|v| if v == INFINITE { [0.0; 3] } else { self.pos(v) });
        q[i] = p;
        orient3d(q[0], q[1], q[2], q[3])
    }

    fn infinite_index(&self, t: u32) -> Option<usize> {
        self.verts[t as usize].iter().position(|&v| v == INFINITE)
    }

    /// Whether point `p` is in conflict with tetrahedron `t` (inside its perturbed
    /// circumsphere; for an infinite one: beyond its hull facet, or in the facet's plane and
    /// in conflict with the finite tetrahedron behind the facet).
    fn in_conflict(&self, t: u32, p: u32) -> bool {
        let pp = self.pos(p);
        match self.infinite_index(t) {
            Some(k) => {
                let o = self.orient_with(t, k, pp);
                if o != 0.0 {
                    return o > 0.0;
                }
                self.finite_conflict(self.nbrs[t as usize][k], p)
            }
            None => self.finite_conflict(t, p),
        }
    }

    fn finite_conflict(&self, t: u32, p: u32) -> bool {
        let v = self.verts[t as usize];
        let q = v.map(|x| self.pos(x));
        let s = insphere(q[0], q[1], q[2], q[3], self.pos(p));
        if s != 0.0 {
            return s > 0.0;
        }
        self.perturbed_inside(t, p)
    }

    /// The sign of the perturbed in-sphere determinant when the exact one is zero: the
    /// lifting of each point is raised by an infinitesimal, larger for lexicographically
    /// larger points; the first non-zero coefficient decides. For point `x` (vertex `j` of
    /// `t`) the coefficient's sign is that of `t` with vertex `j` replaced by `p`; for
    /// `p` itself it is the orientation of `t` (positive: outside).
    fn perturbed_inside(&self, t: u32, p: u32) -> bool {
        let v = self.verts[t as usize];
        let mut order = [0usize, 1, 2, 3, 4];
        let id = |k: usize| if k == 4 { p } else { v[k] };
        order.sort_unstable_by(|&a, &b| lex_cmp(&self.pos(id(b)), &self.pos(id(a))));
        for &k in &order {
            if k == 4 {
                return false;
            }
            let o = self.orient_with(t, k, self.pos(p));
            if o != 0.0 {
                return o > 0.0;
            }
        }
        false
    }

    fn next_random(&mut self) -> u32 {
        let mut x = self.walk_state;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.walk_state = x;
        x
    }

    /// A tetrahedron in conflict with `p`: visibility walk from `last` to the finite
    /// tetrahedron containing `p`, or to the infinite one whose hull facet `p` is beyond.
    fn locate(&mut self, p: u32) -> u32 {
        let pp = self.pos(p);
        let mut t = self.last;
        if let Some(k) = self.infinite_index(t) {
            if self.orient_with(t, k, pp) > 0.0 {
                return t;
            }
            t = self.nbrs[t as usize][k];
        }
        let mut previous = NO_NEIGHBOR;
        let max_steps = self.verts.len() + 16;
        for _ in 0..max_steps {
            let start = self.next_random() as usize;
            let mut next = None;
            for r in 0..4 {
                let i = (start + r) & 3;
                let n = self.nbrs[t as usize][i];
                if n != previous && self.orient_with(t, i, pp) < 0.0 {
                    next = Some(n);
                    break;
                }
            }
            match next {
                None => return t,
                Some(n) => {
                    previous = t;
                    t = n;
                    if self.infinite_index(t).is_some() {
                        return t;
                    }
                }
            }
        }
        self.locate_by_scan(p)
    }

    /// Fallback location (never expected to run): any live tetrahedron in conflict.
    fn locate_by_scan(&self, p: u32) -> u32 {
        (0..self.verts.len() as u32)
            .find(|&t| self.verts[t as usize][0] != FREE && self.in_conflict(t, p))
            .unwrap_or(self.last)
    }

    /// Inserts point `p` (distinct from every inserted point).
    fn insert(&mut self, p: u32) -> Result<()> {
        let start = self.locate(p);
        if !self.in_conflict(start, p) {
            return Err(Error::new(
                ErrorKind::Algorithm,
                format!("Delaunay: point {p} located in a tetrahedron it does not conflict with"),
            ));
        }
        self.find_cavity(start, p);
        self.edges.clear();
        for k in 0..self.boundary.len() {
            let (t, i) = self.boundary[k];
            let outside = self.nbrs[t as usize][i as usize];
            let mut v = self.verts[t as usize];
            v[i as usize] = p;
            let new = self.alloc(v);
            self.nbrs[new as usize][i as usize] = outside;
            let j = self.nbrs[outside as usize]
                .iter()
                .position(|&x| x == t)
                .ok_or_else(|| {
                    Error::new(ErrorKind::Algorithm, "Delaunay: broken neighbour link")
                })?;
            self.nbrs[outside as usize][j] = new;
            self.push_edges(new, i as usize);
            self.last = new;
        }
        self.link_edges()?;
        for k in 0..self.conflicts.len() {
            let t = self.conflicts[k];
            self.verts[t as usize] = [FREE; 4];
            self.free.push(t);
        }
        Ok(())
    }

    /// Depth-first search of the tetrahedra in conflict with `p` from `start`; fills
    /// `conflicts` and `boundary` (conflict tetrahedron, face towards a non-conflict one).
    fn find_cavity(&mut self, start: u32, p: u32) {
        self.stamp += 1;
        let (in_mark, out_mark) = (2 * self.stamp, 2 * self.stamp + 1);
        self.conflicts.clear();
        self.boundary.clear();
        self.stack.clear();
        self.mark[start as usize] = in_mark;
        self.stack.push(start);
        self.conflicts.push(start);
        while let Some(t) = self.stack.pop() {
            for i in 0..4u8 {
                let n = self.nbrs[t as usize][i as usize];
                let m = self.mark[n as usize];
                if m == in_mark {
                    continue;
                }
                if m != out_mark && self.in_conflict(n, p) {
                    self.mark[n as usize] = in_mark;
                    self.stack.push(n);
                    self.conflicts.push(n);
                } else {
                    self.mark[n as usize] = out_mark;
                    self.boundary.push((t, i));
                }
            }
        }
    }

    /// Records the three faces of new tetrahedron `t` around its vertex `apex` by the edge
    /// they share with the neighbouring new tetrahedron.
    fn push_edges(&mut self, t: u32, apex: usize) {
        let v = self.verts[t as usize];
        for j in 0..4 {
            if j == apex {
                continue;
            }
            let mut others = (0..4).filter(|&k| k != apex && k != j).map(|k| v[k]);
            let (a, b) = (others.next().unwrap_or(0), others.next().unwrap_or(0));
            let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
            self.edges.push((key, t, j as u8));
        }
    }

    /// Pairs the recorded faces by edge and links the two tetrahedra of each pair.
    fn link_edges(&mut self) -> Result<()> {
        self.edges.sort_unstable_by_key(|e| e.0);
        for pair in self.edges.chunks(2) {
            let [(ka, ta, ja), (kb, tb, jb)] = pair else {
                return Err(Error::new(ErrorKind::Algorithm, "Delaunay: open cavity"));
            };
            if ka != kb {
                return Err(Error::new(ErrorKind::Algorithm, "Delaunay: open cavity"));
            }
            self.nbrs[*ta as usize][*ja as usize] = *tb;
            self.nbrs[*tb as usize][*jb as usize] = *ta;
        }
        Ok(())
    }

    /// The finite tetrahedra, renumbered, with hull faces marked [`NO_NEIGHBOR`].
    fn finish(self) -> (Vec<[u32; 4]>, Vec<[u32; 4]>) {
        let mut new_id = vec![NO_NEIGHBOR; self.verts.len()];
        let mut tetrahedra = Vec::new();
        for (t, v) in self.verts.iter().enumerate() {
            if v[0] != FREE && !v.contains(&INFINITE) {
                new_id[t] = tetrahedra.len() as u32;
                tetrahedra.push(*v);
            }
        }
        let neighbors = (0..self.verts.len())
            .filter(|&t| new_id[t] != NO_NEIGHBOR)
            .map(|t| self.nbrs[t].map(|n| new_id[n as usize]))
            .collect();
        (tetrahedra, neighbors)
    }
}

#[cfg(test)]
#[path = "delaunay_tests.rs"]
mod tests;
