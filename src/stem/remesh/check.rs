//! The local checks every operation passes before it is applied: the new triangles are
//! not degenerate, do not fold (normal change), and do not intersect any other triangle
//! by the exact test of [`crate::mesh::intersections::triangles_intersect`].
//!
//! Crossings, exactly: the new triangles must not intersect each other, and for every
//! other triangle `x` they intersect, the triangles they replace must have intersected `x`
//! at least as many times. So a mesh without crossings stays without, a crossing pair of
//! the input can only disappear, and an operation may untangle a crossing but never add
//! one. A cheap exact pre-filter (all vertices of one triangle strictly on one side of the
//! other's plane, decided by exact `orient3d`) settles most pairs before the full test.

use crate::geometry::predicates::orient3d;
use crate::geometry::vec::{Vec3, add, cross, dot, norm, normalize, sub, triangle_cross};
use crate::mesh::intersections::triangles_intersect;

use super::grid::{Box3, BoxF, Grid, bounding_box, contains, narrow, overlap_f, union, widen};
use super::work::Work;

/// Why a checked operation was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Refusal {
    /// A new triangle would have (nearly) zero area.
    Degenerate,
    /// A new triangle's normal would turn by more than the allowed angle.
    Fold,
    /// A new triangle would intersect another one.
    Crossing,
    /// A topological rule (link condition, last triangle of a wall, existing edge...).
    Topology,
    /// A shape rule (edge too long, angle too small, surface not planar enough...).
    Shape,
}

/// Index standing for the vertex an operation creates (positions in [`Change::moved`]).
pub(crate) const NEW_VERTEX: u32 = u32::MAX - 1;

/// A local change of the mesh, as the checks see it.
#[derive(Debug, Clone, Default)]
pub(crate) struct Change {
    /// The live triangles removed or rewritten (their old geometry disappears).
    pub replaced: Vec<u32>,
    /// The new triangles (vertex indices, [`NEW_VERTEX`] allowed).
    pub new: Vec<[u32; 3]>,
    /// For each new triangle, the unit normal it must stay close to.
    pub reference: Vec<Vec3>,
    /// Vertices at a new position (every triangle using them is in `replaced`).
    pub moved: Vec<(u32, Vec3)>,
}

impl Change {
    /// The position of vertex `v` after the change.
    pub fn pos(&self, work: &Work, v: u32) -> Vec3 {
        match self.moved.iter().find(|m| m.0 == v) {
            Some(&(_, p)) => p,
            None => work.pos[v as usize],
        }
    }

    /// The corner positions of new triangle `i`.
    pub fn points(&self, work: &Work, i: usize) -> [Vec3; 3] {
        self.new[i].map(|v| self.pos(work, v))
    }

    /// The box of the old and new triangles.
    pub fn bounds(&self, work: &Work) -> Box3 {
        let old = bounding_box(self.replaced.iter().flat_map(|&t| work.points(t)));
        let new = bounding_box((0..self.new.len()).flat_map(|i| self.points(work, i)));
        union(&old, &new)
    }
}

/// Limits of the shape checks.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    /// Cosine of the largest normal change of a new triangle from its reference.
    pub cos_normal: f64,
}

/// Relative zero-area tolerance of new triangles (stricter than the invariant check's).
const AREA_TOLERANCE: f64 = 1e-10;

/// Checks `change` (see the module documentation); `claimed` is the box the operation
/// claimed, which must hold the change (else `Err(None)`: defer it).
pub(crate) fn check(
    work: &Work,
    grid: &Grid,
    change: &Change,
    limits: &Limits,
    claimed: &Box3,
) -> Result<(), Option<Refusal>> {
    if !contains(claimed, &change.bounds(work)) {
        return Err(None);
    }
    let points: Vec<[Vec3; 3]> = (0..change.new.len())
        .map(|i| change.points(work, i))
        .collect();
    for (p, reference) in points.iter().zip(&change.reference) {
        shape(p, reference, limits).map_err(Some)?;
    }
    crossings(work, grid, change, &points).map_err(Some)
}

/// Degeneracy and normal change of one new triangle.
fn shape(p: &[Vec3; 3], reference: &Vec3, limits: &Limits) -> Result<(), Refusal> {
    let n = triangle_cross(p[0], p[1], p[2]);
    let longest = [sub(p[1], p[0]), sub(p[2], p[1]), sub(p[0], p[2])]
        .iter()
        .map(|e| dot(*e, *e))
        .fold(0.0, f64::max);
    let len = norm(n);
    if len <= AREA_TOLERANCE * longest {
        return Err(Refusal::Degenerate);
    }
    if dot(n, *reference) < limits.cos_normal * len {
        return Err(Refusal::Fold);
    }
    Ok(())
}

