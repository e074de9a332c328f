//! The four local operations of the remeshing — edge split, edge collapse, edge flip and
//! vertex move — each as an evaluation (read-only, run in parallel, returns a plan or a
//! refusal) and an application (sequential).
//!
//! Rules (the module documentation of [`super`] explains why):
//! - split (a, b) at its midpoint, shared by every triangle of the edge; the midpoint of a
//!   feature edge is a [`Kind::Line`] vertex, any other a [`Kind::Wall`] one;
//! - collapse u into v: u is not a corner; a wall vertex collapses across any of its edges
//!   (inside its wall or onto its boundary), a line vertex only along its line; two
//!   vertices of the same kind meet at the midpoint, otherwise at v; the link condition
//!   (common neighbours of u and v = the apexes of the triangles of uv, no triangle made
//!   twice), no wall loses its last triangle, no new edge longer than the split length,
//!   no new angle smaller than the guard (or than the smallest angle it replaces);
//! - flip (a, b) → (c, d): two triangles of one wall, not a feature edge, (c, d) not an
//!   edge yet, the two triangles within the flip's dihedral limit, the two new ones with
//!   the same total area (planarity) and lower [`FlipEnergy`];
//! - move v: a wall vertex anywhere (in practice in its tangent plane), a line vertex along
//!   its line; tried at the full step then at half of it.
//!
//! Every plan is checked by [`check`]; its new triangles keep their parents' labels and
//! orientation.

use crate::geometry::vec::{Vec3, add, cross, dot, norm, normalize, scale, sub, triangle_cross};
use crate::stem::flip::FlipEnergy;
use crate::stem::split::midpoint;

use super::check::{Change, Limits, NEW_VERTEX, Refusal, check};
use super::grid::{Box3, Grid, bounding_box};
use super::work::{Kind, Work, eccentricity, min_sine};

/// Parameters shared by the operations.
#[derive(Debug, Clone)]
pub(crate) struct Params {
    /// Edges longer than this are split; no collapse makes an edge longer.
    pub long: f64,
    /// Edges shorter than this are collapsed.
    pub short: f64,
    /// Normal-change limit of splits, collapses and moves.
    pub limits: Limits,
    /// Normal-change limit of flips.
    pub flip_limits: Limits,
    /// Sine of the smallest angle a collapse may create (unless it replaces a worse one).
    pub min_sine: f64,
    /// Cosine of the largest dihedral angle of a flipped pair.
    pub cos_flip_dihedral: f64,
    /// Largest relative change of the pair's area a flip may make.
    pub flip_area_change: f64,
    /// Weights of the flip energy.
    pub energy: FlipEnergy,
    /// Mean triangle area (the area term of the flip energy).
    pub mean_area: f64,
    /// Smoothing moves shorter than this are skipped.
    pub min_move: f64,
    /// Whether two vertices of the same kind meet at their midpoint (else at one of them).
    pub midpoint_collapse: bool,
}

/// What the evaluation of an operation decided.
#[derive(Debug)]
pub(crate) enum Outcome<P> {
    /// Apply this plan.
    Apply(P),
    /// Try again in a later round (its box changed).
    Defer,
    /// Refused (counted in the report).
    Refuse(Refusal),
    /// No longer applicable (the edge is gone or no longer too long / short).
    Stale,
}

fn verdict<P>(result: Result<(), Option<Refusal>>, plan: P) -> Outcome<P> {
    match result {
        Ok(()) => Outcome::Apply(plan),
        Err(None) => Outcome::Defer,
        Err(Some(r)) => Outcome::Refuse(r),
    }
}

/// The live triangles of edge (a, b), each as (triangle, x, y, c) with x → y the edge's
/// direction in the triangle and c its apex.
fn edge_fans(work: &Work, a: u32, b: u32) -> Vec<(u32, u32, u32, u32)> {
    work.edge_tris(a, b)
        .map(|t| {
            let tri = work.tris[t as usize];
            let k = (0..3).find(|&k| tri[k] != a && tri[k] != b).unwrap_or(2);
            (t, tri[(k + 1) % 3], tri[(k + 2) % 3], tri[k])
        })
        .collect()
}

