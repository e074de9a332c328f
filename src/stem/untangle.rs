//! Untangling: removing the intersecting triangle pairs a tissue mesh comes with (DRACO's
//! dual leaves some where its cells are cut by the image border or its adjacency is
//! wrong). Two tools, both local to the tangled walls and both kept only when they leave
//! fewer intersecting pairs than they found:
//! - [`relax_tangled_walls`]: the walls of the intersecting triangles (and, at higher
//!   levels, every wall of their cells) are rebuilt as harmonic (Tutte) surfaces of their
//!   junction lines: junction-line vertices evenly between the line's ends, wall vertices
//!   at the mean of their neighbours, iterated to convergence with the rest of the mesh
//!   fixed. A wall whose boundary is a plane convex polygon is then embedded (Tutte's
//!   theorem), and the walls of a cell become the spanning surfaces of its junction
//!   skeleton, which the folds of a tangle do not survive. The corners go to their image
//!   corners, unless no relaxation removes a pair that way: then the tangled walls'
//!   corners, and if need be every moving corner, are freed (a fold pinned by image
//!   corners lying out of order, where five cells meet); no cell may turn inside out.
//!   The Jacobi iterations stop once converged ([`RELAX_TOLERANCE`]); the scopes of a round
//!   are relaxed in parallel, each on its own copy of the mesh, and compared in order.
//! - [`untangle`]: vertex by vertex towards the mean of their neighbours and their image
//!   target, a few steps at a time, the moves guarded outside the tangled region.

use rayon::prelude::*;
use std::time::Instant;

use super::forces::AttachTargets;
use super::guard::{apply_moves, apply_moves_within};
use super::skeleton::{Skeleton, VertexKind};
use crate::Result;
use crate::geometry::vec::{Vec3, add, distance, dot, scale, sub, triangle_cross};
use crate::mesh::intersections::crossings_involving;
use crate::mesh::properties::signed_cell_volume;
use crate::mesh::topology::EXTERIOR_INDEX;
use crate::mesh::{TissueMesh, Topology};
use crate::progress::Progress;

/// Counts and seconds of an untangling stage.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UntangleReport {
    /// Intersecting triangle pairs before.
    pub crossings_before: usize,
    /// Intersecting triangle pairs after.
    pub crossings_after: usize,
    /// Rounds run.
    pub rounds: usize,
    /// Pairs removed by the relaxation of tangled walls.
    pub relaxed: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Most Jacobi iterations of the harmonic relaxation (the tangled walls of a fine mesh are
/// a few tens of edges across: enough for the residual to fall below a hundredth of an
/// edge).
pub const RELAX_ITERATIONS: usize = 400;

/// The relaxation stops early once no vertex moved more than this (µm) in an iteration:
/// converged to rounding (the walls of a tangle converge in 100–200 iterations), so the
/// result is that of all [`RELAX_ITERATIONS`] up to a few 1e-9 µm.
pub const RELAX_TOLERANCE: f64 = 1e-9;

/// A wall's key: its two cell labels, ascending.
pub(crate) fn wall_key([a, b]: [u32; 2]) -> [u32; 2] {
    if a < b { [a, b] } else { [b, a] }
}

/// The walls (sorted label pairs) of the triangles in `pairs`; at `level` ≥ 1, every wall
/// of the cells (not the exterior) those walls separate, grown `level` times.
fn tangled_walls(mesh: &TissueMesh, pairs: &[[u32; 2]], level: usize) -> Vec<[u32; 2]> {
    let mut walls: Vec<[u32; 2]> = pairs
        .iter()
        .flatten()
        .map(|&t| wall_key(mesh.triangle_cells[t as usize]))
        .collect();
    walls.sort_unstable();
    walls.dedup();
    for _ in 0..level {
        let mut cells: Vec<u32> = walls.iter().flatten().copied().collect();
        cells.retain(|&c| c != mesh.exterior);
        cells.sort_unstable();
        cells.dedup();
        walls.extend(
            mesh.triangle_cells
                .iter()
                .filter(|p| p.iter().any(|c| cells.binary_search(c).is_ok()))
                .map(|&p| wall_key(p)),
        );
        walls.sort_unstable();
        walls.dedup();
    }
    walls
}

/// Which vertices a relaxation moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RelaxScope {
    /// 0: the walls of the intersecting triangles; 1: every wall of their cells; 2: of
    /// their neighbours' cells too; …
    pub level: usize,
    /// The corners inside those walls move too (to their image corner when they have one,
    /// else to the mean of their junction-line neighbours).
    pub corners_move: bool,
    /// With `corners_move`: which corners go to the mean of their junction-line
    /// neighbours even when they have an image corner (the others go to theirs). Where
    /// several image corners lie within a voxel or two of each other (five cells or more
    /// around a point, often on the image box) their positions can be out of the order the
    /// mesh's junction lines need, and pinning them there keeps the fold.
    pub corners_free: FreedCorners,
    /// The vertices those walls share with other walls move too (the other walls then
    /// deform around them); otherwise only the vertices all of whose triangles belong to
    /// those walls move, and nothing outside them changes shape.
    pub open: bool,
}