/// A triangle with its vertex indices, positions and (unnormalised) normal.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tri {
    v: [u32; 3],
    p: [Vec3; 3],
    n: Vec3,
}

impl Tri {
    pub(crate) fn new(v: [u32; 3], p: [Vec3; 3]) -> Tri {
        Tri {
            v,
            p,
            n: triangle_cross(p[0], p[1], p[2]),
        }
    }
}

fn crossings(
    work: &Work,
    grid: &Grid,
    change: &Change,
    points: &[[Vec3; 3]],
) -> Result<(), Refusal> {
    let tris: Vec<Tri> = (0..points.len())
        .map(|i| Tri::new(change.new[i], points[i]))
        .collect();
    let boxes: Vec<BoxF> = points.iter().map(|p| narrow(&bounding_box(*p))).collect();
    for i in 0..tris.len() {
        for j in i + 1..tris.len() {
            if overlap_f(&boxes[i], &boxes[j]) && intersect(&tris[i], &tris[j]) {
                return Err(Refusal::Crossing);
            }
        }
    }
    let all = boxes
        .iter()
        .fold(widen(&boxes[0]), |acc, b| union(&acc, &widen(b)));
    let mut near = Vec::with_capacity(64);
    grid.query(&all, &mut near);
    for e in near {
        let x = e.t;
        if change.replaced.contains(&x) {
            continue;
        }
        let mut hits = (0..tris.len()).filter(|&i| overlap_f(&boxes[i], &e.b));
        let Some(first) = hits.next() else {
            continue;
        };
        let other = Tri::new(work.tris[x as usize], work.points(x));
        let new_hits = std::iter::once(first)
            .chain(hits)
            .filter(|&i| intersect(&tris[i], &other))
            .count();
        if new_hits > 0 {
            let old_hits = change
                .replaced
                .iter()
                .filter(|&&t| {
                    overlap_f(&grid.box_of(t), &e.b)
                        && intersect(&Tri::new(work.tris[t as usize], work.points(t)), &other)
                })
                .count();
            if new_hits > old_hits {
                return Err(Refusal::Crossing);
            }
        }
    }
    Ok(())
}

/// The pairs (t, u), t < u, of intersecting live triangles where t or u is in `changed`
/// (`is_changed` flags the same triangles), sorted: the bulk check after a step that
/// moved many triangles at once. The grid must hold every live triangle's current box.
pub(crate) fn crossing_pairs(
    work: &Work,
    grid: &Grid,
    changed: &[u32],
    is_changed: &[bool],
) -> Vec<[u32; 2]> {
    use rayon::prelude::*;
    let mut pairs: Vec<[u32; 2]> = changed
        .par_iter()
        .flat_map_iter(|&t| {
            let tri = Tri::new(work.tris[t as usize], work.points(t));
            let mut near = Vec::with_capacity(64);
            grid.query(&widen(&grid.box_of(t)), &mut near);
            near.into_iter()
                .filter(move |e| e.t != t && !(is_changed[e.t as usize] && e.t < t))
                .filter(move |e| {
                    intersect(&tri, &Tri::new(work.tris[e.t as usize], work.points(e.t)))
                })
                .map(move |e| [t.min(e.t), t.max(e.t)])
        })
        .collect();
    pairs.par_sort_unstable();
    pairs.dedup();
    pairs
}

/// The pairs (t, u), t < u, of intersecting live triangles where `is_changed[t]` or
/// `is_changed[u]`, sorted: [`crossing_pairs`] for a step that changed most triangles, by
/// one pass over the grid's cells. The grid must hold every live triangle's current box.
pub(crate) fn crossing_pairs_bulk(work: &Work, grid: &Grid, is_changed: &[bool]) -> Vec<[u32; 2]> {
    use rayon::prelude::*;
    // Each triangle's corners and normal once, not once per pair.
    let tris: Vec<Tri> = (0..work.tris.len() as u32)
        .into_par_iter()
        .map(|x| Tri::new(work.tris[x as usize], work.points(x)))
        .collect();
    grid.overlapping_pairs(|t, u| {
        (is_changed[t as usize] || is_changed[u as usize])
            && intersect(&tris[t as usize], &tris[u as usize])
    })
}

/// Whether triangles `t` and `u` of `work` intersect with vertex positions `pos`.
pub(crate) fn pair_intersects(work: &Work, pos: &[Vec3], t: u32, u: u32) -> bool {
    let tri = |x: u32| {
        let v = work.tris[x as usize];
        Tri::new(v, v.map(|i| pos[i as usize]))
    };
    intersect(&tri(t), &tri(u))
}