/// Unit normal of live triangle `t`, in its own orientation.
fn unit_normal(work: &Work, t: u32) -> Vec3 {
    let [a, b, c] = work.points(t);
    normalize(triangle_cross(a, b, c))
}

/// The claim box of a split of (a, b): the triangles of the edge.
pub(crate) fn split_box(work: &Work, a: u32, b: u32) -> Option<Box3> {
    if !(work.valive[a as usize] && work.valive[b as usize]) {
        return None;
    }
    let tris: Vec<u32> = work.edge_tris(a, b).collect();
    if tris.is_empty() {
        return None;
    }
    Some(bounding_box(tris.iter().flat_map(|&t| work.points(t))))
}

/// A planned split.
#[derive(Debug)]
pub(crate) struct SplitPlan {
    a: u32,
    b: u32,
    at: Vec3,
    fans: Vec<(u32, u32, u32, u32)>,
}

/// Evaluates the split of (a, b).
pub(crate) fn eval_split(
    work: &Work,
    grid: &Grid,
    p: &Params,
    [a, b]: [u32; 2],
    claimed: &Box3,
) -> Outcome<SplitPlan> {
    if !(work.valive[a as usize] && work.valive[b as usize]) {
        return Outcome::Stale;
    }
    let (pa, pb) = (work.pos[a as usize], work.pos[b as usize]);
    let fans = edge_fans(work, a, b);
    if fans.is_empty() || norm(sub(pa, pb)) <= p.long {
        return Outcome::Stale;
    }
    let at = midpoint(pa, pb);
    let mut change = Change {
        moved: vec![(NEW_VERTEX, at)],
        ..Change::default()
    };
    for &(t, x, y, c) in &fans {
        let n = unit_normal(work, t);
        change.replaced.push(t);
        change.new.extend([[x, NEW_VERTEX, c], [NEW_VERTEX, y, c]]);
        change.reference.extend([n, n]);
    }
    let result = check(work, grid, &change, &p.limits, claimed);
    verdict(result, SplitPlan { a, b, at, fans })
}

/// Applies a split; pushes the new edges onto `edges`.
pub(crate) fn apply_split(
    work: &mut Work,
    grid: &mut Grid,
    plan: SplitPlan,
    edges: &mut Vec<[u32; 2]>,
) {
    let SplitPlan { a, b, at, fans } = plan;
    let feature = work.is_feature(a, b);
    let (kind, feat) = if feature {
        (Kind::Line, vec![a, b])
    } else {
        (Kind::Wall, Vec::new())
    };
    let m = work.push_vertex(at, kind, feat);
    if feature {
        work.replace_feature(a, b, m);
        work.replace_feature(b, a, m);
    }
    for (t, x, y, c) in fans {
        work.tris[t as usize] = [x, m, c];
        super::work::remove_value(&mut work.vtris[y as usize], t);
        work.vtris[m as usize].push(t);
        let u = work.push_triangle([m, y, c], t);
        grid.update(t, bounding_box(work.points(t)));
        grid.insert(u, bounding_box(work.points(u)));
        edges.push([m.min(c), m.max(c)]);
    }
    edges.push([a.min(m), a.max(m)]);
    edges.push([b.min(m), b.max(m)]);
}

/// The claim box of a collapse of (a, b) in either direction: both stars.
pub(crate) fn collapse_box(work: &Work, a: u32, b: u32) -> Option<Box3> {
    if !(work.valive[a as usize] && work.valive[b as usize] && work.has_edge(a, b)) {
        return None;
    }
    let star = work.vtris[a as usize]
        .iter()
        .chain(&work.vtris[b as usize])
        .flat_map(|&t| work.points(t));
    Some(bounding_box(star))
}