/// The corners a relaxation frees from their image corners ([`RelaxScope::corners_free`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FreedCorners {
    /// None: every moving corner with an image corner is put there.
    None,
    /// The corners of the intersecting triangles' own walls.
    Tangled,
    /// Every moving corner.
    All,
}

impl RelaxScope {
    /// Every scope up to `levels` levels whose corners stay at their image corners,
    /// narrowest first.
    pub fn all(levels: usize) -> Vec<RelaxScope> {
        Self::scopes(
            levels,
            &[(false, FreedCorners::None), (true, FreedCorners::None)],
        )
    }

    /// Every scope up to `levels` levels that frees the corners `which`
    /// ([`RelaxScope::corners_free`]), narrowest first: the fallbacks when no scope of
    /// [`RelaxScope::all`] removes a pair.
    pub fn corners_free(levels: usize, which: FreedCorners) -> Vec<RelaxScope> {
        Self::scopes(levels, &[(true, which)])
    }

    fn scopes(levels: usize, corner_modes: &[(bool, FreedCorners)]) -> Vec<RelaxScope> {
        let mut out = Vec::new();
        for level in 0..levels {
            for open in [false, true] {
                for &(corners_move, corners_free) in corner_modes {
                    out.push(RelaxScope {
                        level,
                        corners_move,
                        corners_free,
                        open,
                    });
                }
            }
        }
        out
    }
}

/// The vertices the relaxation of `walls` moves in `scope`.
fn relaxed_vertices(
    mesh: &TissueMesh,
    topo: &Topology,
    skeleton: &Skeleton,
    walls: &[[u32; 2]],
    scope: RelaxScope,
) -> Vec<u32> {
    let in_walls: Vec<bool> = mesh
        .triangle_cells
        .iter()
        .map(|&p| walls.binary_search(&wall_key(p)).is_ok())
        .collect();
    (0..mesh.vertices.len() as u32)
        .filter(|&v| {
            let tris = topo.vertex_triangles.row(v as usize);
            let inside = |t: &u32| in_walls[*t as usize];
            (scope.corners_move || skeleton.kind(v as usize) != VertexKind::Corner)
                && !tris.is_empty()
                && if scope.open {
                    tris.iter().any(inside)
                } else {
                    tris.iter().all(inside)
                }
        })
        .collect()
}

/// A relaxation of tangled walls: the new positions of the vertices it moves and the
/// intersecting pairs the mesh would have with them.
#[derive(Debug, Clone)]
pub struct Relaxation {
    /// (vertex, new position), by vertex.
    pub moves: Vec<(u32, Vec3)>,
    /// The intersecting pairs after the moves, sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Jacobi iterations run (fewer than asked when it converged first).
    pub iterations: usize,
}

/// The connectivity a relaxation needs: the mesh's topology and skeleton (they do not
/// depend on the vertex positions, so one serves every relaxation of the same mesh).
pub struct Connectivity {
    /// The mesh topology.
    pub topo: Topology,
    /// The vertex kinds and junction-line neighbours.
    pub skeleton: Skeleton,
}

impl Connectivity {
    /// The connectivity of `mesh`.
    pub fn of(mesh: &TissueMesh) -> Connectivity {
        let topo = mesh.topology();
        let skeleton = Skeleton::new(mesh, &topo, None);
        Connectivity { topo, skeleton }
    }
}

