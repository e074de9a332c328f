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
use crate::geometry::vec::{Vec3, dot, norm, sub, triangle_cross};
use crate::mesh::intersections::triangles_intersect;

use super::grid::{Box3, Grid, bounding_box, contains, overlap, union};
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

fn crossings(
    work: &Work,
    grid: &Grid,
    change: &Change,
    points: &[[Vec3; 3]],
) -> Result<(), Refusal> {
    let boxes: Vec<Box3> = points.iter().map(|p| bounding_box(*p)).collect();
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            if overlap(&boxes[i], &boxes[j])
                && intersect(change.new[i], points[i], change.new[j], points[j])
            {
                return Err(Refusal::Crossing);
            }
        }
    }
    let all = boxes.iter().fold(boxes[0], |acc, b| union(&acc, b));
    let mut near = Vec::new();
    grid.query(&all, &mut near);
    for x in near {
        if !work.talive[x as usize] || change.replaced.contains(&x) {
            continue;
        }
        let (xv, xp) = (work.tris[x as usize], work.points(x));
        let xb = &grid.boxes[x as usize];
        let new_hits = (0..points.len())
            .filter(|&i| overlap(&boxes[i], xb) && intersect(change.new[i], points[i], xv, xp))
            .count();
        if new_hits > 0 {
            let old_hits = change
                .replaced
                .iter()
                .filter(|&&t| {
                    overlap(&grid.boxes[t as usize], xb)
                        && intersect(work.tris[t as usize], work.points(t), xv, xp)
                })
                .count();
            if new_hits > old_hits {
                return Err(Refusal::Crossing);
            }
        }
    }
    Ok(())
}

/// [`triangles_intersect`] behind two filters that prove disjointness: a floating-point
/// separating plane with a safety margin ([`plane_separated`]), then the exact test that
/// the vertices of one triangle it does not share with the other lie strictly on one side
/// of the other's plane. Either way the answer is the exact test's.
pub(crate) fn intersect(tv: [u32; 3], t: [Vec3; 3], uv: [u32; 3], u: [Vec3; 3]) -> bool {
    if plane_separated(tv, t, uv, u) || separated(tv, t, uv, u) || separated(uv, u, tv, t) {
        return false;
    }
    triangles_intersect(tv, t, uv, u)
}