/// A planned collapse of `u` into `v`, `v` ending at `at`.
#[derive(Debug)]
pub(crate) struct CollapsePlan {
    u: u32,
    v: u32,
    at: Vec3,
    removed: Vec<u32>,
}

/// Whether `u` may be collapsed into `v`.
fn removable(work: &Work, u: u32, v: u32) -> bool {
    match work.kind[u as usize] {
        Kind::Wall => true,
        Kind::Line => work.is_feature(u, v),
        Kind::Corner => false,
    }
}

/// Evaluates the collapse of the short edge (a, b): the preferred direction and meeting
/// point first, then the others.
pub(crate) fn eval_collapse(
    work: &Work,
    grid: &Grid,
    p: &Params,
    [a, b]: [u32; 2],
    claimed: &Box3,
) -> Outcome<CollapsePlan> {
    if !(work.valive[a as usize] && work.valive[b as usize] && work.has_edge(a, b)) {
        return Outcome::Stale;
    }
    let (pa, pb) = (work.pos[a as usize], work.pos[b as usize]);
    if norm(sub(pa, pb)) >= p.short {
        return Outcome::Stale;
    }
    let mut last = Outcome::Stale;
    for (u, v, at) in collapse_tries(work, p, a, b) {
        match collapse_into(work, grid, p, u, v, at, claimed) {
            Outcome::Refuse(r) => last = Outcome::Refuse(r),
            other => return other,
        }
    }
    last
}

fn collapse_into(
    work: &Work,
    grid: &Grid,
    p: &Params,
    u: u32,
    v: u32,
    at: Vec3,
    claimed: &Box3,
) -> Outcome<CollapsePlan> {
    let moves_v = at != work.pos[v as usize];
    if collapse_too_long(work, p, u, v, at) {
        return Outcome::Refuse(Refusal::Shape);
    }
    let removed: Vec<u32> = work.edge_tris(u, v).collect();
    if let Err(r) = collapse_topology(work, u, v, &removed) {
        return Outcome::Refuse(r);
    }
    let mut change = Change {
        moved: vec![(v, at)],
        ..Change::default()
    };
    let mut old_sine = f64::INFINITY;
    let star_v: &[u32] = if moves_v {
        &work.vtris[v as usize]
    } else {
        &[]
    };
    for &t in work.vtris[u as usize].iter().chain(star_v) {
        if change.replaced.contains(&t) {
            continue;
        }
        change.replaced.push(t);
        old_sine = old_sine.min(min_sine(work.points(t)));
        if removed.contains(&t) {
            continue;
        }
        change
            .new
            .push(work.tris[t as usize].map(|x| if x == u { v } else { x }));
        change.reference.push(unit_normal(work, t));
    }
    let floor = old_sine.min(p.min_sine);
    if (0..change.new.len()).any(|i| min_sine(change.points(work, i)) < floor) {
        return Outcome::Refuse(Refusal::Shape);
    }
    let result = check(work, grid, &change, &p.limits, claimed);
    verdict(result, CollapsePlan { u, v, at, removed })
}

/// Whether collapsing `u` into `v`, `v` ending at `at`, would make an edge longer than
/// the split length.
fn collapse_too_long(work: &Work, p: &Params, u: u32, v: u32, at: Vec3) -> bool {
    let long2 = p.long * p.long;
    let far = |x: u32| {
        let d = sub(work.pos[x as usize], at);
        x != u && x != v && dot(d, d) > long2
    };
    let reach_v: &[u32] = if at != work.pos[v as usize] {
        &work.vtris[v as usize]
    } else {
        &[]
    };
    work.vtris[u as usize]
        .iter()
        .chain(reach_v)
        .flat_map(|&t| work.tris[t as usize])
        .any(far)
}

