//! [`enhance`]: the STEM stages in order, with their options and per-stage report.
//!
//! 1. check: the input must be a valid tissue complex (`mesh::invariants`), optionally
//!    repaired first ([`StemOptions::repair`], `mesh::repair`);
//! 2. split: 1→4 midpoint subdivision (reference `split`);
//! 3. remesh: isotropic remeshing to the target edge length, junction lines kept
//!    ([`super::remesh`]);
//! 4. untangle ("untangle input"): the intersecting triangle pairs the input came with,
//!    now on walls with vertices of their own, relaxed away where the walls' harmonic
//!    relaxation or local smoothing can do it ([`super::untangle`]; the rest stay
//!    tolerated and are retried at the end);
//! 5. project: outer-wall vertices onto the tissue surface of the image (the image box
//!    faces count as surface for the cells it cuts);
//! 6. optimize: forces, image attachment, corners to the image corners, greedy flips
//!    ([`super::optimize`]);
//! 7. polish: remeshing again at the same length; smooth: the reference's final Taubin
//!    pass with the corners fixed (off by default);
//! 8. untangle again, then the final checks: invariants and the intersecting pairs left —
//!    an `Algorithm` error naming the crossing walls when any is left, unless
//!    [`StemOptions::require_embedded`] is false.
//!
//! Every vertex move of stages 5–8 goes through the embedding guard, every remeshing
//! operation and flip through the same exact check, and an untangling step is kept only
//! when it leaves fewer intersecting pairs, so the number of intersecting pairs never grows
//! after the remeshing.

use std::time::Instant;

use super::flip::{FlipEnergy, flip_edges};
use super::forces::{AttachTargets, ForceWeights};
use super::guard::GuardStats;
use super::image_target::{BoundaryOptions, ImageBoundary};
use super::optimize::{OptimizeOptions, OptimizeReport, optimize};
use super::remesh::{RemeshOptions, RemeshReport, remesh_checked_input};
use super::skeleton::{Skeleton, VertexKind};
use super::split::split_triangles;
use super::surface::{ImageTargets, project_onto_surface};
pub use super::untangle::UntangleReport;
use super::untangle::{Connectivity, RELAX_ITERATIONS, relax_tangled_walls, untangle, wall_key};
use crate::analysis::Corner;
use crate::geometry::vec::{Vec3, add, distance, scale, triangle_area};
use crate::image::LabelVolume;
use crate::mesh::intersections::crossing_triangle_pairs;
use crate::mesh::repair::{RepairReport, repair};
use crate::mesh::{TissueMesh, invariants};
use crate::progress::Progress;
use crate::{Error, ErrorKind, Result};

/// The image a mesh is enhanced against.
#[derive(Debug, Clone, Copy)]
pub struct StemImage<'a> {
    /// The label volume (its background label is the mesh's exterior).
    pub volume: &'a LabelVolume,
    /// The image corners (4-tuples with positions, µm) from the analysis.
    pub corners: &'a [Corner],
}

