//! Isotropic remeshing of the non-manifold tissue mesh to a target edge length L
//! (Botsch & Kobbelt 2004, as CGAL's `isotropic_remeshing`, generalised to the tissue's
//! walls and junctions after Zilske, Lamecker & Zachow 2008).
//!
//! Each iteration runs four stages:
//! 1. split every edge longer than 4/3 L at its midpoint (longest first);
//! 2. collapse every edge shorter than 4/5 L (shortest first);
//! 3. flip wall edges while it lowers the [`FlipEnergy`] (valence deviation from the
//!    wall-aware targets first, then triangle shape);
//! 4. tangential smoothing: wall vertices towards the area-weighted centroid of their
//!    triangles within their tangent plane, line vertices along their line towards the
//!    middle of their two line neighbours.
//!
//! The feature skeleton ([`work`]: junction edges, non-manifold edges and creases sharper
//! than the feature angle) is remeshed as curves: its edges are split and collapsed only
//! along it, its vertices move only along it, and its corners (skeleton corners, the
//! caller's fixed vertices, line ends and sharp turns) never move and are never removed.
//! So junction edges stay junction edges, junction lines join the same corners, every
//! triangle keeps its two labels (walls stay between the same two cells, and no wall loses
//! its last triangle), and every collapse satisfies the link condition (no cell loses its
//! closure). Every operation is checked locally ([`check`]): no degenerate or folded
//! triangle and no new crossing pair by the exact predicates of
//! [`crate::mesh::intersections`]; a mesh without crossings stays without.
//!
//! Parallelism ([`batch`]): the split, collapse and flip stages run rounds of candidates
//! coloured by the grid cells they claim; one colour is evaluated in parallel (rayon) and
//! applied sequentially. The smoothing moves every vertex at once and checks the step in
//! bulk ([`smooth`]). The result is bit-identical at any thread count.
//!
//! Fixed vertices: the output's fixed flags and the input index of every output vertex are
//! returned in the [`RemeshReport`] (`fixed`, `input_vertex`); vertices are renumbered
//! (the surviving input vertices first, in their input order, then the new ones).
//!
//! Not done: projection back onto the input surface. Splits and collapses to the midpoint
//! stay on the input's piecewise-linear surface or its chords; tangential smoothing moves in
//! the tangent plane, so curved walls lose a little volume (measured in the tests: below
//! 0.5 % on an icosphere), flat walls and feature lines keep their shape exactly up to
//! rounding.

mod batch;
mod check;
mod grid;
mod ops;
mod smooth;
#[cfg(test)]
mod tests;
pub(crate) mod work;

use std::time::Instant;

use rayon::prelude::*;

use crate::geometry::vec::{distance, norm, triangle_cross};
use crate::mesh::TissueMesh;
use crate::stem::flip::FlipEnergy;
use crate::{Error, ErrorKind, Result};

use batch::{Stage, Tally};
use check::Limits;
use grid::{Grid, bounding_box};
use ops::Params;
use work::{Kind, Work};

pub(crate) use batch::Tally as StageTally;

/// Options of [`remesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct RemeshOptions {
    /// Target edge length L (µm); see [`target_edge_length`]. Must be positive and finite.
    pub target_edge_length: f64,
    /// Number of split / collapse / flip / smooth iterations (default 5).
    pub iterations: usize,
    /// Two triangles of one wall meeting at an angle between their normals above this
    /// (degrees) make a crease, kept as a feature line (default 60°; 180 for none).
    pub feature_angle_deg: f64,
    /// Largest normal change of a triangle in one operation (degrees, default 45°): the
    /// fold check.
    pub max_normal_change_deg: f64,
    /// Smallest angle a collapse may create, unless the triangles it replaces already had
    /// a smaller one (degrees, default 15°).
    pub min_collapse_angle_deg: f64,
    /// Tangential smoothing steps per iteration (default 1).
    pub smoothing_steps: usize,
    /// Whether an edge between two vertices of the same kind collapses to its midpoint
    /// (default true: better shapes, and it reaches the target count) rather than to one of
    /// its ends (keeps every vertex on the input surface: on curved walls repeated midpoint
    /// collapses cut inwards; on DRACO meshes either way changes cell volumes by about
    /// 0.1 % on average).
    pub collapse_to_midpoint: bool,
    /// Energy and admissibility limits of the flip stage (default [`FlipEnergy::default`],
    /// the reference's STEM flip energy).
    pub flip_energy: FlipEnergy,
}