/// The meeting choices of collapsing the short edge (a, b), in the order they are tried:
/// (removed vertex, kept vertex, position of the kept one).
fn collapse_tries(work: &Work, p: &Params, a: u32, b: u32) -> Vec<(u32, u32, Vec3)> {
    let (pa, pb) = (work.pos[a as usize], work.pos[b as usize]);
    let mut tries: Vec<(u32, u32, Vec3)> = Vec::with_capacity(3);
    let (ra, rb) = (removable(work, a, b), removable(work, b, a));
    if p.midpoint_collapse && ra && rb && work.kind[a as usize] == work.kind[b as usize] {
        tries.push((b, a, midpoint(pa, pb)));
    }
    if rb {
        tries.push((b, a, pa));
    }
    if ra {
        tries.push((a, b, pb));
    }
    tries
}

/// Whether some meeting choice of collapsing (a, b) keeps every edge within the split
/// length (the cheap test that ranks collapse candidates; the others come in the
/// evaluation).
pub(crate) fn collapse_length_ok(work: &Work, p: &Params, a: u32, b: u32) -> bool {
    collapse_tries(work, p, a, b)
        .into_iter()
        .any(|(u, v, at)| !collapse_too_long(work, p, u, v, at))
}

/// The topological conditions of collapsing `u` into `v` (`removed`: the triangles of uv).
fn collapse_topology(work: &Work, u: u32, v: u32, removed: &[u32]) -> Result<(), Refusal> {
    if removed.is_empty() {
        return Err(Refusal::Topology);
    }
    // No wall loses its last triangle.
    for &t in removed {
        let w = work.wall[t as usize];
        let gone = removed
            .iter()
            .filter(|&&s| work.wall[s as usize] == w)
            .count();
        if work.wall_count[w as usize] as usize <= gone {
            return Err(Refusal::Topology);
        }
    }
    // Link condition: the common neighbours are the apexes of the triangles of uv.
    let (nu, nv) = (work.neighbors(u), work.neighbors(v));
    let mut apexes: Vec<u32> = removed
        .iter()
        .flat_map(|&t| work.tris[t as usize])
        .filter(|&x| x != u && x != v)
        .collect();
    apexes.sort_unstable();
    apexes.dedup();
    let common = nu.iter().filter(|x| nv.binary_search(x).is_ok());
    if !common.eq(apexes.iter()) {
        return Err(Refusal::Topology);
    }
    // The line through u continues to v's side without an existing edge.
    if work.kind[u as usize] == Kind::Line {
        let w = work.feat[u as usize].iter().copied().find(|&w| w != v);
        if w.is_none_or(|w| nv.binary_search(&w).is_ok()) {
            return Err(Refusal::Topology);
        }
    }
    // No triangle made twice: u's triangles with v instead must not exist at v.
    for &t in &work.vtris[u as usize] {
        if removed.contains(&t) {
            continue;
        }
        let [x, y] = work.others(t, u);
        let twice = work.vtris[v as usize].iter().any(|&s| {
            let tri = work.tris[s as usize];
            tri.contains(&x) && tri.contains(&y)
        });
        if twice {
            return Err(Refusal::Topology);
        }
    }
    Ok(())
}

/// Applies a collapse; pushes the edges at the surviving vertex onto `edges`.
pub(crate) fn apply_collapse(
    work: &mut Work,
    grid: &mut Grid,
    plan: CollapsePlan,
    edges: &mut Vec<[u32; 2]>,
) {
    let CollapsePlan { u, v, at, removed } = plan;
    for &t in &removed {
        work.kill_triangle(t);
        grid.remove(t);
    }
    let star = std::mem::take(&mut work.vtris[u as usize]);
    for t in star {
        for x in &mut work.tris[t as usize] {
            if *x == u {
                *x = v;
            }
        }
        work.vtris[v as usize].push(t);
    }
    work.valive[u as usize] = false;
    if work.kind[u as usize] == Kind::Line {
        if let Some(w) = work.feat[u as usize].iter().copied().find(|&w| w != v) {
            work.replace_feature(v, u, w);
            work.replace_feature(w, u, v);
        }
    }
    work.feat[u as usize].clear();
    work.pos[v as usize] = at;
    let star_v = work.vtris[v as usize].clone();
    for t in star_v {
        grid.update(t, bounding_box(work.points(t)));
        for x in work.others(t, v) {
            edges.push([v.min(x), v.max(x)]);
        }
    }
}