/// Every parameter of STEM, with the defaults of the author's DRACO-STEM recipe where it
/// has one.
#[derive(Debug, Clone, PartialEq)]
pub struct StemOptions {
    /// Target edge length in µm; `None`: chosen so that the mesh has about
    /// [`StemOptions::triangles_per_cell`] triangles per cell.
    pub edge_length: Option<f64>,
    /// Triangles per cell surface aimed at by the automatic edge length (the paper's
    /// complexity target is 152; ask for more, or give `edge_length`, for finer meshes).
    pub triangles_per_cell: f64,
    /// 1→4 split before remeshing, for coarse inputs: applied when the input's mean edge
    /// is longer than [`SPLIT_ABOVE`] times the target edge length (DRACO meshes), not to
    /// inputs already finer (an IDRA mesh from CGAL).
    pub split: bool,
    /// Remeshing iterations (0: no remeshing). Default 2: on p194-t2 and seg_2_ok the
    /// ten estimators after STEM are those of 3 and 5 iterations within 0.001 (the first
    /// iteration makes most of the splits and collapses, and the polish remeshes again).
    pub remesh_iterations: usize,
    /// Project the outer-wall vertices onto the image's tissue surface first.
    pub project_surface: bool,
    /// Longest ray (µm) along which the projection moves an outer-wall vertex to its
    /// cell's surface (`stem::surface`; 0: nearest points only, within
    /// [`OptimizeOptions::attach_max_distance`]). Default 10 µm, the reach of the DRACO
    /// dual's surface push: bulging epidermal cells and the box faces cutting the tissue
    /// lie up to ~8 µm beyond the DRACO walls on the shared meristems.
    pub project_ray_distance: f64,
    /// The optimization loop (iterations, step, weights, attachment distance).
    pub optimize: OptimizeOptions,
    /// Greedy flip passes after each optimization pass (0: none, the polish remeshing flips
    /// instead; the reference flips 3 passes here).
    pub flip_passes: usize,
    /// Weight of the valence term of the flip energy (reference `neighborhood` 0.65).
    pub flip_valence_weight: f64,
    /// Remeshing iterations after the optimization (0: none): the same edge length, the
    /// corners kept, the optimized surface followed; it makes the triangles regular again
    /// where the forces (and the corners pulled to the image) distorted them. Default 2 (3
    /// gives the same estimators within 0.001; 1 leaves the area deviation 0.005 lower).
    pub polish_iterations: usize,
    /// Iterations of the final Taubin smoothing with fixed corners (reference step 3).
    pub smoothing_iterations: usize,
    /// Rounds of local untangling (after remeshing and at the end).
    pub untangle_rounds: usize,
    /// Distance (µm) within which the untangling pulls a vertex to its image target: longer
    /// than the attachment's, since a tangle is where the mesh is far from the image (the
    /// cut surface of a cell at the image border, say).
    pub untangle_reach: f64,
    /// When no relaxation of the tangled walls with their corners at the image corners
    /// removes a pair, try it with the corners freed (`stem::untangle::RelaxScope::corners_free`);
    /// default true. The freed corners leave their image positions, which costs some
    /// image accuracy where the tangles are, but untangles the five-cell corners that
    /// pinned corners keep folded.
    pub untangle_free_corners: bool,
    /// Fail (an `Algorithm` error naming the crossing walls) rather than return a mesh
    /// whose walls still intersect after the untangling; default true, since such a mesh
    /// is not embedded and FEM meshers refuse it. False returns it, with the count in
    /// [`StemReport::crossing_triangle_pairs`].
    pub require_embedded: bool,
    /// Repair the input first (`mesh::repair`: weld coincident vertices, keep walls listed
    /// once per cell once, drop what that degenerates and unused vertices) — for meshes
    /// exported cell by cell; default false (an invalid input is an error).
    pub repair: bool,
}

impl Default for StemOptions {
    fn default() -> Self {
        StemOptions {
            edge_length: None,
            triangles_per_cell: 150.0,
            split: true,
            remesh_iterations: 2,
            project_surface: true,
            project_ray_distance: 10.0,
            optimize: OptimizeOptions::default(),
            flip_passes: 0,
            flip_valence_weight: 0.65,
            polish_iterations: 2,
            smoothing_iterations: 0,
            untangle_rounds: 20,
            untangle_reach: 8.0,
            untangle_free_corners: true,
            require_embedded: true,
            repair: false,
        }
    }
}