impl RemeshOptions {
    /// The default options for target edge length `target_edge_length` (µm).
    pub fn new(target_edge_length: f64) -> RemeshOptions {
        RemeshOptions {
            target_edge_length,
            iterations: 5,
            feature_angle_deg: 60.0,
            max_normal_change_deg: 45.0,
            min_collapse_angle_deg: 15.0,
            smoothing_steps: 1,
            collapse_to_midpoint: true,
            flip_energy: FlipEnergy::default(),
        }
    }

    fn validate(&self) -> Result<()> {
        let angle = |x: f64| x.is_finite() && (0.0..=180.0).contains(&x);
        if !(self.target_edge_length.is_finite() && self.target_edge_length > 0.0) {
            return Err(Error::invalid(format!(
                "remesh: target edge length {} is not a positive length",
                self.target_edge_length
            )));
        }
        for (name, v) in [
            ("feature angle", self.feature_angle_deg),
            ("max normal change", self.max_normal_change_deg),
            ("min collapse angle", self.min_collapse_angle_deg),
            ("flip max dihedral", self.flip_energy.max_dihedral_deg),
            (
                "flip max normal change",
                self.flip_energy.max_normal_change_deg,
            ),
        ] {
            if !angle(v) {
                return Err(Error::invalid(format!(
                    "remesh: {name} {v}° is not an angle in [0, 180]"
                )));
            }
        }
        Ok(())
    }
}

/// The edge length L that gives about `triangles_per_cell` triangles per cell of equilateral
/// triangles over the mesh's total wall area A (each wall counted once):
/// L = √(A / (√3/4 · triangles_per_cell · cells)). 0 for a mesh without cells or area.
pub fn target_edge_length(mesh: &TissueMesh, triangles_per_cell: f64) -> f64 {
    let area: f64 = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.triangle_points(t);
            0.5 * norm(triangle_cross(a, b, c))
        })
        .sum();
    let cells = mesh.cell_labels().len() as f64;
    let per = 3f64.sqrt() / 4.0 * triangles_per_cell * cells;
    if per > 0.0 && area > 0.0 {
        (area / per).sqrt()
    } else {
        0.0
    }
}

/// What [`remesh`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RemeshReport {
    /// Edges split.
    pub splits: usize,
    /// Edges collapsed.
    pub collapses: usize,
    /// Edges flipped.
    pub flips: usize,
    /// Vertices moved by the smoothing.
    pub smoothing_moves: usize,
    /// Operations refused, all reasons.
    pub rejected: usize,
    /// Operations refused because they would have made triangles intersect.
    pub rejected_crossing: usize,
    /// Operations refused because a triangle would fold (normal change) or degenerate.
    pub rejected_fold: usize,
    /// Operations refused by a topological rule (link condition, last triangle of a wall,
    /// line continuity) or a shape rule (edge length, small angle, flip planarity).
    pub rejected_rule: usize,
    /// Wall-clock seconds in all.
    pub seconds: f64,
    /// Seconds per stage: split, collapse, flip, smooth (and setup + output in `seconds`).
    pub stage_seconds: [f64; 4],
    /// Whether each output vertex is fixed (a caller-fixed input vertex).
    pub fixed: Vec<bool>,
    /// The input index of each output vertex, `None` for vertices made by the remeshing.
    pub input_vertex: Vec<Option<u32>>,
}

impl RemeshReport {
    fn count(&mut self, tally: &Tally) {
        let [degenerate, fold, crossing, topology, shape] = tally.refused;
        self.rejected += degenerate + fold + crossing + topology + shape;
        self.rejected_crossing += crossing;
        self.rejected_fold += degenerate + fold;
        self.rejected_rule += topology + shape;
    }
}