/// Whether the vertices of `u` not shared with `t` are strictly on one side of `t`'s
/// plane (and there is at least one).
fn separated(tv: [u32; 3], t: [Vec3; 3], uv: [u32; 3], u: [Vec3; 3]) -> bool {
    let mut side = 0.0f64;
    for k in 0..3 {
        if tv.contains(&uv[k]) {
            continue;
        }
        let s = orient3d(t[0], t[1], t[2], u[k]);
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

/// A floating-point proof that two triangles do not intersect in the sense of
/// [`triangles_intersect`]: a plane through a point `o` with normal `m` such that the
/// vertices of `t` not shared with `u` are on one side and those of `u` on the other, each
/// by more than [`SIDE_MARGIN`] · |x − o| · |m| (so the computed signs are the exact ones).
/// With no shared vertex the two sides may be any two disjoint ranges; with shared ones the
/// plane passes through a shared vertex. Candidate normals: the two triangle normals (the
/// non-coplanar case) and in-plane directions (the flat walls where orientations are zero
/// or nearly): the triangles' edge normals (no shared vertex), the bisectors of the gaps of
/// a fan (one shared vertex), the perpendicular of the common edge (two).
fn plane_separated(tv: [u32; 3], t: [Vec3; 3], uv: [u32; 3], u: [Vec3; 3]) -> bool {
    let nt = triangle_cross(t[0], t[1], t[2]);
    let nu = triangle_cross(u[0], u[1], u[2]);
    let shared: Vec<(usize, usize)> = (0..3)
        .filter_map(|i| (0..3).find(|&j| uv[j] == tv[i]).map(|j| (i, j)))
        .collect();
    let plane = if dot(nt, nu) >= 0.0 {
        add3(nt, nu)
    } else {
        sub(nt, nu)
    };
    match shared.len() {
        0 => {
            let o = t[0];
            let mut normals = vec![nt, nu];
            for k in 0..3 {
                normals.push(cross3(sub(t[(k + 1) % 3], t[k]), nt));
                normals.push(cross3(sub(u[(k + 1) % 3], u[k]), nu));
            }
            normals.iter().any(|&m| ranges_apart(o, m, &t, &u))
        }
        1 => {
            let (i, j) = shared[0];
            let o = t[i];
            let tt = [t[(i + 1) % 3], t[(i + 2) % 3]];
            let uu = [u[(j + 1) % 3], u[(j + 2) % 3]];
            let dir = |x: Vec3| {
                let d = sub(x, o);
                let n = norm(d);
                if n > 0.0 {
                    [d[0] / n, d[1] / n, d[2] / n]
                } else {
                    d
                }
            };
            if one_side(o, nt, &uu) || one_side(o, nu, &tt) {
                return true;
            }
            tt.iter().any(|&a| {
                uu.iter()
                    .any(|&b| opposite(o, cross3(add3(dir(a), dir(b)), plane), &tt, &uu))
            })
        }
        2 => {
            let k = (0..3).find(|&k| !uv.contains(&tv[k])).unwrap_or(0);
            let l = (0..3).find(|&l| !tv.contains(&uv[l])).unwrap_or(0);
            let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            if one_side(a, nt, &[u[l]]) || one_side(a, nu, &[t[k]]) {
                return true;
            }
            let m = cross3(sub(b, a), plane);
            opposite(a, m, &[t[k]], &[u[l]])
        }
        _ => false,
    }
}

/// Whether every point of `p` is below −margin and every point of `q` above +margin
/// (or the reverse) on the plane through `o` with normal `m`.
fn opposite(o: Vec3, m: Vec3, p: &[Vec3], q: &[Vec3]) -> bool {
    let mn = norm(m);
    if !(mn > 0.0) {
        return false;
    }
    let side = |x: &Vec3| {
        let d = sub(*x, o);
        let v = dot(d, m);
        let margin = SIDE_MARGIN * norm(d) * mn;
        if v > margin {
            1
        } else if v < -margin {
            -1
        } else {
            0
        }
    };
    let sp = side(&p[0]);
    sp != 0 && p.iter().all(|x| side(x) == sp) && q.iter().all(|x| side(x) == -sp)
}

/// Whether every point of `q` is strictly (beyond the margin) on one side of the plane
/// through `o` with normal `m`: then a triangle of that plane sharing the rest of its
/// vertices with `q`'s triangle does not meet it (see [`separated`]).
fn one_side(o: Vec3, m: Vec3, q: &[Vec3]) -> bool {
    let mn = norm(m);
    if !(mn > 0.0) {
        return false;
    }
    let side = |x: &Vec3| {
        let d = sub(*x, o);
        let v = dot(d, m);
        let margin = SIDE_MARGIN * norm(d) * mn;
        if v > margin {
            1
        } else if v < -margin {
            -1
        } else {
            0
        }
    };
    let s0 = side(&q[0]);
    s0 != 0 && q.iter().all(|x| side(x) == s0)
}

/// Whether the values of `t`'s and `u`'s vertices on the plane through `o` with normal
/// `m` lie in two ranges apart by more than the margin.
fn ranges_apart(o: Vec3, m: Vec3, t: &[Vec3; 3], u: &[Vec3; 3]) -> bool {
    let mn = norm(m);
    if !(mn > 0.0) {
        return false;
    }
    let range = |x: &[Vec3; 3]| {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut margin = 0.0f64;
        for p in x {
            let d = sub(*p, o);
            let v = dot(d, m);
            lo = lo.min(v);
            hi = hi.max(v);
            margin = margin.max(SIDE_MARGIN * norm(d) * mn);
        }
        (lo, hi, margin)
    };
    let (tl, th, tm) = range(t);
    let (ul, uh, um) = range(u);
    th + tm + um < ul || uh + tm + um < tl
}

fn add3(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn cross3(a: Vec3, b: Vec3) -> Vec3 {
    crate::geometry::vec::cross(a, b)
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
                        q[2] = tilt * q[2];
                    }
                }
                for q in t.iter_mut() {
                    q[2] = 0.0;
                }
                for k in 0..shared {
                    u[k] = t[k];
                }
            }
            let exact = triangles_intersect([0, 1, 2], t, uv, u);
            assert_eq!(intersect([0, 1, 2], t, uv, u), exact, "case {i}");
            hits += usize::from(exact);
        }
        assert!(hits > 100, "{hits}");
    }
}