/// What [`enhance`] did, stage by stage.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StemReport {
    /// The target edge length used, µm.
    pub edge_length: f64,
    /// What the repair of the input changed (all zero without [`StemOptions::repair`]).
    pub repair: RepairReport,
    /// Intersecting triangle pairs of the input mesh.
    pub input_crossings: usize,
    /// Untangling of the crossings the input came with, after the remeshing (where the
    /// walls have vertices of their own to move).
    pub untangle_input: UntangleReport,
    /// Triangles after the 1→4 split (0 when skipped) and its seconds.
    pub split: (usize, f64),
    /// Remeshing.
    pub remesh: RemeshReport,
    /// Image boundary index: boundary samples and build seconds (it is built while the
    /// mesh is remeshed, so these seconds overlap the remeshing's).
    pub attach: (usize, f64),
    /// Projection onto the tissue surface: guarded moves and seconds.
    pub project: (GuardStats, f64),
    /// The optimization loop.
    pub optimize: OptimizeReport,
    /// Remeshing after the optimization.
    pub polish: RemeshReport,
    /// Final smoothing: guarded moves and seconds.
    pub smooth: (GuardStats, f64),
    /// Final untangling.
    pub untangle: UntangleReport,
    /// Triangles, vertices and cells of the result.
    pub triangles: usize,
    /// Vertices of the result.
    pub vertices: usize,
    /// Cells of the result.
    pub cells: usize,
    /// Intersecting triangle pairs of the result.
    pub crossing_triangle_pairs: usize,
    /// Wall-clock seconds of the whole step.
    pub seconds: f64,
}

impl AttachTargets for ImageBoundary {
    fn wall(&self, pair: [u32; 2], x: Vec3, max_distance: f64) -> Option<Vec3> {
        self.wall_target(pair, x, max_distance)
    }
    fn junction(&self, triple: [u32; 3], x: Vec3, max_distance: f64) -> Option<Vec3> {
        self.junction_target(triple, x, max_distance)
    }
}

/// The edge length giving about `per_cell` triangles on the closed surface of
/// each cell of `mesh` (the paper's "triangles necessary to represent one cell", which the
/// mesh complexity estimator compares with 152): √(S / (per_cell · cells · a)), with a
/// the [`REMESHED_TRIANGLE_AREA`], where
/// S sums the cell surface areas, an inner wall counting for both its cells. The whole
/// mesh then has fewer triangles than `per_cell` times the cells (about half as many in a
/// tissue whose walls are mostly inner walls).
pub fn automatic_edge_length(mesh: &TissueMesh, per_cell: f64) -> f64 {
    let surfaces: f64 = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.triangle_points(t);
            let sides = mesh.triangle_cells[t]
                .iter()
                .filter(|&&c| c != mesh.exterior)
                .count();
            triangle_area(a, b, c) * sides as f64
        })
        .sum();
    let cells = mesh.cell_labels().len().max(1) as f64;
    (surfaces / (per_cell * cells * REMESHED_TRIANGLE_AREA)).sqrt()
}

/// The 1→4 split is applied when the mean edge is longer than this many target lengths.
pub const SPLIT_ABOVE: f64 = 1.5;

/// Mean length of the triangle edges (each edge counted once per triangle side).
fn mean_edge_length(mesh: &TissueMesh) -> f64 {
    let total: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|v| mesh.vertices[v as usize]);
            distance(p[0], p[1]) + distance(p[1], p[2]) + distance(p[2], p[0])
        })
        .sum();
    total / (3 * mesh.triangles.len().max(1)) as f64
}

/// Mean triangle area of the remeshed mesh in units of L² (L the target edge length):
/// remeshing keeps edges between 4/5·L and 4/3·L and lands below the equilateral
/// √3/4 ≈ 0.433·L². Measured on the meristems: with 0.385, 150 triangles per cell asked
/// gave 162 on p194-t2 and 164 on seg_2_ok (the mesh complexity's count), hence 0.357.
pub const REMESHED_TRIANGLE_AREA: f64 = 0.357;