/// Isotropic remeshing (see the module documentation); `fixed[v]` marks vertices that must
/// stay where they are (image corners), in addition to the skeleton's corners (`fixed` may
/// be empty: none). The fixed flags of the output vertices are in the report.
///
/// Errors: invalid options, a `fixed` slice of the wrong length, or an input mesh that
/// fails [`crate::mesh::invariants::check`] (`InvalidArgument`); an output that fails it
/// (`Algorithm`, a bug).
pub fn remesh(
    mesh: &TissueMesh,
    fixed: &[bool],
    options: &RemeshOptions,
) -> Result<(TissueMesh, RemeshReport)> {
    check_arguments(mesh, fixed, options)?;
    crate::mesh::invariants::check(mesh)
        .map_err(|e| Error::invalid(format!("remesh: invalid input mesh: {}", e.message)))?;
    let (out, report) = remesh_checked_input(mesh, fixed, options)?;
    crate::mesh::invariants::check(&out).map_err(|e| {
        Error::new(
            ErrorKind::Algorithm,
            format!("remesh: the output is invalid: {}", e.message),
        )
    })?;
    Ok((out, report))
}

/// [`remesh`] of a mesh the caller has checked (a valid tissue mesh), whose output the
/// caller checks: STEM checks its input once and its result once, not every stage (each
/// check costs about a tenth of a second on 80,000 triangles). Errors: invalid options or
/// a `fixed` slice of the wrong length (`InvalidArgument`).
pub(crate) fn remesh_checked_input(
    mesh: &TissueMesh,
    fixed: &[bool],
    options: &RemeshOptions,
) -> Result<(TissueMesh, RemeshReport)> {
    let start = Instant::now();
    check_arguments(mesh, fixed, options)?;
    let mut report = RemeshReport::default();
    if mesh.triangles.is_empty() {
        report.fixed = fixed.to_vec();
        report.input_vertex = (0..mesh.vertices.len() as u32).map(Some).collect();
        return Ok((mesh.clone(), report));
    }
    let mut work = Work::new(mesh, fixed, options.feature_angle_deg.to_radians());
    let l = options.target_edge_length;
    let mut grid = new_grid(&work, GRID_CELL * l);
    let params = params(options);
    let mut memory = Memory::default();
    for _ in 0..options.iterations {
        iteration(
            &mut work,
            &mut grid,
            &params,
            options,
            &mut memory,
            &mut report,
        );
    }
    let (out, out_fixed, origin) = work.to_mesh();
    report.fixed = out_fixed;
    report.input_vertex = origin
        .into_iter()
        .map(|o| (o != work::NONE).then_some(o))
        .collect();
    report.seconds = start.elapsed().as_secs_f64();
    Ok((out, report))
}

/// The options valid and `fixed` empty or one flag per vertex.
fn check_arguments(mesh: &TissueMesh, fixed: &[bool], options: &RemeshOptions) -> Result<()> {
    options.validate()?;
    if !fixed.is_empty() && fixed.len() != mesh.vertices.len() {
        return Err(Error::invalid(format!(
            "remesh: {} fixed flags for {} vertices",
            fixed.len(),
            mesh.vertices.len()
        )));
    }
    Ok(())
}

fn params(options: &RemeshOptions) -> Params {
    let l = options.target_edge_length;
    Params {
        long: 4.0 / 3.0 * l,
        short: 4.0 / 5.0 * l,
        limits: Limits {
            cos_normal: options.max_normal_change_deg.to_radians().cos(),
        },
        min_sine: options.min_collapse_angle_deg.to_radians().sin(),
        min_move: MIN_MOVE * l,
        midpoint_collapse: options.collapse_to_midpoint,
        ..flip_params(&options.flip_energy, 3f64.sqrt() / 4.0 * l * l)
    }
}

/// The operation parameters of a flip stage with `energy` on triangles of mean area
/// `mean_area` (the split and collapse lengths are unused).
pub(crate) fn flip_params(energy: &FlipEnergy, mean_area: f64) -> Params {
    let flip_limits = Limits {
        cos_normal: energy.max_normal_change_deg.to_radians().cos(),
    };
    Params {
        long: f64::INFINITY,
        short: 0.0,
        limits: flip_limits,
        min_sine: 0.0,
        flip_limits,
        cos_flip_dihedral: energy.max_dihedral_deg.to_radians().cos(),
        flip_area_change: energy.area_change,
        energy: energy.clone(),
        mean_area,
        min_move: 0.0,
        midpoint_collapse: false,
    }
}

