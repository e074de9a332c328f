//! The two topological moves of the optimization and their energy change:
//! edge removal (the `n` tetrahedra around an edge replaced by `2(n − 2)` tetrahedra
//! joining its ends to a triangulation of its ring, 3→2 included) and the 2→3 triangle
//! flip, with the reference's ΔE = ω_image·ΔI + ω_adjacency·ΔA + ω_geometry·ΔG
//! (reference §3.4).

use super::OptimizeOptions;
use super::hash::{FxMap, FxSet, edge_key, tet_key};
use super::tetmesh::{TetMesh, edges, faces, sort2, sorted4};
use crate::complex::orient3d;
use crate::geometry::vec::{
    Vec3, add, centroid, distance, scale, tetra_signed_volume, triangle_area,
};

/// What a move does to the complex.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum MoveKind {
    /// Removal of this sorted edge.
    EdgeRemoval([u32; 2]),
    /// 2→3 flip of this sorted triangle.
    TriangleFlip([u32; 3]),
}

/// A candidate move evaluated at the start of a pass.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Move {
    /// The element the move acts on.
    pub kind: MoveKind,
    /// Ids of the tetrahedra it removes, with their vertices (to detect staleness).
    pub old: Vec<(u32, [u32; 4])>,
    /// The tetrahedra it creates (sorted vertices).
    pub new: Vec<[u32; 4]>,
    /// Edges it removes.
    pub removed_edges: Vec<[u32; 2]>,
    /// Edges it creates.
    pub created_edges: Vec<[u32; 2]>,
    /// ω_image·ΔI + ω_geometry·ΔG (does not change while the move's tetrahedra live).
    pub delta_local: f64,
    /// Full ΔE at evaluation time (ordering key).
    pub delta_energy: f64,
}

/// A triangulation of a polygon, as ring index triples, with its diagonals.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Triangulation {
    /// The triangles (ring index triples).
    pub triangles: Vec<[usize; 3]>,
    /// Each triangle's indices sorted, with its [`triple_rank`], in triangle order.
    pub sorted: Vec<([usize; 3], usize)>,
    /// The edges between non-consecutive ring vertices, in [`diagonals`] order.
    pub diagonals: Vec<[usize; 2]>,
}

/// Every triangulation of a polygon of one size.
pub(crate) type RingTriangulations = Vec<Triangulation>;

/// What the evaluation needs besides the complex.
pub(crate) struct EnergyContext<'a> {
    /// Image corners as packed sorted vertex 4-tuples (the exterior as `mesh.ext`).
    pub corners: &'a FxSet<u128>,
    /// Weights and targets.
    pub options: &'a OptimizeOptions,
    /// Outward vertex normals of the epidermal cells.
    pub normals: &'a [Vec3],
    /// Triangulations of a polygon with `n` vertices: all of them up to the exhaustive
    /// size, the fans above (larger rings than the table compute their fans).
    pub triangulations: &'a [RingTriangulations],
    /// The sign of each vertex pair in the pair term by [`edge_key`] (the exterior as
    /// `mesh.ext`): −1 for image adjacencies, 0 for neutral pairs, absent +1.
    pub pairs: &'a FxMap<u64, f64>,
}

impl EnergyContext<'_> {
    /// The pair-term sign of edge `e`: −1 for an image pair, 0 for a neutral one, +1
    /// otherwise.
    pub(crate) fn pair_sign(&self, e: [u32; 2]) -> f64 {
        self.pairs.get(&edge_key(e)).copied().unwrap_or(1.0)
    }

    /// ω_pairs·ΔP: each created edge counts its [`EnergyContext::pair_sign`], each removed
    /// edge the opposite (the complex's edges are its cell adjacencies, the pairs the cell
    /// 2-adjacency compares).
    pub(crate) fn pair_delta(&self, removed: &[[u32; 2]], created: &[[u32; 2]]) -> f64 {
        if self.options.omega_pairs == 0.0 {
            return 0.0;
        }
        let sign = |e: &[u32; 2]| self.pair_sign(*e);
        let delta: f64 =
            created.iter().map(sign).sum::<f64>() - removed.iter().map(sign).sum::<f64>();
        self.options.omega_pairs * delta
    }
}