fn validate(options: &StemOptions) -> Result<()> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::invalid(format!(
                "STEM option {name} must be positive, got {v}"
            )))
        }
    };
    let non_negative = |name: &str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(Error::invalid(format!(
                "STEM option {name} must be a finite number ≥ 0, got {v}"
            )))
        }
    };
    if let Some(l) = options.edge_length {
        positive("edge_length", l)?;
    }
    positive("triangles_per_cell", options.triangles_per_cell)?;
    positive("sigma", options.optimize.sigma)?;
    positive("taubin_sigma", options.optimize.taubin_sigma)?;
    positive("attach_max_distance", options.optimize.attach_max_distance)?;
    non_negative("project_ray_distance", options.project_ray_distance)?;
    non_negative("attach_ray_distance", options.optimize.attach_ray_distance)?;
    positive("untangle_reach", options.untangle_reach)?;
    let d = options.optimize.sigma_decay;
    if !(d.is_finite() && d > 0.0 && d <= 1.0) {
        return Err(Error::invalid(format!(
            "STEM option sigma_decay must be in (0, 1], got {d}"
        )));
    }
    let w = options.optimize.weights;
    for (name, v) in weight_list(&w) {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::invalid(format!(
                "STEM weight {name} must be a finite number ≥ 0, got {v}"
            )));
        }
    }
    Ok(())
}