/// A grid over the mesh with cells of the target length, every live triangle registered.
pub(crate) fn new_grid(work: &Work, cell: f64) -> Grid {
    let mut bounds = bounding_box(work.pos.iter().copied());
    for x in &mut bounds[0] {
        *x -= cell;
    }
    for x in &mut bounds[1] {
        *x += cell;
    }
    let mut grid = Grid::new(bounds, cell);
    let boxes: Vec<Option<grid::Box3>> = (0..work.tris.len() as u32)
        .into_par_iter()
        .map(|t| work.talive[t as usize].then(|| bounding_box(work.points(t))))
        .collect();
    grid.rebuild(&boxes);
    grid
}

/// Grid cell size in target lengths: larger cells mean fewer cells per query (the input
/// triangles are several target lengths long) against longer cell lists; 2 was faster
/// than 1 on the DRACO mesh of p194-t2 (0.6: 29 s, 1: 20 s, 1.5: 19 s, 2.5: 17 s CPU,
/// measured before the bulk smoothing check).
const GRID_CELL: f64 = 2.0;

/// Rounds per stage: enough for every chain of follow-ups in practice.
const MAX_ROUNDS: usize = 12;

/// Smoothing moves shorter than this fraction of L are skipped (they change nothing that
/// matters and each costs a crossing check).
const MIN_MOVE: f64 = 0.01;

/// What one iteration leaves for the next.
#[derive(Debug, Default)]
struct Memory {
    /// Short edges whose collapse a rule refused (not tried again), ascending.
    refused_collapses: Vec<[u32; 2]>,
    /// Vertices whose triangles a split or collapse changed since the last flip stage
    /// (all of them before the first).
    dirty: Vec<bool>,
}

fn iteration(
    work: &mut Work,
    grid: &mut Grid,
    p: &Params,
    options: &RemeshOptions,
    memory: &mut Memory,
    report: &mut RemeshReport,
) {
    let timer = Instant::now();
    let t = split_stage(work, grid, p, &mut memory.dirty);
    report.splits += t.applied;
    report.count(&t);
    report.stage_seconds[0] += timer.elapsed().as_secs_f64();

    let timer = Instant::now();
    let t = collapse_stage(work, grid, p, memory);
    report.collapses += t.applied;
    report.count(&t);
    report.stage_seconds[1] += timer.elapsed().as_secs_f64();

    let timer = Instant::now();
    let candidates = dirty_edges(work, &memory.dirty);
    memory.dirty = vec![false; work.pos.len()];
    let t = flip_stage(work, grid, p, candidates, MAX_ROUNDS);
    report.flips += t.applied;
    report.count(&t);
    report.stage_seconds[2] += timer.elapsed().as_secs_f64();

    let timer = Instant::now();
    for _ in 0..options.smoothing_steps {
        let t = smooth::smooth_step(work, grid, p);
        report.smoothing_moves += t.applied;
        report.count(&t);
    }
    report.stage_seconds[3] += timer.elapsed().as_secs_f64();
}

fn edge_length(work: &Work, [a, b]: [u32; 2]) -> f64 {
    distance(work.pos[a as usize], work.pos[b as usize])
}

fn alive_edge(work: &Work, [a, b]: [u32; 2]) -> bool {
    work.valive[a as usize] && work.valive[b as usize] && work.has_edge(a, b)
}

/// Marks the vertices of the edges in `edges` (the follow-ups of an operation) dirty.
fn mark(dirty: &mut Vec<bool>, n: usize, edges: &[[u32; 2]]) {
    if dirty.len() < n {
        dirty.resize(n, false);
    }
    for &[a, b] in edges {
        dirty[a as usize] = true;
        dirty[b as usize] = true;
    }
}

/// The edges with a dirty end; every edge when `dirty` is empty (the first flip stage).
fn dirty_edges(work: &Work, dirty: &[bool]) -> Vec<[u32; 2]> {
    let edges = work.edges();
    if dirty.is_empty() {
        return edges;
    }
    let is = |v: u32| dirty.get(v as usize).copied().unwrap_or(false);
    edges.into_iter().filter(|&[a, b]| is(a) || is(b)).collect()
}