/// The relaxation of the tangled walls of `mesh` (see the module documentation; `links`
/// its connectivity) around the intersecting triangles of `tolerated` (the mesh's current
/// pairs) in `scope`; the moving corners that have an image position in `corners` (sorted
/// by vertex) are put there. `None` when nothing would move or a triangle would lose its
/// area. The mesh is left as it was.
pub fn relaxation(
    mesh: &mut TissueMesh,
    links: &Connectivity,
    tolerated: &[[u32; 2]],
    corners: &[(u32, Vec3)],
    scope: RelaxScope,
    iterations: usize,
) -> Option<Relaxation> {
    if tolerated.is_empty() {
        return None;
    }
    let (topo, skeleton) = (&links.topo, &links.skeleton);
    let walls = tangled_walls(mesh, tolerated, scope.level);
    let moving = relaxed_vertices(mesh, topo, skeleton, &walls, scope);
    if moving.is_empty() {
        return None;
    }
    let before: Vec<Vec3> = moving.iter().map(|&v| mesh.vertices[v as usize]).collect();
    let mut touched: Vec<u32> = moving
        .iter()
        .flat_map(|&v| topo.vertex_triangles.row(v as usize).iter().copied())
        .collect();
    touched.sort_unstable();
    touched.dedup();
    // Corners with an image position go there and stay (freed: except those of the
    // intersecting triangles' own walls).
    let mut free = moving.clone();
    let freed: Vec<(u32, Vec3)>;
    let pinned = match scope.corners_free {
        FreedCorners::None => corners,
        FreedCorners::All => &[][..],
        FreedCorners::Tangled => {
            // The vertices of the intersecting triangles' own walls (sorted).
            let own_walls = RelaxScope {
                level: 0,
                corners_move: true,
                corners_free: FreedCorners::All,
                open: true,
            };
            let tangled = tangled_walls(mesh, tolerated, 0);
            let own = relaxed_vertices(mesh, topo, skeleton, &tangled, own_walls);
            freed = corners
                .iter()
                .filter(|c| own.binary_search(&c.0).is_err())
                .copied()
                .collect();
            &freed[..]
        }
    };
    free.retain(|&v| match pinned.binary_search_by_key(&v, |c| c.0) {
        Ok(i) => {
            mesh.vertices[v as usize] = pinned[i].1;
            false
        }
        Err(_) => true,
    });
    let mut iterations_run = 0;
    for _ in 0..iterations {
        iterations_run += 1;
        // Jacobi: every vertex from the previous positions, so in parallel and the same
        // at any thread count.
        let next: Vec<Vec3> = free
            .par_iter()
            .with_min_len(256)
            .map(|&v| {
                let v = v as usize;
                let nbrs = match skeleton.kind(v) {
                    VertexKind::Junction => skeleton.line_neighbors.row(v),
                    VertexKind::Corner => skeleton.junction_neighbors.row(v),
                    VertexKind::Wall => topo.vertex_neighbors.row(v),
                };
                let sum = nbrs
                    .iter()
                    .fold([0.0; 3], |s, &j| add(s, mesh.vertices[j as usize]));
                scale(sum, 1.0 / nbrs.len().max(1) as f64)
            })
            .collect();
        let mut largest_step: f64 = 0.0;
        for (&v, x) in free.iter().zip(next) {
            let x0 = &mut mesh.vertices[v as usize];
            largest_step = largest_step.max(distance(*x0, x));
            *x0 = x;
        }
        if largest_step <= RELAX_TOLERANCE {
            break;
        }
    }
    let result = (!flattened(mesh, &touched) && !inverted(mesh, topo, &touched)).then(|| {
        let mut pairs: Vec<[u32; 2]> = tolerated
            .iter()
            .filter(|p| p.iter().all(|t| touched.binary_search(t).is_err()))
            .copied()
            .collect();
        pairs.extend(crossings_involving(mesh, &touched));
        pairs.sort_unstable();
        pairs.dedup();
        Relaxation {
            moves: moving
                .iter()
                .map(|&v| (v, mesh.vertices[v as usize]))
                .collect(),
            pairs,
            iterations: iterations_run,
        }
    });
    for (&v, x) in moving.iter().zip(before) {
        mesh.vertices[v as usize] = x;
    }
    result
}