/// Whether new triangle `p` (positions, reference unit normal) is neither degenerate nor
/// turned by more than the limit.
pub(crate) fn shape_ok(p: &[Vec3; 3], reference: &Vec3, limits: &Limits) -> bool {
    shape(p, reference, limits).is_ok()
}

/// [`triangles_intersect`] behind two filters that prove disjointness: a floating-point
/// separating plane with a safety margin ([`plane_separated`]), then the exact test that
/// the vertices of one triangle it does not share with the other lie strictly on one side
/// of the other's plane. Either way the answer is the exact test's.
pub(crate) fn intersect(t: &Tri, u: &Tri) -> bool {
    if plane_separated(t, u) || separated(t, u) || separated(u, t) {
        return false;
    }
    triangles_intersect(t.v, t.p, u.v, u.p)
}

/// Whether the vertices of `u` not shared with `t` are strictly on one side of `t`'s
/// plane (and there is at least one), by exact orientations.
fn separated(t: &Tri, u: &Tri) -> bool {
    let mut side = 0.0f64;
    for k in 0..3 {
        if t.v.contains(&u.v[k]) {
            continue;
        }
        let s = orient3d(t.p[0], t.p[1], t.p[2], u.p[k]);
        if s == 0.0 || (side != 0.0 && (s > 0.0) != (side > 0.0)) {
            return false;
        }
        side = s;
    }
    side != 0.0
}

/// Relative margin of the floating-point side tests: far above their rounding error
/// (a few ulps of |x − o|·|m|), far below any geometric feature of a mesh.
const SIDE_MARGIN: f64 = 1e-10;

/// A plane through `o` with normal `m` for the side tests.
struct Plane {
    o: Vec3,
    m: Vec3,
    mm: f64,
}

impl Plane {
    fn new(o: Vec3, m: Vec3) -> Plane {
        Plane {
            o,
            m,
            mm: dot(m, m),
        }
    }

    /// The side of `x` (1, −1), or 0 within the margin [`SIDE_MARGIN`] · |x − o| · |m|.
    fn side(&self, x: Vec3) -> i32 {
        let d = sub(x, self.o);
        let v = dot(d, self.m);
        if v * v <= SIDE_MARGIN * SIDE_MARGIN * dot(d, d) * self.mm {
            0
        } else if v > 0.0 {
            1
        } else {
            -1
        }
    }

    /// The value of `x` and |x − o|².
    fn value(&self, x: Vec3) -> (f64, f64) {
        let d = sub(x, self.o);
        (dot(d, self.m), dot(d, d))
    }

    /// Whether every point of `q` is strictly on one side.
    fn one_side(&self, q: &[Vec3]) -> bool {
        let s = self.side(q[0]);
        s != 0 && q[1..].iter().all(|&x| self.side(x) == s)
    }

    /// Whether every point of `p` is strictly on one side and every point of `q` on the
    /// other.
    fn opposite(&self, p: &[Vec3], q: &[Vec3]) -> bool {
        let s = self.side(p[0]);
        s != 0 && p[1..].iter().all(|&x| self.side(x) == s) && q.iter().all(|&x| self.side(x) == -s)
    }

    /// Whether the values of `t` and `u` lie in two ranges apart by more than the
    /// margins.
    fn apart(&self, t: &[Vec3; 3], u: &[Vec3; 3]) -> bool {
        // The largest margin of a triangle's points from its largest |x − o|² (the margin
        // is monotone in it, so this is the largest of the points' margins exactly).
        let range = |x: &[Vec3; 3]| {
            let (mut lo, mut hi, mut far) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
            for &p in x {
                let (v, dd) = self.value(p);
                lo = lo.min(v);
                hi = hi.max(v);
                far = far.max(dd);
            }
            (lo, hi, SIDE_MARGIN * (far * self.mm).sqrt())
        };
        let (tl, th, tm) = range(t);
        let (ul, uh, um) = range(u);
        th + tm + um < ul || uh + tm + um < tl
    }
}