/// The claim box of a flip of (a, b): its two triangles.
pub(crate) fn flip_box(work: &Work, a: u32, b: u32) -> Option<Box3> {
    split_box(work, a, b)
}

/// A planned flip: triangles `t1`, `t2` become `new[0]`, `new[1]` with `t1`'s labels.
#[derive(Debug)]
pub(crate) struct FlipPlan {
    t1: u32,
    t2: u32,
    new: [[u32; 3]; 2],
}

/// The number of edges of `wall` at vertex `x` and its valence target there (6 inside
/// the wall, round(θ / 60°) + 1 per sector at its boundary, θ the wall's angle at x).
fn wall_valence(work: &Work, x: u32, wall: u32) -> (i32, i32) {
    if work.kind[x as usize] == Kind::Wall {
        // One closed fan in one wall: as many edges as triangles.
        return (work.vtris[x as usize].len() as i32, 6);
    }
    // The neighbours in the wall, on the stack for the usual fan sizes.
    let mut stack = [0u32; 64];
    let mut heap: Vec<u32> = Vec::new();
    let mut count = 0usize;
    let (mut tris, mut angle) = (0i32, 0.0f64);
    let px = work.pos[x as usize];
    for &t in &work.vtris[x as usize] {
        if work.wall[t as usize] != wall {
            continue;
        }
        let [y, z] = work.others(t, x);
        for w in [y, z] {
            if count < stack.len() {
                stack[count] = w;
            } else {
                if heap.is_empty() {
                    heap.extend_from_slice(&stack);
                }
                heap.push(w);
            }
            count += 1;
        }
        tris += 1;
        let (dy, dz) = (sub(work.pos[y as usize], px), sub(work.pos[z as usize], px));
        angle += norm(cross(dy, dz)).atan2(dot(dy, dz));
    }
    let others: &mut [u32] = if heap.is_empty() {
        &mut stack[..count]
    } else {
        &mut heap
    };
    others.sort_unstable();
    let edges = (others.len() - others.windows(2).filter(|w| w[0] == w[1]).count()) as i32;
    let sectors = edges - tris;
    let target = if sectors <= 0 {
        6
    } else {
        (angle / (std::f64::consts::PI / 3.0)).round() as i32 + sectors
    };
    (edges, target.max(2))
}

/// The flip's orientation: (x, y, c) for `t1` and the apex `d` of `t2`, with x → y the
/// direction of the edge in `t1` and `t2` seen from `t1`'s labels; `None` when the two do
/// not have the same wall or are not consistently oriented.
fn flip_quad(work: &Work, t1: u32, t2: u32, a: u32, b: u32) -> Option<[u32; 4]> {
    if work.wall[t1 as usize] != work.wall[t2 as usize] {
        return None;
    }
    let tri = work.tris[t1 as usize];
    let k = (0..3).find(|&k| tri[k] != a && tri[k] != b)?;
    let (x, y, c) = (tri[(k + 1) % 3], tri[(k + 2) % 3], tri[k]);
    let mut u = work.tris[t2 as usize];
    if work.cells[t2 as usize] != work.cells[t1 as usize] {
        u.swap(1, 2);
    }
    let j = (0..3).find(|&j| u[j] != a && u[j] != b)?;
    // In t2 (seen from t1's labels) the edge runs y → x.
    if u[(j + 1) % 3] != y || u[(j + 2) % 3] != x {
        return None;
    }
    Some([x, y, c, u[j]])
}