/// Relaxes the tangled walls of `mesh` while that removes intersecting pairs: each round
/// tries every scope of [`RelaxScope::all`] below `levels` levels and keeps the candidate
/// that leaves the fewest pairs (the first of equals), if it leaves fewer than `tolerated`
/// (the current pairs, sorted, updated); when none does and `free_corners`, the scopes of
/// [`RelaxScope::corners_free`] are tried the same way: those freeing the corners of the
/// tangled walls first, those freeing every moving corner when they remove nothing; if
/// pairs are left, again from the start with both compared in each round (the tangled
/// walls' first on a tie), and the better of the two runs is kept. A candidate that turns
/// a cell inside out is not kept. Returns the number of pairs removed.
pub fn relax_tangled_walls(
    mesh: &mut TissueMesh,
    links: &Connectivity,
    tolerated: &mut Vec<[u32; 2]>,
    corners: &[(u32, Vec3)],
    levels: usize,
    iterations: usize,
    free_corners: bool,
) -> usize {
    let start = tolerated.len();
    if start == 0 {
        return 0;
    }
    let relax =
        |mesh: &mut TissueMesh, tolerated: &mut Vec<[u32; 2]>, fallbacks: &[&[FreedCorners]]| {
            relax_rounds(
                mesh, links, tolerated, corners, levels, iterations, fallbacks,
            )
        };
    if !free_corners {
        relax(mesh, tolerated, &[]);
        return start - tolerated.len();
    }
    // The tangled walls' corners freed first, every corner when that is stuck; when pairs
    // are left, again from the start with both freeings compared in every round (the
    // first path's rounds can end in a fold the second would not have made).
    let (initial, initial_pairs) = (mesh.vertices.clone(), tolerated.clone());
    use FreedCorners::{All, Tangled};
    relax(mesh, tolerated, &[&[Tangled], &[All]]);
    if !tolerated.is_empty() {
        let (first, first_pairs) = (
            std::mem::replace(&mut mesh.vertices, initial),
            tolerated.clone(),
        );
        *tolerated = initial_pairs;
        relax(mesh, tolerated, &[&[Tangled, All]]);
        if tolerated.len() >= first_pairs.len() {
            mesh.vertices = first;
            *tolerated = first_pairs;
        }
    }
    start - tolerated.len()
}

/// The rounds of [`relax_tangled_walls`]: each keeps the best relaxation of the pinned
/// scopes, or, when none removes a pair, of the first of `fallbacks` (sets of freed-corner
/// scopes, in order) that does.
fn relax_rounds(
    mesh: &mut TissueMesh,
    links: &Connectivity,
    tolerated: &mut Vec<[u32; 2]>,
    corners: &[(u32, Vec3)],
    levels: usize,
    iterations: usize,
    fallbacks: &[&[FreedCorners]],
) {
    // The scopes are relaxed in parallel, each on its own copy of the mesh, and compared in
    // scope order: the same choice at any thread count.
    let best_of = |mesh: &TissueMesh, scopes: Vec<RelaxScope>, pairs: &[[u32; 2]]| {
        let candidates: Vec<Option<Relaxation>> = scopes
            .into_par_iter()
            .map(|scope| {
                let mut copy = mesh.clone();
                relaxation(&mut copy, links, pairs, corners, scope, iterations)
            })
            .collect();
        let mut best: Option<Relaxation> = None;
        for r in candidates.into_iter().flatten() {
            if r.pairs.len() < best.as_ref().map_or(pairs.len(), |b| b.pairs.len()) {
                best = Some(r);
            }
        }
        best
    };
    while !tolerated.is_empty() {
        let mut best = best_of(mesh, RelaxScope::all(levels), tolerated);
        for modes in fallbacks {
            if best.is_some() {
                break;
            }
            let scopes = modes
                .iter()
                .flat_map(|&which| RelaxScope::corners_free(levels, which))
                .collect();
            best = best_of(mesh, scopes, tolerated);
        }
        let Some(best) = best else {
            break;
        };
        for (v, x) in best.moves {
            mesh.vertices[v as usize] = x;
        }
        *tolerated = best.pairs;
    }
}