/// A floating-point proof that two triangles do not intersect in the sense of
/// [`triangles_intersect`]: a plane through a point `o` with normal `m` such that the
/// vertices of `t` not shared with `u` are on one side and those of `u` on the other, each
/// by more than [`SIDE_MARGIN`] · |x − o| · |m| (so the computed signs are the exact ones).
/// With no shared vertex the two sides may be any two disjoint ranges; with shared ones the
/// plane passes through a shared vertex, or it is one triangle's plane and the other's
/// unshared vertices are strictly on one side (as [`separated`]). Candidate normals: the
/// two triangle normals (the non-coplanar case) and in-plane directions (the flat walls
/// where orientations are zero or nearly): the triangles' edge normals (no shared vertex),
/// the bisectors of the gaps of a fan (one shared vertex), the perpendicular of the common
/// edge (two).
fn plane_separated(t: &Tri, u: &Tri) -> bool {
    let mut shared = [(0usize, 0usize); 3];
    let mut count = 0;
    for i in 0..3 {
        if let Some(j) = (0..3).find(|&j| u.v[j] == t.v[i]) {
            shared[count] = (i, j);
            count += 1;
        }
    }
    let (tp, up) = (&t.p, &u.p);
    match count {
        0 => {
            if Plane::new(tp[0], t.n).apart(tp, up) || Plane::new(up[0], u.n).apart(tp, up) {
                return true;
            }
            (0..3).any(|k| {
                Plane::new(tp[k], cross(sub(tp[NEXT[k]], tp[k]), t.n)).apart(tp, up)
                    || Plane::new(up[k], cross(sub(up[NEXT[k]], up[k]), u.n)).apart(tp, up)
            })
        }
        1 => {
            let (i, j) = shared[0];
            let o = tp[i];
            let tt = [tp[NEXT[i]], tp[PREV[i]]];
            let uu = [up[NEXT[j]], up[PREV[j]]];
            if Plane::new(o, t.n).one_side(&uu) || Plane::new(o, u.n).one_side(&tt) {
                return true;
            }
            // The gap bisectors, the directions normalised as they are needed.
            let flat = flat_normal(t, u);
            let dir = |x: Vec3| normalize(sub(x, o));
            let bisector =
                |a: Vec3, b: Vec3| Plane::new(o, cross(add(a, b), flat)).opposite(&tt, &uu);
            let (ta, ua) = (dir(tt[0]), dir(uu[0]));
            if bisector(ta, ua) {
                return true;
            }
            let ub = dir(uu[1]);
            if bisector(ta, ub) {
                return true;
            }
            let tb = dir(tt[1]);
            bisector(tb, ua) || bisector(tb, ub)
        }
        2 => {
            let k = (0..3).find(|&k| !u.v.contains(&t.v[k])).unwrap_or(0);
            let l = (0..3).find(|&l| !t.v.contains(&u.v[l])).unwrap_or(0);
            let (a, b) = (tp[NEXT[k]], tp[PREV[k]]);
            if Plane::new(a, t.n).one_side(&[up[l]]) || Plane::new(a, u.n).one_side(&[tp[k]]) {
                return true;
            }
            Plane::new(a, cross(sub(b, a), flat_normal(t, u))).opposite(&[tp[k]], &[up[l]])
        }
        _ => false,
    }
}

/// The next and previous corner of a triangle corner.
const NEXT: [usize; 3] = [1, 2, 0];
const PREV: [usize; 3] = [2, 0, 1];

/// The sum of the two normals, oriented alike: the normal of the common plane of two
/// (nearly) coplanar triangles, whose in-plane directions the fallback planes use.
fn flat_normal(t: &Tri, u: &Tri) -> Vec3 {
    if dot(t.n, u.n) >= 0.0 {
        add(t.n, u.n)
    } else {
        sub(t.n, u.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::intersections::triangles_intersect;
    use crate::rng::Rng;

    #[test]
    fn the_filter_never_changes_the_exact_answer() {
        let mut rng = Rng::new(7);
        let mut hits = 0;
        for i in 0..20000 {
            let mut p = || [0, 1, 2].map(|_| rng.uniform(-1.0, 1.0));
            let mut t = [p(), p(), p()];
            let mut u = [p(), p(), p()];
            // Share 0, 1 or 2 vertices.
            let shared = i % 3;
            let mut uv = [3, 4, 5];
            for k in 0..shared {
                u[k] = t[k];
                uv[k] = k as u32;
            }
            // Every other case flat (or nearly): the walls the filters are for.
            if i % 2 == 1 {
                let tilt = [0.0, 1e-13, 1e-7][i % 3];
                for (k, q) in u.iter_mut().enumerate() {
                    if uv[k] >= 3 {
                        q[2] *= tilt;
                    }
                }
                for q in t.iter_mut() {
                    q[2] = 0.0;
                }
                u[..shared].copy_from_slice(&t[..shared]);
            }
            // The shared corners at any position of `u` (the filters index corners).
            u.rotate_left((i / 6) % 3);
            uv.rotate_left((i / 6) % 3);
            let exact = triangles_intersect([0, 1, 2], t, uv, u);
            let (a, b) = (Tri::new([0, 1, 2], t), Tri::new(uv, u));
            assert_eq!(intersect(&a, &b), exact, "case {i}");
            assert_eq!(intersect(&b, &a), exact, "case {i} swapped");
            hits += usize::from(exact);
        }
        assert!(hits > 100, "{hits}");
    }
}