/// The change of the flip energy of turning (x, y) into (c, d) in `wall`.
fn flip_delta(
    work: &Work,
    p: &Params,
    [x, y, c, d]: [u32; 4],
    wall: u32,
    old: [[Vec3; 3]; 2],
    new: [[Vec3; 3]; 2],
) -> f64 {
    let e = &p.energy;
    let mut dv = 0.0;
    for (v, change) in [(x, -1), (y, -1), (c, 1), (d, 1)] {
        let (edges, target) = wall_valence(work, v, wall);
        let before = f64::from(edges - target);
        let after = f64::from(edges + change - target);
        dv += after * after - before * before;
    }
    let area = |t: [[Vec3; 3]; 2]| {
        t.iter()
            .map(|q| {
                let a = 0.5 * norm(triangle_cross(q[0], q[1], q[2]));
                (a - p.mean_area).powi(2)
            })
            .sum::<f64>()
    };
    let norm_area = (4.0 * p.mean_area).powi(2).max(f64::MIN_POSITIVE);
    let partial = e.valence * dv + e.area * (area(new) - area(old)) / norm_area;
    // Two sine eccentricities in [0, 1] change their sum by at most 2.
    if partial > 2.0 * e.eccentricity.abs() {
        return partial;
    }
    let ecc = |t: [[Vec3; 3]; 2]| eccentricity(t[0]) + eccentricity(t[1]);
    partial + e.eccentricity * (ecc(new) - ecc(old))
}

/// Evaluates the flip of (a, b); `Stale` when it would not lower the energy.
pub(crate) fn eval_flip(
    work: &Work,
    grid: &Grid,
    p: &Params,
    [a, b]: [u32; 2],
    claimed: &Box3,
) -> Outcome<FlipPlan> {
    match plan_flip(work, p, a, b) {
        Ok(Some((plan, change))) => {
            let result = check(work, grid, &change, &p.flip_limits, claimed);
            verdict(result, plan)
        }
        Ok(None) => Outcome::Stale,
        Err(r) => Outcome::Refuse(r),
    }
}

/// The triangles and quad (x, y, c, d) of a flip candidate (a, b): a live, non-feature
/// edge with two consistently oriented triangles of one wall whose apexes are not joined.
fn flip_setup(work: &Work, a: u32, b: u32) -> Option<(u32, u32, [u32; 4])> {
    if !(work.valive[a as usize] && work.valive[b as usize]) || work.is_feature(a, b) {
        return None;
    }
    let mut it = work.edge_tris(a, b);
    let (Some(t1), Some(t2), None) = (it.next(), it.next(), it.next()) else {
        return None;
    };
    let quad @ [_, _, c, d] = flip_quad(work, t1, t2, a, b)?;
    if c == d || work.has_edge(c, d) {
        return None;
    }
    Some((t1, t2, quad))
}

/// The old and new triangle positions of a flip of quad (x, y, c, d).
fn flip_points(work: &Work, [x, y, c, d]: [u32; 4]) -> ([[Vec3; 3]; 2], [[Vec3; 3]; 2]) {
    let pos = |v: u32| work.pos[v as usize];
    (
        [[pos(x), pos(y), pos(c)], [pos(y), pos(x), pos(d)]],
        [[pos(x), pos(d), pos(c)], [pos(d), pos(y), pos(c)]],
    )
}

/// The energy change of flipping (a, b) when it is a candidate and lowers the energy.
pub(crate) fn flip_rank(work: &Work, p: &Params, a: u32, b: u32) -> Option<f64> {
    let (t1, _, quad) = flip_setup(work, a, b)?;
    let (old, new) = flip_points(work, quad);
    let delta = flip_delta(work, p, quad, work.wall[t1 as usize], old, new);
    (delta < -1e-12).then_some(delta)
}