/// Whether a cell (not the exterior) with a triangle in `triangles` encloses no positive
/// volume: a relaxation that frees a small cell's corners can turn it inside out without
/// any intersecting pair.
fn inverted(mesh: &TissueMesh, topo: &Topology, triangles: &[u32]) -> bool {
    let mut cells: Vec<u32> = triangles
        .iter()
        .flat_map(|&t| topo.triangle_cell_indices[t as usize])
        .filter(|&c| c != EXTERIOR_INDEX)
        .collect();
    cells.sort_unstable();
    cells.dedup();
    cells.iter().any(|&c| {
        let label = topo.cell_labels[c as usize];
        signed_cell_volume(mesh, label, topo.cell_triangles.row(c as usize)) <= 0.0
    })
}

/// Whether one of `triangles` has (numerically) no area.
fn flattened(mesh: &TissueMesh, triangles: &[u32]) -> bool {
    triangles.iter().any(|&t| {
        let [a, b, c] = mesh.triangles[t as usize].map(|v| mesh.vertices[v as usize]);
        let (u, w) = (sub(b, a), sub(c, a));
        let n = triangle_cross(a, b, c);
        let scale2 = dot(u, u).max(dot(w, w));
        dot(n, n) <= 1e-20 * scale2 * scale2
    })
}

/// The vertices of the intersecting pairs' triangles, grown by `rings` rings.
fn tangled_region(
    mesh: &TissueMesh,
    topo: &crate::mesh::Topology,
    pairs: &[[u32; 2]],
    rings: usize,
) -> Vec<u32> {
    let mut region: Vec<u32> = pairs
        .iter()
        .flatten()
        .flat_map(|&t| mesh.triangles[t as usize])
        .collect();
    region.sort_unstable();
    region.dedup();
    for _ in 0..rings {
        let grown: Vec<u32> = region
            .iter()
            .flat_map(|&v| topo.vertex_neighbors.row(v as usize).iter().copied())
            .collect();
        region.extend(grown);
        region.sort_unstable();
        region.dedup();
    }
    region
}

