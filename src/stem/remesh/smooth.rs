//! Tangential smoothing as one bulk step: every wall and line vertex moves at once towards
//! its target (Jacobi), then the step is checked as a whole and cut back where it fails.
//!
//! 1. Each movable vertex (not a corner, target farther than the minimum move) takes its
//!    full step; a triangle that would degenerate or turn by more than the limit halves
//!    the steps of its moving vertices, twice, then sends them back.
//! 2. The grid is rebuilt with the new boxes and every triangle that moved is checked
//!    against its neighbours ([`check::crossing_pairs`]); a pair that intersects now but
//!    did not before the step (same triangles, old positions) sends the moving vertices
//!    of both triangles back. The triangles around those vertices are checked again,
//!    until no new pair is left (at worst every vertex back where it was).
//!
//! So a step never adds a crossing pair nor folds a triangle, like the checked moves of
//! [`super::ops`], at the cost of one bulk check instead of one check per vertex.

use rayon::prelude::*;

use crate::geometry::vec::{Vec3, add, norm, normalize, scale, sub, triangle_cross};

use super::batch::Tally;
use super::check;
use super::grid::{Box3, Grid, bounding_box};
use super::ops::{Params, smoothing_target};
use super::work::{Kind, Work};

/// How far each vertex goes along its step: 1, 1/2, 1/4, or 0 (back).
const STEPS: [f64; 4] = [1.0, 0.5, 0.25, 0.0];

/// One bulk smoothing step (see the module documentation).
pub(crate) fn smooth_step(work: &mut Work, grid: &mut Grid, p: &Params) -> Tally {
    let mut tally = Tally::default();
    let old = work.pos.clone();
    let targets: Vec<Vec3> = (0..work.pos.len() as u32)
        .into_par_iter()
        .map(|v| {
            let movable = work.valive[v as usize] && work.kind[v as usize] != Kind::Corner;
            let t = if movable {
                smoothing_target(work, v)
            } else {
                old[v as usize]
            };
            if norm(sub(t, old[v as usize])) > p.min_move {
                t
            } else {
                old[v as usize]
            }
        })
        .collect();
    // level[v]: index into STEPS; vertices that do not move stay at the last level.
    let mut level: Vec<u8> = (0..work.pos.len())
        .map(|v| if targets[v] != old[v] { 0 } else { 3 })
        .collect();
    let references: Vec<Vec3> = (0..work.tris.len() as u32)
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = work.points(t);
            normalize(triangle_cross(a, b, c))
        })
        .collect();
    let place = |level: &[u8], v: usize| {
        let s = STEPS[level[v] as usize];
        add(old[v], scale(sub(targets[v], old[v]), s))
    };
    // 1. Shapes: only the triangles around vertices whose step changed are checked again.
    let movable = |t: u32, level: &[u8]| {
        work.talive[t as usize] && work.tris[t as usize].iter().any(|&v| level[v as usize] < 3)
    };
    let mut suspects: Vec<u32> = (0..work.tris.len() as u32)
        .into_par_iter()
        .filter(|&t| movable(t, &level))
        .collect();
    for _ in 0..3 {
        let bad = bad_shapes(work, &suspects, &level, &place, &references, p);
        if bad.is_empty() {
            suspects.clear();
            break;
        }
        let mut bumped: Vec<u32> = Vec::new();
        for t in bad {
            for v in work.tris[t as usize] {
                if level[v as usize] < 3 {
                    level[v as usize] += 1;
                    bumped.push(v);
                }
            }
        }
        suspects = around(work, &bumped);
        suspects.retain(|&t| movable(t, &level));
    }
    for t in bad_shapes(work, &suspects, &level, &place, &references, p) {
        for v in work.tris[t as usize] {
            level[v as usize] = 3;
        }
    }
    work.pos = (0..old.len())
        .into_par_iter()
        .map(|v| place(&level, v))
        .collect();
    tally.refused[1] = (0..old.len())
        .filter(|&v| level[v] == 3 && targets[v] != old[v])
        .count();
    // 2. Crossings.
    rebuild(work, grid);
    let mut changed = moved_triangles(work, &level);
    let mut crossing_back = 0;
    let mut first = true;
    while !changed.is_empty() {
        let mut is_changed = vec![false; work.tris.len()];
        for &t in &changed {
            is_changed[t as usize] = true;
        }
        let pairs = if first {
            check::crossing_pairs_bulk(work, grid, &is_changed)
        } else {
            check::crossing_pairs(work, grid, &changed, &is_changed)
        };
        first = false;
        let new_pairs: Vec<[u32; 2]> = pairs
            .into_par_iter()
            .filter(|&[t, u]| !check::pair_intersects(work, &old, t, u))
            .collect();
        if new_pairs.is_empty() {
            break;
        }
        let mut back: Vec<u32> = Vec::new();
        for [t, u] in new_pairs {
            for v in work.tris[t as usize]
                .into_iter()
                .chain(work.tris[u as usize])
            {
                if level[v as usize] < 3 {
                    level[v as usize] = 3;
                    back.push(v);
                }
            }
        }
        crossing_back += back.len();
        changed = send_back(work, grid, &old, &back);
    }
    tally.refused[2] = crossing_back;
    tally.applied = level.iter().filter(|&&l| l < 3).count();
    tally.rounds = 1;
    tally
}

/// The triangles of `suspects` that degenerate or turn too far with their vertices at
/// `place(level, v)`.
fn bad_shapes(
    work: &Work,
    suspects: &[u32],
    level: &[u8],
    place: &(impl Fn(&[u8], usize) -> Vec3 + Sync),
    references: &[Vec3],
    p: &Params,
) -> Vec<u32> {
    suspects
        .par_iter()
        .copied()
        .filter(|&t| {
            let tri = work.tris[t as usize];
            let points = tri.map(|v| place(level, v as usize));
            !check::shape_ok(&points, &references[t as usize], &p.limits)
        })
        .collect()
}

/// The live triangles at the vertices `vs`, ascending, once each.
fn around(work: &Work, vs: &[u32]) -> Vec<u32> {
    let mut out: Vec<u32> = vs
        .iter()
        .flat_map(|&v| work.vtris[v as usize].iter().copied())
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// The live triangles with a vertex that moved (level below 3).
fn moved_triangles(work: &Work, level: &[u8]) -> Vec<u32> {
    (0..work.tris.len() as u32)
        .into_par_iter()
        .filter(|&t| {
            work.talive[t as usize] && work.tris[t as usize].iter().any(|&v| level[v as usize] < 3)
        })
        .collect()
}

/// Registers every live triangle with its current box.
fn rebuild(work: &Work, grid: &mut Grid) {
    let boxes: Vec<Option<Box3>> = (0..work.tris.len() as u32)
        .into_par_iter()
        .map(|t| work.talive[t as usize].then(|| bounding_box(work.points(t))))
        .collect();
    grid.rebuild(&boxes);
}

/// Puts the vertices `back` at their old positions; returns the live triangles around
/// them (sorted), whose boxes the grid now has.
fn send_back(work: &mut Work, grid: &mut Grid, old: &[Vec3], back: &[u32]) -> Vec<u32> {
    let mut around: Vec<u32> = Vec::new();
    for &v in back {
        work.pos[v as usize] = old[v as usize];
        around.extend_from_slice(&work.vtris[v as usize]);
    }
    around.sort_unstable();
    around.dedup();
    for &t in &around {
        grid.update(t, bounding_box(work.points(t)));
    }
    around
}