/// The flip of (a, b) and its change when it is a candidate and lowers the energy
/// (`Ok(None)` otherwise), or the shape rule it breaks.
pub(crate) fn plan_flip(
    work: &Work,
    p: &Params,
    a: u32,
    b: u32,
) -> Result<Option<(FlipPlan, Change)>, Refusal> {
    let Some((t1, t2, quad)) = flip_setup(work, a, b) else {
        return Ok(None);
    };
    let (old, new) = flip_points(work, quad);
    if flip_delta(work, p, quad, work.wall[t1 as usize], old, new) >= -1e-12 {
        return Ok(None);
    }
    let n_old = old.map(|q| triangle_cross(q[0], q[1], q[2]));
    let n_new = new.map(|q| triangle_cross(q[0], q[1], q[2]));
    let (a_old, a_new) = (
        0.5 * (norm(n_old[0]) + norm(n_old[1])),
        0.5 * (norm(n_new[0]) + norm(n_new[1])),
    );
    if dot(n_old[0], n_old[1]) < p.cos_flip_dihedral * norm(n_old[0]) * norm(n_old[1])
        || (a_new - a_old).abs() > p.flip_area_change * a_old
    {
        return Err(Refusal::Shape);
    }
    let [x, y, c, d] = quad;
    let new_tris = [[x, d, c], [d, y, c]];
    let reference = normalize(add(normalize(n_old[0]), normalize(n_old[1])));
    let change = Change {
        replaced: vec![t1, t2],
        new: new_tris.to_vec(),
        reference: vec![reference, reference],
        moved: Vec::new(),
    };
    let plan = FlipPlan {
        t1,
        t2,
        new: new_tris,
    };
    Ok(Some((plan, change)))
}

/// Applies a flip; pushes the four edges around it onto `edges`.
pub(crate) fn apply_flip(
    work: &mut Work,
    grid: &mut Grid,
    plan: FlipPlan,
    edges: &mut Vec<[u32; 2]>,
) {
    let FlipPlan { t1, t2, new } = plan;
    for t in [t1, t2] {
        for v in work.tris[t as usize] {
            super::work::remove_value(&mut work.vtris[v as usize], t);
        }
    }
    work.cells[t2 as usize] = work.cells[t1 as usize];
    for (t, tri) in [(t1, new[0]), (t2, new[1])] {
        work.tris[t as usize] = tri;
        for v in tri {
            work.vtris[v as usize].push(t);
        }
        grid.update(t, bounding_box(work.points(t)));
    }
    let [x, d, c] = new[0];
    let y = new[1][1];
    for [p, q] in [[x, d], [d, y], [y, c], [c, x]] {
        edges.push([p.min(q), p.max(q)]);
    }
}

/// The tangential smoothing target of vertex `v` (its position for corners): a wall
/// vertex moves to the area-weighted centroid of its triangles, projected on its tangent
/// plane; a line vertex to the middle of its two line neighbours, projected on the line.
pub(crate) fn smoothing_target(work: &Work, v: u32) -> Vec3 {
    let p = work.pos[v as usize];
    match work.kind[v as usize] {
        Kind::Corner => p,
        Kind::Line => {
            let [n1, n2] = [work.feat[v as usize][0], work.feat[v as usize][1]];
            let (q1, q2) = (work.pos[n1 as usize], work.pos[n2 as usize]);
            let t = normalize(sub(q2, q1));
            let d = dot(sub(midpoint(q1, q2), p), t);
            add(p, scale(t, d))
        }
        Kind::Wall => {
            let (mut normal, mut centre, mut area) = ([0.0; 3], [0.0; 3], 0.0);
            for &t in &work.vtris[v as usize] {
                let n = work.oriented_cross(t, work.wall_side(t));
                let q = work.points(t);
                let a = norm(n);
                normal = add(normal, n);
                let g = scale(add(add(q[0], q[1]), q[2]), 1.0 / 3.0);
                centre = add(centre, scale(g, a));
                area += a;
            }
            if area <= 0.0 {
                return p;
            }
            let n = normalize(normal);
            let d = sub(scale(centre, 1.0 / area), p);
            add(p, sub(d, scale(n, dot(d, n))))
        }
    }
}