/// Local untangling: the vertices around intersecting pairs move towards the mean of their
/// smoothing neighbours and their image target (wall or junction boundary of their labels,
/// image corner position for corners); the region grows by a ring every other round. The
/// triangles of the region may cross each other on the way (their pairs are tolerated while
/// they rearrange), never a triangle outside it, so each round can only shrink the tangle's
/// reach: the image boundaries the vertices are pulled to do not cross. `targets`: the
/// image targets with the distance within which they pull (µm).
pub fn untangle(
    mesh: &mut TissueMesh,
    links: &Connectivity,
    tolerated: &mut Vec<[u32; 2]>,
    targets: Option<(&dyn AttachTargets, f64)>,
    corners: &[(u32, Vec3)],
    rounds: usize,
    progress: &Progress,
) -> Result<UntangleReport> {
    let start = Instant::now();
    let mut report = UntangleReport {
        crossings_before: tolerated.len(),
        ..UntangleReport::default()
    };
    let (topo, skeleton) = (&links.topo, &links.skeleton);
    let mut step = 0.7;
    let mut rings = 1;
    for round in 0..rounds {
        if tolerated.is_empty() {
            break;
        }
        progress.report("stem untangle", round as f64 / rounds as f64)?;
        let region = tangled_region(mesh, topo, tolerated, rings);
        let mut free = vec![false; mesh.triangles.len()];
        for &v in &region {
            for &t in topo.vertex_triangles.row(v as usize) {
                free[t as usize] = true;
            }
        }
        let mut proposed = mesh.vertices.clone();
        for &v in &region {
            let v = v as usize;
            let x = mesh.vertices[v];
            let nbrs: &[u32] = match skeleton.kind(v) {
                VertexKind::Wall => topo.vertex_neighbors.row(v),
                VertexKind::Junction => skeleton.line_neighbors.row(v),
                VertexKind::Corner => {
                    // To its image corner when it has one, else to the mean of its
                    // neighbours: the corners of a coarse mesh are most of its vertices.
                    match corners.binary_search_by_key(&(v as u32), |c| c.0) {
                        Ok(i) => {
                            proposed[v] = add(x, scale(sub(corners[i].1, x), step));
                            continue;
                        }
                        Err(_) => topo.vertex_neighbors.row(v),
                    }
                }
            };
            if nbrs.is_empty() {
                continue;
            }
            let mean = scale(
                nbrs.iter()
                    .fold([0.0; 3], |s, &j| add(s, mesh.vertices[j as usize])),
                1.0 / nbrs.len() as f64,
            );
            let labels = topo.vertex_labels.row(v);
            let target = targets.and_then(|(t, reach)| match *labels {
                [a, b] => t.wall([a, b], x, reach),
                [a, b, c] => t.junction([a, b, c], x, reach),
                _ => None,
            });
            let goal = match target {
                Some(p) => scale(add(mean, p), 0.5),
                None => mean,
            };
            proposed[v] = add(x, scale(sub(goal, x), step));
        }
        // The region may rearrange freely, but a round that leaves more intersecting
        // pairs than it found is undone and tried again with every move guarded (which
        // never adds a pair); then the next round takes a shorter step, a wider region.
        let (before, pairs_before) = (mesh.vertices.clone(), tolerated.clone());
        apply_moves_within(mesh, &topo.vertex_triangles, &proposed, tolerated, &free);
        if tolerated.len() > pairs_before.len() {
            mesh.vertices = before;
            *tolerated = pairs_before.clone();
            apply_moves(mesh, &topo.vertex_triangles, &proposed, tolerated);
        }
        if tolerated.len() >= pairs_before.len() {
            step = if step < 0.1 { 0.7 } else { step * 0.5 };
            rings += 1;
        }
        report.rounds += 1;
    }
    report.crossings_after = tolerated.len();
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_meshes::two_cubes;
    use crate::stem::split::split_triangles;

    /// The shared wall x = 1 of two cubes, split twice: interior vertices of its own.
    fn cubes_with_bent_wall() -> (TissueMesh, u32) {
        let mut mesh = split_triangles(&split_triangles(&two_cubes()));
        let topo = mesh.topology();
        let interior = (0..mesh.vertices.len() as u32)
            .find(|&v| {
                let tris = topo.vertex_triangles.row(v as usize);
                !tris.is_empty()
                    && tris
                        .iter()
                        .all(|&t| wall_key(mesh.triangle_cells[t as usize]) == [2, 3])
            })
            .expect("the shared wall has an interior vertex");
        mesh.vertices[interior as usize][0] += 0.3;
        (mesh, interior)
    }

    #[test]
    fn the_relaxation_converges_to_the_harmonic_wall_before_its_last_iteration() {
        let (mut mesh, bent) = cubes_with_bent_wall();
        let links = Connectivity::of(&mesh);
        // Two triangles of the bent wall stand for a tangle there (the relaxation only
        // reads their walls).
        let wall: Vec<u32> = links.topo.vertex_triangles.row(bent as usize)[..2].to_vec();
        let scope = RelaxScope {
            level: 0,
            corners_move: false,
            corners_free: FreedCorners::None,
            open: false,
        };
        let early = relaxation(&mut mesh, &links, &[[wall[0], wall[1]]], &[], scope, 400)
            .expect("the wall relaxes");
        let late = relaxation(
            &mut mesh,
            &links,
            &[[wall[0], wall[1]]],
            &[],
            scope,
            100_000,
        )
        .expect("the wall relaxes");
        // Converged: the wall is the plane x = 1 again, each vertex at the mean of its
        // neighbours, and more iterations change nothing beyond the tolerance.
        assert!(!early.moves.is_empty());
        assert!(early.iterations < 400, "{} iterations", early.iterations);
        assert_eq!(early.iterations, late.iterations);
        for (&(v, x), &(w, y)) in early.moves.iter().zip(&late.moves) {
            assert_eq!(v, w);
            assert!((x[0] - 1.0).abs() < 1e-7, "vertex {v} at x = {}", x[0]);
            assert!(distance(x, y) < 1e-6, "vertex {v}: {x:?} vs {y:?}");
        }
        // The mesh itself is left as it was.
        assert!((mesh.vertices[bent as usize][0] - 1.3).abs() < 1e-12);
    }
}