fn split_stage(work: &mut Work, grid: &mut Grid, p: &Params, dirty: &mut Vec<bool>) -> Tally {
    let long = p.long;
    // Before the first flip stage every edge is a flip candidate anyway.
    let first = dirty.is_empty();
    let candidates: Vec<[u32; 2]> = work
        .edges()
        .into_par_iter()
        .filter(|&e| edge_length(work, e) > long)
        .collect();
    let mut stage = Stage {
        rank: |w: &Work, e: [u32; 2]| {
            let l = edge_length(w, e);
            (l > long && alive_edge(w, e)).then_some(-l)
        },
        claim: |w: &Work, [a, b]: [u32; 2]| ops::split_box(w, a, b),
        eval: |w: &Work, g: &Grid, e: [u32; 2], b: &grid::Box3| ops::eval_split(w, g, p, e, b),
        apply: |w: &mut Work, g: &mut Grid, plan, next: &mut Vec<[u32; 2]>| {
            let from = next.len();
            ops::apply_split(w, g, plan, next);
            if !first {
                mark(dirty, w.pos.len(), &next[from..]);
            }
        },
    };
    batch::run(work, grid, candidates, MAX_ROUNDS, &mut stage).0
}

fn collapse_stage(work: &mut Work, grid: &mut Grid, p: &Params, memory: &mut Memory) -> Tally {
    let short = p.short;
    let collapsible = move |w: &Work, [a, b]: [u32; 2]| {
        let removable = |u: u32, v: u32| match w.kind[u as usize] {
            Kind::Wall => true,
            Kind::Line => w.is_feature(u, v),
            Kind::Corner => false,
        };
        removable(a, b) || removable(b, a)
    };
    let candidates: Vec<[u32; 2]> = work
        .edges()
        .into_par_iter()
        .filter(|&e| edge_length(work, e) < short && collapsible(work, e))
        .filter(|e| memory.refused_collapses.binary_search(e).is_err())
        .collect();
    let first = memory.dirty.is_empty();
    let dirty = &mut memory.dirty;
    let mut stage = Stage {
        rank: |w: &Work, e: [u32; 2]| {
            let l = edge_length(w, e);
            (l < short
                && alive_edge(w, e)
                && collapsible(w, e)
                && ops::collapse_length_ok(w, p, e[0], e[1]))
            .then_some(l)
        },
        claim: |w: &Work, [a, b]: [u32; 2]| ops::collapse_box(w, a, b),
        eval: |w: &Work, g: &Grid, e: [u32; 2], b: &grid::Box3| ops::eval_collapse(w, g, p, e, b),
        apply: |w: &mut Work, g: &mut Grid, plan, next: &mut Vec<[u32; 2]>| {
            let from = next.len();
            ops::apply_collapse(w, g, plan, next);
            if !first {
                mark(dirty, w.pos.len(), &next[from..]);
            }
        },
    };
    let (tally, refused) = batch::run(work, grid, candidates, MAX_ROUNDS, &mut stage);
    let mut all = std::mem::take(&mut memory.refused_collapses);
    all.extend(refused);
    all.sort_unstable();
    all.dedup();
    memory.refused_collapses = all;
    tally
}

/// Flips until no flip lowers the energy (or `rounds` rounds); shared with
/// [`crate::stem::flip`].
pub(crate) fn flip_stage(
    work: &mut Work,
    grid: &mut Grid,
    p: &Params,
    candidates: Vec<[u32; 2]>,
    rounds: usize,
) -> Tally {
    let mut stage = Stage {
        rank: |w: &Work, [a, b]: [u32; 2]| ops::flip_rank(w, p, a, b),
        claim: |w: &Work, [a, b]: [u32; 2]| ops::flip_box(w, a, b),
        eval: |w: &Work, g: &Grid, e: [u32; 2], b: &grid::Box3| ops::eval_flip(w, g, p, e, b),
        apply: |w: &mut Work, g: &mut Grid, plan, next: &mut Vec<[u32; 2]>| {
            ops::apply_flip(w, g, plan, next)
        },
    };
    batch::run(work, grid, candidates, rounds, &mut stage).0
}