/// The force weights with their option names.
pub fn weight_list(w: &ForceWeights) -> [(&'static str, f64); 7] {
    [
        ("taubin", w.taubin),
        ("laplacian", w.laplacian),
        ("planarization", w.planarization),
        ("epidermis_planarization", w.epidermis_planarization),
        ("convexity", w.convexity),
        ("regularization", w.regularization),
        ("image", w.image),
    ]
}

/// Enhances `mesh` (a valid tissue complex) with STEM against `image` (or without image
/// terms when `None`); returns the new mesh and the per-stage report. `mesh` itself is
/// not modified, so a failure or a cancellation leaves the caller's mesh as it was.
pub fn enhance(
    mesh: &TissueMesh,
    image: Option<StemImage>,
    options: &StemOptions,
    progress: &Progress,
) -> Result<(TissueMesh, StemReport)> {
    enhance_observed(mesh, image, options, progress, &mut |_, _| {})
}

/// [`enhance`], calling `observe(stage, mesh)` with the mesh after each stage that ran
/// ("split", "remesh", "untangle input", "project", "optimize", "polish", "smooth",
/// "untangle").
///
/// The tissue-mesh invariants are checked on the input and on the result (an invalid
/// result is an `Algorithm` error); the stages in between are not checked one by one
/// (each check costs about a tenth of a second on 80,000 triangles) — an observer that
/// wants to know which stage broke them checks `mesh` itself, as the tests do.
pub fn enhance_observed(
    mesh: &TissueMesh,
    image: Option<StemImage>,
    options: &StemOptions,
    progress: &Progress,
    observe: &mut dyn FnMut(&str, &TissueMesh),
) -> Result<(TissueMesh, StemReport)> {
    let mut stage_done = |stage: &str, m: &TissueMesh| -> Result<()> {
        observe(stage, m);
        Ok(())
    };
    let start = Instant::now();
    validate(options)?;
    let (repaired, repair_report) = if options.repair {
        let (m, r) = repair(mesh);
        (Some(m), r)
    } else {
        (None, RepairReport::default())
    };
    let mesh = repaired.as_ref().unwrap_or(mesh);
    invariants::check(mesh).map_err(|e| {
        let hint = if options.repair {
            ""
        } else {
            " (the STEM option repair — C API key stem_repair, command line enhance \
             --repair — welds coincident vertices and keeps a wall listed once per cell \
             once)"
        };
        Error::new(
            ErrorKind::InvalidArgument,
            format!("STEM needs a valid tissue mesh: {}{hint}", e.message),
        )
    })?;
    if let Some(img) = image {
        if img.volume.background() != mesh.exterior {
            return Err(Error::invalid(format!(
                "the mesh's exterior label {} is not the image's background label {}",
                mesh.exterior,
                img.volume.background()
            )));
        }
    }
    let mut report = StemReport {
        edge_length: options
            .edge_length
            .unwrap_or_else(|| automatic_edge_length(mesh, options.triangles_per_cell)),
        repair: repair_report,
        ..StemReport::default()
    };
    let mut work = mesh.clone();
    let mut tolerated = crossing_triangle_pairs(&work);
    report.input_crossings = tolerated.len();

    if options.split && mean_edge_length(&work) > SPLIT_ABOVE * report.edge_length {
        progress.report("stem split", 0.0)?;
        let t = Instant::now();
        work = split_triangles(&work);
        tolerated = crossing_triangle_pairs(&work);
        report.split = (work.triangles.len(), t.elapsed().as_secs_f64());
        stage_done("split", &work)?;
    }
    // The image boundary index (attachment, projection) is built while the mesh is
    // remeshed: the remeshing applies its operations one colour at a time, and the index's
    // slabs fill the cores it leaves idle. Both are deterministic, so the pair is too.
    if image.is_some() {
        progress.report("stem attach", 0.0)?;
    }
    if options.remesh_iterations > 0 {
        progress.report("stem remesh", 0.0)?;
    }
    let (boundary, remeshed) = rayon::join(
        || {
            image.map(|img| {
                let t = Instant::now();
                let b = ImageBoundary::build(img.volume, &BoundaryOptions::default());
                (b, t.elapsed().as_secs_f64())
            })
        },
        || {
            (options.remesh_iterations > 0).then(|| {
                remesh_keeping_corners(&work, image, report.edge_length, options.remesh_iterations)
            })
        },
    );
    let boundary = boundary.map(|(b, seconds)| {
        report.attach = (b.stats().faces as usize, seconds);
        b
    });
    let image_targets = boundary.as_ref().zip(image).map(|(b, img)| ImageTargets {
        boundary: b,
        volume: img.volume,
        ray_distance: options.optimize.attach_ray_distance,
        fit_distance: options.optimize.attach_max_distance,
    });
    let targets: Option<&dyn AttachTargets> =
        image_targets.as_ref().map(|b| b as &dyn AttachTargets);
    if let Some(remeshed) = remeshed {
        (work, report.remesh) = remeshed?;
        tolerated = crossings_after_remesh(&work, &tolerated);
        stage_done("remesh", &work)?;
    }
    // Untangling and projection move vertices only: the corners found now serve the
    // optimization too.
    let corners = corner_targets(&work, image);
    report.untangle_input = untangle_stage(
        &mut work,
        &mut tolerated,
        targets,
        &corners,
        options,
        progress,
    )?;
    stage_done("untangle input", &work)?;
    if let (Some(b), true) = (image_targets.as_ref(), options.project_surface) {
        progress.report("stem project", 0.0)?;
        let t = Instant::now();
        let stats = project_onto_surface(
            &mut work,
            b,
            options.project_ray_distance,
            options.optimize.attach_max_distance,
            &mut tolerated,
        );
        report.project = (stats, t.elapsed().as_secs_f64());
        stage_done("project", &work)?;
    }

    let fixed = vec![false; work.vertices.len()];
    let energy = FlipEnergy {
        valence: options.flip_valence_weight,
        ..FlipEnergy::default()
    };
    let passes = options.flip_passes;
    let mut flip = |m: &mut TissueMesh, pinned: &[bool]| -> usize {
        if passes == 0 {
            0
        } else {
            flip_edges(m, pinned, &energy, passes).flips
        }
    };
    report.optimize = optimize(
        &mut work,
        &fixed,
        &corners,
        targets,
        &options.optimize,
        &mut tolerated,
        Some(&mut flip),
        progress,
    )?;
    stage_done("optimize", &work)?;

    if options.polish_iterations > 0 {
        progress.report("stem polish", 0.0)?;
        (work, report.polish) =
            remesh_keeping_corners(&work, image, report.edge_length, options.polish_iterations)?;
        tolerated = crossings_after_remesh(&work, &tolerated);
        stage_done("polish", &work)?;
    }

    if options.smoothing_iterations > 0 {
        let t = Instant::now();
        let smooth = OptimizeOptions {
            iterations: options.smoothing_iterations,
            weights: ForceWeights {
                taubin: 0.65,
                laplacian: 0.0,
                planarization: 0.0,
                epidermis_planarization: 0.0,
                convexity: 0.0,
                regularization: 0.0,
                image: 0.0,
            },
            ..options.optimize.clone()
        };
        let pinned = corner_flags(&work, image);
        let r = optimize(
            &mut work,
            &pinned,
            &[],
            None,
            &smooth,
            &mut tolerated,
            None,
            progress,
        )?;
        report.smooth = (r.guard, t.elapsed().as_secs_f64());
        stage_done("smooth", &work)?;
    }

    let corners = if tolerated.is_empty() {
        Vec::new()
    } else {
        corner_targets(&work, image)
    };
    report.untangle = untangle_stage(
        &mut work,
        &mut tolerated,
        targets,
        &corners,
        options,
        progress,
    )?;
    stage_done("untangle", &work)?;
    invariants::check(&work).map_err(|e| {
        Error::new(
            ErrorKind::Algorithm,
            format!("STEM left an invalid mesh: {}", e.message),
        )
    })?;
    let left = crossing_triangle_pairs(&work);
    if options.require_embedded && !left.is_empty() {
        return Err(not_embedded(&work, &left));
    }
    report.crossing_triangle_pairs = left.len();
    report.triangles = work.triangles.len();
    report.vertices = work.vertices.len();
    report.cells = work.cell_labels().len();
    report.seconds = start.elapsed().as_secs_f64();
    progress.report("stem", 1.0)?;
    Ok((work, report))
}

/// The error of a STEM result whose walls still intersect: how many triangle pairs, which
/// walls (cell label pairs, the first few), and how to get the mesh anyway.
fn not_embedded(mesh: &TissueMesh, crossings: &[[u32; 2]]) -> Error {
    let wall = |t: u32| wall_key(mesh.triangle_cells[t as usize]);
    let mut walls: Vec<[[u32; 2]; 2]> = crossings
        .iter()
        .map(|&[t, u]| {
            let (a, b) = (wall(t), wall(u));
            [a.min(b), a.max(b)]
        })
        .collect();
    walls.sort_unstable();
    walls.dedup();
    let shown: Vec<String> = walls
        .iter()
        .take(4)
        .map(|[a, b]| format!("{}|{} × {}|{}", a[0], a[1], b[0], b[1]))
        .collect();
    Error::new(
        ErrorKind::Algorithm,
        format!(
            "STEM could not untangle the mesh: {} intersecting triangle pairs are left, \
             between {} pairs of walls (cells {}{}); the mesh is not embedded, so not \
             FEM-ready. Set the STEM option require_embedded to false (C API key \
             stem_require_embedded = false, command line --allow-crossings) to get it \
             anyway",
            crossings.len(),
            walls.len(),
            shown.join(", "),
            if walls.len() > shown.len() {
                ", ..."
            } else {
                ""
            }
        ),
    )
}

/// Remeshes `mesh` to edge length `length` for `iterations` iterations, the mesh corners
/// that match an image corner kept in place.
fn remesh_keeping_corners(
    mesh: &TissueMesh,
    image: Option<StemImage>,
    length: f64,
    iterations: usize,
) -> Result<(TissueMesh, RemeshReport)> {
    let options = RemeshOptions {
        iterations,
        ..RemeshOptions::new(length)
    };
    remesh_checked_input(mesh, &image_corner_flags(mesh, image), &options)
}

/// The intersecting triangle pairs of `mesh` just remeshed from a mesh whose intersecting
/// pairs were `before`: none when there were none (every remeshing operation is refused
/// when it would make triangles cross, so a mesh without crossings stays without; the
/// final check counts them again), otherwise all of them, found again (the remeshing
/// renumbers the triangles).
fn crossings_after_remesh(mesh: &TissueMesh, before: &[[u32; 2]]) -> Vec<[u32; 2]> {
    if before.is_empty() {
        Vec::new()
    } else {
        crossing_triangle_pairs(mesh)
    }
}

/// Flags of the vertices that are mesh corners matching an image corner (they must not be
/// remeshed away or moved other than to their image position).
fn image_corner_flags(mesh: &TissueMesh, image: Option<StemImage>) -> Vec<bool> {
    let mut flags = vec![false; mesh.vertices.len()];
    for (v, _) in corner_targets(mesh, image) {
        flags[v as usize] = true;
    }
    flags
}

/// Flags of every skeleton corner (fixed during the final smoothing).
fn corner_flags(mesh: &TissueMesh, image: Option<StemImage>) -> Vec<bool> {
    let topo = mesh.topology();
    let skeleton = Skeleton::new(mesh, &topo, None);
    let mut flags: Vec<bool> = skeleton
        .kinds
        .iter()
        .map(|&k| k == VertexKind::Corner)
        .collect();
    for (v, _) in corner_targets(mesh, image) {
        flags[v as usize] = true;
    }
    flags
}

/// The mesh corners whose label 4-tuple is an image corner, with the image position (the
/// mean when a vertex matches several tuples).
fn corner_targets(mesh: &TissueMesh, image: Option<StemImage>) -> Vec<(u32, Vec3)> {
    let Some(img) = image else {
        return Vec::new();
    };
    let topo = mesh.topology();
    let mut out: Vec<(u32, Vec3)> = Vec::new();
    let mut sums: Vec<(u32, Vec3, usize)> = Vec::new();
    for c in topo.corners() {
        let Ok(i) = img.corners.binary_search_by(|k| k.labels.cmp(&c.labels)) else {
            continue;
        };
        let p = img.corners[i].position;
        match sums.last_mut() {
            Some((v, s, n)) if *v == c.vertex => {
                *s = add(*s, p);
                *n += 1;
            }
            _ => sums.push((c.vertex, p, 1)),
        }
    }
    for (v, s, n) in sums {
        out.push((v, scale(s, 1.0 / n as f64)));
    }
    out.sort_by_key(|c| c.0);
    out
}

/// Levels of [`relax_tangled_walls`] tried by an untangling stage (0: the tangled walls;
/// 1: every wall of their cells; 2: of the neighbouring cells too).
const RELAX_LEVELS: usize = 3;

/// Relaxation/smoothing cycles of an untangling stage (each relaxes the tangled walls,
/// then runs the smoothing rounds; the stage stops when a cycle removes nothing).
const UNTANGLE_CYCLES: usize = 3;

/// One untangling stage: cycles of the relaxation of the tangled walls at growing levels
/// and of the local smoothing rounds of [`untangle`] for what is left; `corners` are the
/// mesh's corners matched to image corners ([`corner_targets`]). Nothing to do (and
/// nothing computed) when no pair is tolerated.
fn untangle_stage(
    mesh: &mut TissueMesh,
    tolerated: &mut Vec<[u32; 2]>,
    targets: Option<&dyn AttachTargets>,
    corners: &[(u32, Vec3)],
    options: &StemOptions,
    progress: &Progress,
) -> Result<UntangleReport> {
    let start = Instant::now();
    let mut report = UntangleReport {
        crossings_before: tolerated.len(),
        ..UntangleReport::default()
    };
    if options.untangle_rounds == 0 || tolerated.is_empty() {
        report.crossings_after = tolerated.len();
        return Ok(report);
    }
    // Untangling moves vertices only: one connectivity serves every cycle.
    let links = Connectivity::of(mesh);
    for _ in 0..UNTANGLE_CYCLES {
        let before = tolerated.len();
        if before == 0 {
            break;
        }
        report.relaxed += relax_tangled_walls(
            mesh,
            &links,
            tolerated,
            corners,
            RELAX_LEVELS,
            RELAX_ITERATIONS,
            options.untangle_free_corners,
        );
        let rounds = untangle(
            mesh,
            &links,
            tolerated,
            targets.map(|t| (t, options.untangle_reach)),
            corners,
            options.untangle_rounds,
            progress,
        )?;
        report.rounds += rounds.rounds;
        if tolerated.len() >= before {
            break;
        }
    }
    report.crossings_after = tolerated.len();
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}