/// |volume| of a tetrahedron.
fn tet_volume(p: [Vec3; 4]) -> f64 {
    tetra_signed_volume(p[0], p[1], p[2], p[3]).abs()
}

/// Shape figures of a tetrahedron: |volume|, longest edge, eccentricity
/// e = 1 − 216·√3·V²/A³ (0 for a regular tetrahedron, 1 for a flat one).
fn tet_shape(p: [Vec3; 4]) -> (f64, f64, f64) {
    let volume = tet_volume(p);
    let mut longest: f64 = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            longest = longest.max(distance(p[i], p[j]));
        }
    }
    let area = triangle_area(p[1], p[2], p[3])
        + triangle_area(p[0], p[2], p[3])
        + triangle_area(p[0], p[1], p[3])
        + triangle_area(p[0], p[1], p[2]);
    let eccentricity = if area > 0.0 {
        (1.0 - 216.0 * 3f64.sqrt() * volume * volume / (area * area * area)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    (volume, longest, eccentricity)
}

/// Summary of a set of tetrahedra for ΔE and the flippability test.
#[derive(Debug, Clone, Copy)]
struct SetFigures {
    volume: f64,
    smallest_volume: f64,
    longest_sum: f64,
    count: usize,
    max_eccentricity: f64,
    image_matches: f64,
}

impl SetFigures {
    const EMPTY: SetFigures = SetFigures {
        volume: 0.0,
        smallest_volume: f64::INFINITY,
        longest_sum: 0.0,
        count: 0,
        max_eccentricity: 0.0,
        image_matches: 0.0,
    };

    fn merge(self, o: SetFigures) -> SetFigures {
        SetFigures {
            volume: self.volume + o.volume,
            smallest_volume: self.smallest_volume.min(o.smallest_volume),
            longest_sum: self.longest_sum + o.longest_sum,
            count: self.count + o.count,
            max_eccentricity: self.max_eccentricity.max(o.max_eccentricity),
            image_matches: self.image_matches + o.image_matches,
        }
    }

    fn mean_longest(&self) -> f64 {
        self.longest_sum / self.count.max(1) as f64
    }

    /// ω_image·ΔI + ω_geometry·ΔG from `old` to `self`, with `bias` added to ΔI.
    fn delta_from(&self, old: &SetFigures, bias: f64, options: &OptimizeOptions) -> f64 {
        options.omega_image * (old.image_matches - self.image_matches + bias)
            + options.omega_geometry
                * ((self.mean_longest() - old.mean_longest())
                    + 10.0 * (self.max_eccentricity - old.max_eccentricity))
    }
}

fn set_figures(
    tets: &[[u32; 4]],
    position: &impl Fn(u32) -> Vec3,
    corners: &FxSet<u128>,
) -> SetFigures {
    let mut f = SetFigures::EMPTY;
    for &t in tets {
        let (v, l, e) = tet_shape(t.map(position));
        f = f.merge(SetFigures {
            volume: v,
            smallest_volume: v,
            longest_sum: l,
            count: 1,
            max_eccentricity: e,
            image_matches: if corners.contains(&tet_key(t)) {
                1.0
            } else {
                0.0
            },
        });
    }
    f
}

/// Whether the new tetrahedra fill exactly the space of the old ones: the total
/// volumes agree within `tolerance` relative to the old volume (the reference uses an
/// absolute 0.001 µm³) and no new tetrahedron is flat (below 1e-9 of it).
fn volumes_match(old: &SetFigures, new: &SetFigures, tolerance: f64) -> bool {
    old.volume > 0.0
        && (old.volume - new.volume).abs() <= tolerance * old.volume
        && new.smallest_volume > 1e-9 * old.volume
}

/// ΔA: exact change of the neighbour-count prior Σ_x (n_x − t_x)², with t_x the
/// epidermal target for cells adjacent to the exterior and the inner target otherwise
/// (the reference approximates it edge by edge with the inner target for inner edges).
pub(crate) fn prior_delta(
    mesh: &TetMesh,
    options: &OptimizeOptions,
    removed: &[[u32; 2]],
    created: &[[u32; 2]],
) -> f64 {
    // (vertex, change of neighbour count, change of epidermal status: -1, 0, +1)
    let mut changes: Vec<(u32, i64, i64)> = Vec::with_capacity(8);
    let mut note = |v: u32, dn: i64, ds: i64| {
        if let Some(c) = changes.iter_mut().find(|c| c.0 == v) {
            c.1 += dn;
            c.2 += ds;
        } else {
            changes.push((v, dn, ds));
        }
    };
    for (list, sign) in [(removed, -1i64), (created, 1i64)] {
        for e in list {
            if e[1] == mesh.ext {
                note(e[0], 0, sign);
            } else {
                note(e[0], sign, 0);
                note(e[1], sign, 0);
            }
        }
    }
    let target = |epidermal: bool| {
        if epidermal {
            options.epidermis_neighborhood
        } else {
            options.inner_neighborhood
        }
    };
    changes
        .into_iter()
        .map(|(v, dn, ds)| {
            let n = f64::from(mesh.neighbor_count(v));
            let epidermal = mesh.is_epidermal(v);
            let after = if ds > 0 {
                true
            } else if ds < 0 {
                false
            } else {
                epidermal
            };
            (n + dn as f64 - target(after)).powi(2) - (n - target(epidermal)).powi(2)
        })
        .sum()
}

/// The position to give the exterior in a move on edge (a, b) with ring `ring`.
fn exterior_position_for_edge(mesh: &TetMesh, normals: &[Vec3], e: [u32; 2], ring: &[u32]) -> Vec3 {
    let p = |v: u32| mesh.positions[v as usize];
    let n = |v: u32| normals[v as usize];
    if e[1] == mesh.ext {
        let c = e[0];
        let cells: Vec<u32> = ring.iter().copied().filter(|&r| r != mesh.ext).collect();
        let mean =
            cells.iter().map(|&r| distance(p(c), p(r))).sum::<f64>() / cells.len().max(1) as f64;
        add(p(c), scale(n(c), mean))
    } else {
        edge_midpoint_exterior(mesh, normals, e[0], e[1])
    }
}

/// midpoint(a, b) + |ab|·mean(n_a, n_b) (reference; the mean is not renormalised).
fn edge_midpoint_exterior(mesh: &TetMesh, normals: &[Vec3], a: u32, b: u32) -> Vec3 {
    let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
    let mid = scale(add(pa, pb), 0.5);
    let mean_normal = scale(add(normals[a as usize], normals[b as usize]), 0.5);
    add(mid, scale(mean_normal, distance(pa, pb)))
}

/// Orders the ring of an edge (the opposite edges of its tetrahedra) into a cycle.
/// Returns `None` unless the ring edges form one simple cycle.
fn ring_cycle(ring_edges: &[[u32; 2]]) -> Option<Vec<u32>> {
    let n = ring_edges.len();
    let mut used = vec![false; n];
    used[0] = true;
    let start = ring_edges[0][0];
    let mut cycle = vec![start];
    let mut current = ring_edges[0][1];
    while current != start {
        if cycle.len() >= n || cycle.contains(&current) {
            return None;
        }
        cycle.push(current);
        let i = (0..n).find(|&i| !used[i] && ring_edges[i].contains(&current))?;
        used[i] = true;
        let e = ring_edges[i];
        current = if e[0] == current { e[1] } else { e[0] };
    }
    (cycle.len() == n && used.iter().all(|&u| u)).then_some(cycle)
}

/// Every triangulation of a convex polygon with vertices `0..n`.
pub(crate) fn polygon_triangulations(n: usize) -> RingTriangulations {
    fn between(i: usize, j: usize) -> Vec<Vec<[usize; 3]>> {
        if j < i + 2 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for k in i + 1..j {
            for left in between(i, k) {
                for right in between(k, j) {
                    let mut t = Vec::with_capacity(left.len() + right.len() + 1);
                    t.extend_from_slice(&left);
                    t.push([i, k, j]);
                    t.extend_from_slice(&right);
                    out.push(t);
                }
            }
        }
        out
    }
    if n < 3 {
        Vec::new()
    } else {
        with_diagonals(between(0, n - 1), n)
    }
}

/// The `n` fan triangulations of a polygon with vertices `0..n` (used for rings too
/// large to enumerate every triangulation).
pub(crate) fn fan_triangulations(n: usize) -> RingTriangulations {
    let fans = (0..n)
        .map(|i| {
            (1..n - 1)
                .map(|k| [i, (i + k) % n, (i + k + 1) % n])
                .collect()
        })
        .collect();
    with_diagonals(fans, n)
}

/// The triangulations of an `n`-gon with their diagonals.
fn with_diagonals(list: Vec<Vec<[usize; 3]>>, n: usize) -> RingTriangulations {
    list.into_iter()
        .map(|triangles| Triangulation {
            diagonals: diagonals(&triangles, n),
            sorted: triangles
                .iter()
                .map(|t| {
                    let mut k = *t;
                    k.sort_unstable();
                    (k, triple_rank(k))
                })
                .collect(),
            triangles,
        })
        .collect()
}

/// Diagonals of a polygon triangulation (edges between non-consecutive ring vertices).
fn diagonals(triangulation: &[[usize; 3]], n: usize) -> Vec<[usize; 2]> {
    let mut out = Vec::new();
    for t in triangulation {
        for (i, j) in [(t[0], t[1]), (t[1], t[2]), (t[0], t[2])] {
            let (i, j) = (i.min(j), i.max(j));
            let consecutive = j == i + 1 || (i == 0 && j == n - 1);
            if !consecutive && !out.contains(&[i, j]) {
                out.push([i, j]);
            }
        }
    }
    out
}

/// The rank of a sorted index triple among the triples of `0..n` (combinatorial number
/// system): a dense index below C(n, 3).
fn triple_rank(k: [usize; 3]) -> usize {
    k[0] + k[1] * (k[1] - 1) / 2 + k[2] * (k[2] - 1) * (k[2] - 2) / 6
}

/// Pushes `v` onto `deps` unless it is there.
fn note_dependency(deps: &mut Vec<u32>, v: u32) {
    if !deps.contains(&v) {
        deps.push(v);
    }
}

/// Evaluates the removal of edge `e`: the best triangulation of its ring (all of them
/// for small rings, the fans otherwise; the reference uses the 2D Delaunay
/// triangulation of the projected ring). `None` when nothing is flippable.
///
/// `deps` receives the vertices the evaluation depends on: it reads only the tetrahedra
/// containing one of them (their ids included), their neighbour counts, epidermal status
/// and normals, and the fixed positions, so it gives the same result while no
/// tetrahedron containing one of them (the exterior aside) is added or removed. For a
/// move, they are exactly the vertices of its old tetrahedra.
pub(crate) fn evaluate_edge_removal(
    mesh: &TetMesh,
    ctx: &EnergyContext,
    e: [u32; 2],
    deps: &mut Vec<u32>,
) -> Option<Move> {
    deps.clear();
    deps.extend(e);
    let ids = mesh.tets_around_edge(e[0], e[1]);
    if ids.len() < 3 {
        return None;
    }
    let old_tets: Vec<[u32; 4]> = ids.iter().map(|&id| mesh.tet(id)).collect();
    for t in &old_tets {
        for &v in t {
            note_dependency(deps, v);
        }
    }
    let ring_edges: Vec<[u32; 2]> = old_tets
        .iter()
        .map(|t| {
            let mut it = t.iter().copied().filter(|v| !e.contains(v));
            sort2(it.next().expect("ring"), it.next().expect("ring"))
        })
        .collect();
    let ring = ring_cycle(&ring_edges)?;
    let n = ring.len();
    let ext_position = if e[1] == mesh.ext || ring.contains(&mesh.ext) {
        exterior_position_for_edge(mesh, ctx.normals, e, &ring)
    } else {
        mesh.positions[mesh.ext as usize]
    };
    let position = |v: u32| {
        if v == mesh.ext {
            ext_position
        } else {
            mesh.positions[v as usize]
        }
    };
    let options = ctx.options;
    let old = set_figures(&old_tets, &position, ctx.corners);
    let fans;
    let triangulations: &[Triangulation] = match ctx.triangulations.get(n) {
        Some(list) if !list.is_empty() => list,
        _ => {
            fans = fan_triangulations(n);
            &fans
        }
    };
    // Whether each ring diagonal is an edge already (0: not looked up yet, 1: no, 2: yes).
    let mut diagonal_edge = vec![0u8; n * n];
    // Per ring triangle t (by its sorted ring indices' rank): the volume figures of its two
    // tetrahedra (a, t), (b, t), then all their figures; every triangulation sums them.
    let ring_triangles = n * (n - 1) * (n - 2) / 6;
    let mut volumes: Vec<Option<(f64, f64)>> = vec![None; ring_triangles];
    let mut parts: Vec<Option<SetFigures>> = vec![None; ring_triangles];
    let apex_tets =
        |k: [usize; 3]| e.map(|apex| sorted4([ring[k[0]], ring[k[1]], ring[k[2]], apex]));
    let mut best: Option<(f64, f64, usize, Vec<[u32; 2]>)> = None;
    for (which, triangulation) in triangulations.iter().enumerate() {
        let exists = triangulation.diagonals.iter().any(|&[i, j]| {
            let known = &mut diagonal_edge[i * n + j];
            if *known == 0 {
                *known = if mesh.has_edge(ring[i], ring[j]) {
                    2
                } else {
                    1
                };
            }
            *known == 2
        });
        if exists {
            continue;
        }
        if n == 3 && mesh.has_triangle(sorted3([ring[0], ring[1], ring[2]])) {
            continue;
        }
        // The volume test first (the sums and minimum of set_figures, same order).
        let mut volume = SetFigures::EMPTY.volume;
        let mut smallest = SetFigures::EMPTY.smallest_volume;
        for &(k, rank) in &triangulation.sorted {
            let (v, s) = *volumes[rank].get_or_insert_with(|| {
                let [ta, tb] = apex_tets(k).map(|t| tet_volume(t.map(&position)));
                (
                    SetFigures::EMPTY.volume + ta + tb,
                    SetFigures::EMPTY.smallest_volume.min(ta).min(tb),
                )
            });
            volume += v;
            smallest = smallest.min(s);
        }
        if !volumes_match(
            &old,
            &SetFigures {
                volume,
                smallest_volume: smallest,
                ..SetFigures::EMPTY
            },
            options.volume_tolerance,
        ) {
            continue;
        }
        let mut fig = SetFigures::EMPTY;
        for &(k, rank) in &triangulation.sorted {
            let part = *parts[rank]
                .get_or_insert_with(|| set_figures(&apex_tets(k), &position, ctx.corners));
            fig = fig.merge(part);
        }
        let created: Vec<[u32; 2]> = triangulation
            .diagonals
            .iter()
            .map(|&[i, j]| sort2(ring[i], ring[j]))
            .collect();
        let delta_local = fig.delta_from(&old, 0.0, options) + ctx.pair_delta(&[e], &created);
        let delta_energy =
            delta_local + options.omega_adjacency * prior_delta(mesh, options, &[e], &created);
        if best.as_ref().is_none_or(|b| delta_energy < b.0) {
            best = Some((delta_energy, delta_local, which, created));
        }
    }
    let (delta_energy, delta_local, which, created) = best?;
    let mut new = Vec::with_capacity(2 * triangulations[which].triangles.len());
    for t in &triangulations[which].triangles {
        for apex in e {
            new.push(sorted4([ring[t[0]], ring[t[1]], ring[t[2]], apex]));
        }
    }
    Some(Move {
        kind: MoveKind::EdgeRemoval(e),
        old: ids.iter().copied().zip(old_tets.iter().copied()).collect(),
        new,
        removed_edges: vec![e],
        created_edges: created,
        delta_local,
        delta_energy,
    })
}

/// Evaluates the 2→3 flip of triangle `f` (apexes d, e → tetrahedra (a,b,d,e),
/// (a,c,d,e), (b,c,d,e)). Flippable when the volumes match or an apex is the exterior.
/// ΔI carries the reference's +1 bias against creating adjacencies, waived with the pair
/// term when the created edge is an image pair.
///
/// `deps` receives the vertices the evaluation depends on, as for
/// [`evaluate_edge_removal`]: `f` and the apexes.
pub(crate) fn evaluate_triangle_flip(
    mesh: &TetMesh,
    ctx: &EnergyContext,
    f: [u32; 3],
    deps: &mut Vec<u32>,
) -> Option<Move> {
    deps.clear();
    deps.extend(f);
    let pair = mesh.triangle_tets(f)?;
    let old_tets = [mesh.tet(pair[0]), mesh.tet(pair[1])];
    let apex = |t: [u32; 4]| t.into_iter().find(|v| !f.contains(v)).expect("apex");
    let [d, e] = sort2(apex(old_tets[0]), apex(old_tets[1]));
    deps.extend([d, e]);
    if mesh.has_edge(d, e) {
        return None;
    }
    let ext = mesh.ext;
    let p = |v: u32| mesh.positions[v as usize];
    let normals = ctx.normals;
    let ext_position = if f[2] == ext {
        edge_midpoint_exterior(mesh, normals, f[0], f[1])
    } else if e == ext {
        let length =
            (distance(p(f[0]), p(f[1])) + distance(p(f[1]), p(f[2])) + distance(p(f[0]), p(f[2])))
                / 3.0;
        let mean_normal = centroid(f.map(|v| normals[v as usize]));
        add(centroid(f.map(p)), scale(mean_normal, length))
    } else {
        p(ext)
    };
    let position = |v: u32| if v == ext { ext_position } else { p(v) };
    let new = vec![
        sorted4([f[0], f[1], d, e]),
        sorted4([f[0], f[2], d, e]),
        sorted4([f[1], f[2], d, e]),
    ];
    let options = ctx.options;
    let old = set_figures(&old_tets, &position, ctx.corners);
    let fig = set_figures(&new, &position, ctx.corners);
    if e != ext && !volumes_match(&old, &fig, options.volume_tolerance) {
        return None;
    }
    let created = vec![[d, e]];
    let bias = if options.omega_pairs != 0.0 && ctx.pair_sign([d, e]) < 0.0 {
        0.0
    } else {
        1.0
    };
    let delta_local = fig.delta_from(&old, bias, options) + ctx.pair_delta(&[], &created);
    let delta_energy =
        delta_local + options.omega_adjacency * prior_delta(mesh, options, &[], &created);
    Some(Move {
        kind: MoveKind::TriangleFlip(f),
        old: vec![(pair[0], old_tets[0]), (pair[1], old_tets[1])],
        new,
        removed_edges: Vec::new(),
        created_edges: created,
        delta_local,
        delta_energy,
    })
}

/// Sorted copy of a triangle.
pub(crate) fn sorted3(mut f: [u32; 3]) -> [u32; 3] {
    f.sort_unstable();
    f
}

/// Checks the reference's rejection rules against the current complex: the move's
/// tetrahedra still exist, no created edge (or, for 3→2, the created triangle) exists
/// already, and no edge of the affected tetrahedra ends up in fewer than 3 tetrahedra.
pub(crate) fn still_valid(mesh: &TetMesh, m: &Move) -> bool {
    if !m.old.iter().all(|&(id, t)| mesh.is_live(id, t)) {
        return false;
    }
    if m.created_edges.iter().any(|d| mesh.has_edge(d[0], d[1])) {
        return false;
    }
    if let MoveKind::EdgeRemoval(_) = m.kind {
        if m.new.len() == 2 {
            let f = [m.new[0], m.new[1]];
            let common: Vec<u32> = f[0].into_iter().filter(|v| f[1].contains(v)).collect();
            if common.len() == 3 && mesh.has_triangle([common[0], common[1], common[2]]) {
                return false;
            }
        }
    }
    // The change of each edge's tetrahedron count, by edge key.
    let mut change: Vec<(u64, i64)> = Vec::with_capacity(32);
    let mut note = |key: u64, d: i64| {
        if let Some(c) = change.iter_mut().find(|c| c.0 == key) {
            c.1 += d;
        } else {
            change.push((key, d));
        }
    };
    for (_, t) in &m.old {
        edges(*t).into_iter().for_each(|e| note(edge_key(e), -1));
    }
    for t in &m.new {
        edges(*t).into_iter().for_each(|e| note(edge_key(e), 1));
    }
    change.iter().all(|&(key, d)| {
        let after = i64::from(mesh.edge_tet_count_by_key(key)) + d;
        after == 0 || after >= 3
    }) && inner_geometry_ok(mesh, m)
}

/// Exact local non-overlap of the inner tetrahedra a move creates: each is non-flat, and
/// across each of its faces the tetrahedron on the other side (a new one or a surviving
/// inner one) has its apex strictly on the other side (exact `orient3d`). This guards the
/// moves whose validity the volume test only estimates (those involving the exterior's
/// virtual position).
pub(crate) fn inner_geometry_ok(mesh: &TetMesh, m: &Move) -> bool {
    let ext = mesh.ext;
    let p = |v: u32| mesh.positions[v as usize];
    let side = |f: [u32; 3], apex: u32| orient3d(p(f[0]), p(f[1]), p(f[2]), p(apex)).signum();
    let removed = |id: u32| m.old.iter().any(|&(old, _)| old == id);
    for (i, &t) in m.new.iter().enumerate() {
        if t[3] == ext {
            continue;
        }
        for (k, f) in faces(t).into_iter().enumerate() {
            let here = side(f, t[k]);
            if here == 0.0 {
                return false;
            }
            let other_new = m
                .new
                .iter()
                .enumerate()
                .filter(|&(j, u)| j != i && f.iter().all(|v| u.contains(v)))
                .map(|(_, u)| *u);
            let other_old = mesh
                .tets_on_triangle(f)
                .filter(|&id| !removed(id))
                .map(|id| mesh.tet(id));
            for u in other_new.chain(other_old) {
                let apex = u.into_iter().find(|v| !f.contains(v)).expect("apex");
                if apex != ext && side(f, apex) == here {
                    return false;
                }
            }
        }
    }
    true
}

/// Edges of the tetrahedra a move creates (the edge pass skips them afterwards).
pub(crate) fn touched_edges(m: &Move) -> impl Iterator<Item = [u32; 2]> + '_ {
    m.new.iter().flat_map(|t| edges(*t))
}

/// Faces of the tetrahedra a move creates (the triangle pass skips them afterwards).
pub(crate) fn touched_triangles(m: &Move) -> impl Iterator<Item = [u32; 3]> + '_ {
    m.new.iter().flat_map(|t| faces(*t))
}

/// Signed-volume helper kept for tests: the volume of a set of tetrahedra.
#[cfg(test)]
pub(crate) fn total_volume(positions: &[Vec3], tets: &[[u32; 4]]) -> f64 {
    tets.iter()
        .map(|t| {
            let p = t.map(|v| positions[v as usize]);
            tetra_signed_volume(p[0], p[1], p[2], p[3]).abs()
        })
        .sum()
}
