//! DRACO adjacency-complex optimization (paper §2.3.1, reference §3.3–3.4): the inner
//! adjacency tetrahedrization is closed with the exterior as a virtual cell, then
//! improved by simulated annealing over edge removals (n → 2n − 4, 3→2 included) and
//! 2→3 triangle flips, with the energy
//! E = ω_image·E_image + ω_adjacency·E_prior + ω_geometry·E_geometry + ω_pairs·E_pairs
//! (image 4-tuples matched, neighbour-count prior, tetrahedron shape, and — not in the
//! reference — edges that are not image adjacencies minus edges that are, the pairs the
//! cell 2-adjacency and the wall recall compare), and finally opened again and cleaned.
//!
//! Each pass evaluates every candidate edge or triangle, sorts the moves by ΔE (ties in
//! candidate order) and tries them in turn. A candidate's evaluation, and its move's
//! validity, are kept from pass to pass while what they read is unchanged (see
//! `Annealer`): they are then bit for bit what a fresh evaluation gives, so the result is
//! that of evaluating everything at every pass.
//!
//! Determinism: candidate energies and validity tests are computed in parallel but
//! collected in the order of the sorted candidates (sorts of unique keys); the acceptance
//! loop and its random draws (one [`Rng`](crate::rng::Rng) seeded by
//! [`OptimizeOptions::seed`]) are sequential, so the result depends only on the input and
//! the seed, not on the thread count.

pub mod clean;
mod hash;
mod moves;
#[cfg(test)]
mod tests;
mod tetmesh;

use crate::analysis::Corner;
use crate::draco::AdjacencyComplex;
use crate::progress::Progress;
use crate::rng::Rng;
use crate::{Error, ErrorKind, Result};
use hash::{FxMap, FxSet, edge_key, tet_key, triangle_key};
use moves::{EnergyContext, Move, MoveKind};
use rayon::prelude::*;
use tetmesh::TetMesh;

pub use clean::clean_tetrahedrization;

/// Parameters of the optimization, with the reference defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeOptions {
    /// Weight of the image term (matched image 4-tuples). Reference: 10.
    pub omega_image: f64,
    /// Weight of the geometry term (longest edges and eccentricity). Reference: 0.1.
    pub omega_geometry: f64,
    /// Weight of the neighbour-count prior. Reference: 0.01.
    pub omega_adjacency: f64,
    /// Weight of the pair term (not in the reference): each edge of the complex costs
    /// +1 unless its two cells are adjacent in the image (a label pair of an image corner,
    /// or of an image wall handed to [`optimize_with_targets`]), which gain −1, or a
    /// neutral pair there (0); a 2→3 flip
    /// that creates such an edge pays no bias (the reference's +1 against new
    /// adjacencies). The image term counts 4-tuples; this one counts the pairs that the
    /// cell 2-adjacency and the wall recall compare. Default 40 (measured on p194-t2 and
    /// seg_2_ok: the cell 2-adjacency grows from 10 to 40 and is the same at 80); 0 gives
    /// the reference energy.
    pub omega_pairs: f64,
    /// The image walls of at least this area (µm²) are image pairs of the pair term
    /// (their label pairs are added to those of the corners by
    /// [`crate::draco::pipeline::optimize_step`]). Default 1, the wall recall's threshold.
    pub pair_wall_area: f64,
    /// Initial temperature of each annealing cycle. Reference: 2.5.
    pub initial_temperature: f64,
    /// Cooling factor applied before each step. Reference: 0.86.
    pub lambda: f64,
    /// A cycle stops once the temperature is at or below this. Reference: 0.25.
    pub minimal_temperature: f64,
    /// Number of annealing cycles. The reference `DracoMesh.draco_topomesh` always runs 3
    /// (its optimization function defaults to 1); the pipeline default here is 3.
    pub cycles: usize,
    /// Target neighbour count of epidermal cells (adjacent to the exterior). Reference: 9.
    pub epidermis_neighborhood: f64,
    /// Target neighbour count of inner cells. Reference: 13.
    pub inner_neighborhood: f64,
    /// Seed of the acceptance draws.
    pub seed: u64,
    /// A move is geometrically valid when the new tetrahedra's total |volume| equals the
    /// old one within this fraction of it (the reference uses an absolute 0.001 µm³,
    /// which depends on the scale). Default 1e-6.
    pub volume_tolerance: f64,
    /// Rings of at most this many cells try every triangulation of the ring for an edge
    /// removal and keep the best ΔE (Catalan(n − 2) of them: 42 for 7); larger rings try
    /// the n fans. The reference uses the 2D Delaunay triangulation of the projected
    /// ring only, which is ambiguous for co-circular rings. Default 7.
    pub exhaustive_ring_size: usize,
    /// Final cleaning: tetrahedra with fewer face neighbours are removed. Reference: 2.
    pub min_cell_neighbors: usize,
    /// Check the incidences and the closedness of the complex after every pass
    /// (slow; for tests and debugging). Default false.
    pub check_invariants: bool,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions {
            omega_image: 10.0,
            omega_geometry: 0.1,
            omega_adjacency: 0.01,
            omega_pairs: 40.0,
            pair_wall_area: 1.0,
            initial_temperature: 2.5,
            lambda: 0.86,
            minimal_temperature: 0.25,
            cycles: 3,
            epidermis_neighborhood: 9.0,
            inner_neighborhood: 13.0,
            seed: 0,
            volume_tolerance: 1e-6,
            exhaustive_ring_size: 7,
            min_cell_neighbors: 2,
            check_invariants: false,
        }
    }
}

impl OptimizeOptions {
    fn validate(&self) -> Result<()> {
        let finite = [
            self.omega_image,
            self.omega_geometry,
            self.omega_adjacency,
            self.omega_pairs,
            self.pair_wall_area,
            self.initial_temperature,
            self.lambda,
            self.minimal_temperature,
            self.epidermis_neighborhood,
            self.inner_neighborhood,
            self.volume_tolerance,
        ];
        if finite.iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid("optimize: every option must be finite"));
        }
        if self.omega_pairs < 0.0 || self.pair_wall_area < 0.0 {
            return Err(Error::invalid(
                "optimize: omega_pairs and pair_wall_area must be non-negative",
            ));
        }
        if !(self.lambda > 0.0 && self.lambda < 1.0) {
            return Err(Error::invalid(format!(
                "optimize: lambda must be in (0, 1), got {}",
                self.lambda
            )));
        }
        if self.minimal_temperature <= 0.0 || self.initial_temperature <= 0.0 {
            return Err(Error::invalid("optimize: temperatures must be positive"));
        }
        if self.volume_tolerance <= 0.0 || self.volume_tolerance >= 1.0 {
            return Err(Error::invalid(
                "optimize: volume_tolerance must be in (0, 1)",
            ));
        }
        if self.exhaustive_ring_size > 10 {
            return Err(Error::invalid(
                "optimize: exhaustive_ring_size must be at most 10",
            ));
        }
        Ok(())
    }
}

/// Figures of one optimization run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OptimizeReport {
    /// Temperature steps made (all cycles).
    pub steps: usize,
    /// Accepted edge removals.
    pub edge_removals: usize,
    /// Accepted 2→3 triangle flips.
    pub triangle_flips: usize,
    /// Image 4-tuples matched by a tetrahedron (exterior included) before and after
    /// the annealing (before the final cleaning).
    pub matched_corners: (usize, usize),
    /// Number of image 4-tuples whose labels are all in the complex.
    pub corners: usize,
}

/// Optimizes `complex` against the image corners (the analysis records; `background` is
/// the image's background label, standing for the exterior). See
/// [`optimize_with_corners`].
pub fn optimize_corners(
    complex: &AdjacencyComplex,
    corners: &[Corner],
    background: u32,
    options: &OptimizeOptions,
    progress: &Progress,
) -> Result<AdjacencyComplex> {
    let tuples: Vec<[u32; 4]> = corners.iter().map(|c| c.labels).collect();
    optimize_with_corners(complex, &tuples, background, options, progress).map(|(c, _)| c)
}

/// Optimizes `complex` against the image corner 4-tuples `corners` (cell labels, the
/// `background` label standing for the exterior): adds the exterior, anneals, removes
/// the exterior and cleans with `min_cell_neighbors`. Corners naming a label absent from
/// the complex are ignored.
pub fn optimize_with_corners(
    complex: &AdjacencyComplex,
    corners: &[[u32; 4]],
    background: u32,
    options: &OptimizeOptions,
    progress: &Progress,
) -> Result<(AdjacencyComplex, OptimizeReport)> {
    optimize_with_targets(
        complex,
        corners,
        &PairTargets::default(),
        background,
        options,
        progress,
    )
}

/// The label pairs of the pair term ([`OptimizeOptions::omega_pairs`]) besides those of
/// the corners (the background label standing for the exterior).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PairTargets {
    /// Adjacent in the image (e.g. the image walls): an edge with them gains −1.
    pub adjacent: Vec<[u32; 2]>,
    /// Neither rewarded nor penalised, unless also adjacent (e.g. a cell cut by the image
    /// box with the exterior: the image cannot tell whether the mesh closes it there).
    pub neutral: Vec<[u32; 2]>,
}

/// [`optimize_with_corners`] with more image pairs for the pair term: the label pairs of
/// `corners` and `pairs.adjacent` are the image adjacencies the complex's edges are
/// compared with, `pairs.neutral` count for nothing.
pub fn optimize_with_targets(
    complex: &AdjacencyComplex,
    corners: &[[u32; 4]],
    pairs: &PairTargets,
    background: u32,
    options: &OptimizeOptions,
    progress: &Progress,
) -> Result<(AdjacencyComplex, OptimizeReport)> {
    optimize_evaluating(
        complex,
        corners,
        pairs,
        background,
        options,
        progress,
        Evaluation::Cached,
    )
}

/// [`optimize_with_targets`] with the candidates evaluated as `evaluation` says.
fn optimize_evaluating(
    complex: &AdjacencyComplex,
    corners: &[[u32; 4]],
    pairs: &PairTargets,
    background: u32,
    options: &OptimizeOptions,
    progress: &Progress,
    evaluation: Evaluation,
) -> Result<(AdjacencyComplex, OptimizeReport)> {
    options.validate()?;
    validate_complex(complex)?;
    let mut report = OptimizeReport::default();
    let inner = clean_tetrahedrization(&complex.tetrahedra, None);
    let mesh = TetMesh::with_exterior(&complex.positions, &inner)
        .map_err(|e| Error::invalid(format!("optimize: input complex: {}", e.message)))?;
    let corner_set = corner_keys(complex, corners, background, mesh.ext);
    let pair_set = pair_signs(&corner_set, complex, pairs, background, mesh.ext);
    report.corners = corner_set.len();
    report.matched_corners.0 = matched(&mesh, &corner_set);
    // Every triangulation of the small rings, the fans of the larger ones up to
    // FAN_TABLE_SIZE (larger rings compute their fans).
    let triangulations: Vec<moves::RingTriangulations> = (0..=FAN_TABLE_SIZE
        .max(options.exhaustive_ring_size))
        .map(|n| {
            if n <= options.exhaustive_ring_size {
                moves::polygon_triangulations(n)
            } else {
                moves::fan_triangulations(n)
            }
        })
        .collect();
    let mut rng = Rng::new(options.seed);
    let steps_per_cycle = steps_per_cycle(options);
    let mut annealer = Annealer::new(
        mesh,
        &corner_set,
        &pair_set,
        options,
        &triangulations,
        evaluation,
    );
    for cycle in 0..options.cycles {
        let mut temperature = options.initial_temperature;
        let mut flips = usize::MAX;
        let mut step = 0;
        while temperature > options.minimal_temperature && flips > 0 {
            temperature *= options.lambda;
            let removals = annealer.edge_removals(temperature, &mut rng)?;
            let triangle_flips = annealer.triangle_flips(temperature, &mut rng)?;
            flips = removals + triangle_flips;
            report.edge_removals += removals;
            report.triangle_flips += triangle_flips;
            report.steps += 1;
            step += 1;
            let fraction =
                (cycle as f64 + (step as f64 / steps_per_cycle).min(1.0)) / options.cycles as f64;
            progress.report("optimize", fraction)?;
        }
    }
    let mesh = annealer.mesh;
    report.matched_corners.1 = matched(&mesh, &corner_set);
    let tetrahedra = clean_tetrahedrization(&mesh.inner_tets(), Some(options.min_cell_neighbors));
    let result = AdjacencyComplex {
        labels: complex.labels.clone(),
        positions: complex.positions.clone(),
        tetrahedra,
    };
    Ok((result, report))
}

/// Rings up to this size find their fan triangulations in a table.
const FAN_TABLE_SIZE: usize = 24;

/// Number of temperature steps of a full cycle (for progress fractions).
fn steps_per_cycle(options: &OptimizeOptions) -> f64 {
    let ratio = options.minimal_temperature / options.initial_temperature;
    if ratio >= 1.0 {
        1.0
    } else {
        (ratio.ln() / options.lambda.ln()).ceil().max(1.0)
    }
}

fn validate_complex(complex: &AdjacencyComplex) -> Result<()> {
    let n = complex.positions.len();
    if complex.labels.len() != n {
        return Err(Error::invalid(format!(
            "optimize: {} labels for {n} positions",
            complex.labels.len()
        )));
    }
    if complex.positions.iter().flatten().any(|x| !x.is_finite()) {
        return Err(Error::invalid("optimize: non-finite cell position"));
    }
    let mut labels = complex.labels.clone();
    labels.sort_unstable();
    if labels.windows(2).any(|w| w[0] == w[1]) {
        return Err(Error::invalid("optimize: repeated cell label"));
    }
    Ok(())
}

/// The vertex of each cell label of `complex`.
fn label_vertices(complex: &AdjacencyComplex) -> FxMap<u32, u32> {
    complex
        .labels
        .iter()
        .enumerate()
        .map(|(i, &l)| (l, i as u32))
        .collect()
}

/// Image corners as packed sorted vertex 4-tuples.
fn corner_keys(
    complex: &AdjacencyComplex,
    corners: &[[u32; 4]],
    background: u32,
    ext: u32,
) -> FxSet<u128> {
    let index = label_vertices(complex);
    corners
        .iter()
        .filter_map(|c| {
            let mut t = [0u32; 4];
            for (slot, &label) in t.iter_mut().zip(c) {
                *slot = if label == background {
                    ext
                } else {
                    *index.get(&label)?
                };
            }
            t.sort_unstable();
            t.windows(2).all(|w| w[0] < w[1]).then(|| tet_key(t))
        })
        .collect()
}

/// The sign of each vertex pair of the pair term, by [`edge_key`] (pairs absent: +1): −1
/// for the pairs of the `corners` keys and `pairs.adjacent`, 0 for the other
/// `pairs.neutral`, over the labels in the complex (`background` as `ext`).
fn pair_signs(
    corners: &FxSet<u128>,
    complex: &AdjacencyComplex,
    pairs: &PairTargets,
    background: u32,
    ext: u32,
) -> FxMap<u64, f64> {
    let index = label_vertices(complex);
    let vertex = |l: u32| {
        if l == background {
            Some(ext)
        } else {
            index.get(&l).copied()
        }
    };
    let key = |p: &[u32; 2]| {
        let (a, b) = (vertex(p[0])?, vertex(p[1])?);
        (a != b).then(|| edge_key([a.min(b), a.max(b)]))
    };
    let mut out: FxMap<u64, f64> = FxMap::default();
    for k in pairs.neutral.iter().filter_map(key) {
        out.insert(k, 0.0);
    }
    for k in pairs.adjacent.iter().filter_map(key) {
        out.insert(k, -1.0);
    }
    for &c in corners {
        for e in tetmesh::edges(hash::tet_from_key(c)) {
            out.insert(edge_key(e), -1.0);
        }
    }
    out
}

fn matched(mesh: &TetMesh, corners: &FxSet<u128>) -> usize {
    mesh.all_tets()
        .into_iter()
        .filter(|&t| corners.contains(&tet_key(t)))
        .count()
}

/// How the passes evaluate their candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Evaluation {
    /// Keep each candidate's evaluation (and its move's validity) while it is up to date
    /// (see [`Annealer`]).
    Cached,
    /// Evaluate every candidate at every pass and test each move's validity when it is
    /// tried (the computation the cache must reproduce; for tests).
    #[cfg(test)]
    Fresh,
    /// [`Evaluation::Cached`], checking every kept evaluation and validity against a
    /// fresh one (an error when they differ; for tests).
    #[cfg(test)]
    Verify,
}

impl Evaluation {
    /// Whether evaluations and validities are kept while up to date.
    fn keeps(self) -> bool {
        match self {
            Evaluation::Cached => true,
            #[cfg(test)]
            Evaluation::Fresh => false,
            #[cfg(test)]
            Evaluation::Verify => true,
        }
    }

    /// Whether kept evaluations and validities are checked against fresh ones.
    fn verifies(self) -> bool {
        match self {
            Evaluation::Cached => false,
            #[cfg(test)]
            Evaluation::Fresh => false,
            #[cfg(test)]
            Evaluation::Verify => true,
        }
    }
}

/// A candidate's evaluation and what it depends on.
#[derive(Debug)]
struct Entry {
    /// The value of [`Annealer::clock`] at which the evaluation holds.
    time: u64,
    /// The value of [`Annealer::clock`] at which [`Entry::valid`] holds.
    valid_time: u64,
    /// The vertices it depends on (see [`moves::evaluate_edge_removal`]): the candidate's
    /// own `own` vertices first.
    deps: Vec<u32>,
    /// Number of the candidate's own vertices (2 for an edge, 3 for a triangle).
    own: usize,
    /// The evaluated move (`None`: nothing flippable).
    found: Option<Move>,
    /// [`moves::still_valid`] of the move at `valid_time`.
    valid: bool,
}

/// The annealing's state across its passes: the complex, a mutation clock, and for each
/// vertex the clock of the last change of a tetrahedron containing it ([`Annealer::stamps`])
/// and of its neighbour count or epidermal status, for each edge the clock of its last
/// appearance or disappearance, and the candidates' evaluations of the last pass of each
/// kind (sorted by candidate key).
///
/// An evaluation reads only (see [`moves::evaluate_edge_removal`]) the tetrahedra around
/// the candidate, the existence of edges (and, for a ring of 3, of the triangle) between
/// its vertices [`Entry::deps`], their neighbour counts and epidermal status (only to
/// choose and price a move: not when there is none), the normals of the candidate's own
/// vertices (only when the exterior is among them) and fixed data. It is kept, being then
/// bit for bit what a fresh evaluation would give, unless one of these may have changed
/// since: every own vertex but the exterior had a tetrahedron changed (those around the
/// candidate are among them), an edge between two of its vertices appeared or disappeared
/// (both had a tetrahedron changed, the exterior aside), all of a 3-ring's vertices but the
/// exterior had a tetrahedron changed, one of its vertices had its neighbour count or
/// status changed (for a move), or an own vertex had a tetrahedron changed with the
/// exterior among the vertices. The validity of a move ([`moves::still_valid`]) reads only
/// simplices of two or more of its vertices (exterior included), so it is kept while fewer
/// than two of them had a tetrahedron changed; otherwise it is tested again. The result is
/// that of evaluating every candidate at every pass.
struct Annealer<'a> {
    mesh: TetMesh,
    corners: &'a FxSet<u128>,
    pairs: &'a FxMap<u64, f64>,
    options: &'a OptimizeOptions,
    triangulations: &'a [moves::RingTriangulations],
    evaluation: Evaluation,
    /// Number of moves applied.
    clock: u64,
    /// The clock after the last move that added or removed a tetrahedron of each vertex.
    stamps: Vec<u64>,
    /// The clock after the last move that changed each vertex's neighbour count or
    /// epidermal status (an edge of it appeared or disappeared).
    count_stamps: Vec<u64>,
    /// The clock after the last move that made each edge (by key) appear or disappear.
    edge_flips: FxMap<u64, u64>,
    /// The clock after the last move that added or removed a tetrahedron of each edge.
    edge_touches: FxMap<u64, u64>,
    edges: Vec<(u64, Entry)>,
    triangles: Vec<(u128, Entry)>,
}

/// The evaluation of the candidate with key `K`.
type Evaluate<K> = fn(&TetMesh, &EnergyContext, K, &mut Vec<u32>) -> Option<Move>;

/// The work a candidate's entry needs at the start of a pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Work {
    /// None: kept as it is.
    Keep,
    /// Its move's validity is tested again.
    Validate,
    /// It is evaluated.
    Evaluate,
}

/// What the parallel work of a pass found for an entry.
enum Done {
    Validity(bool),
    Evaluation(Entry),
}

impl<'a> Annealer<'a> {
    fn new(
        mut mesh: TetMesh,
        corners: &'a FxSet<u128>,
        pairs: &'a FxMap<u64, f64>,
        options: &'a OptimizeOptions,
        triangulations: &'a [moves::RingTriangulations],
        evaluation: Evaluation,
    ) -> Self {
        let stamps = vec![0; mesh.positions.len()];
        mesh.take_flipped_edges();
        Annealer {
            mesh,
            corners,
            pairs,
            options,
            triangulations,
            evaluation,
            clock: 0,
            count_stamps: stamps.clone(),
            stamps,
            edge_flips: FxMap::default(),
            edge_touches: FxMap::default(),
            edges: Vec::new(),
            triangles: Vec::new(),
        }
    }

    /// Whether the evaluation of `entry` still holds (see [`Annealer`]).
    fn up_to_date(&self, entry: &Entry) -> bool {
        let ext = self.mesh.ext;
        let time = entry.time;
        let changed = |v: u32| v != ext && self.stamps[v as usize] > time;
        if !entry.deps.iter().any(|&v| changed(v)) {
            return true;
        }
        let (own, ring) = entry.deps.split_at(entry.own.min(entry.deps.len()));
        // The tetrahedra around the candidate.
        if own.iter().all(|&v| v == ext || changed(v)) {
            return false;
        }
        // The normals of the own vertices (read when the exterior is a vertex).
        let exterior = entry.deps.contains(&ext);
        if exterior && own.iter().any(|&v| changed(v)) {
            return false;
        }
        // Neighbour counts and epidermal status (read to choose and price a move).
        if entry.found.is_some()
            && entry
                .deps
                .iter()
                .any(|&v| v != ext && self.count_stamps[v as usize] > time)
        {
            return false;
        }
        // A 3-ring's triangle.
        if ring.len() == 3 && ring.iter().all(|&v| v == ext || changed(v)) {
            return false;
        }
        // Edges between two vertices.
        let flipped = |a: u32, b: u32| {
            let key = edge_key(tetmesh::sort2(a, b));
            self.edge_flips.get(&key).is_some_and(|&t| t > time)
        };
        for (i, &a) in entry.deps.iter().enumerate() {
            if !changed(a) {
                continue;
            }
            if exterior && flipped(a, ext) {
                return false;
            }
            for &b in &entry.deps[i + 1..] {
                if changed(b) && flipped(a, b) {
                    return false;
                }
            }
        }
        true
    }

    /// Whether the validity of the move of `entry` still holds: no edge between two of its
    /// vertices (the exterior included) had a tetrahedron added or removed since its test
    /// (every simplex the test reads has two or more of its vertices, and a change of the
    /// tetrahedra containing it touches each of its edges and stamps its vertices).
    fn validity_kept(&self, entry: &Entry) -> bool {
        let time = entry.valid_time;
        let changed = |v: &&u32| self.stamps[**v as usize] > time;
        let mut dirty = entry.deps.iter().filter(changed);
        let Some(_) = dirty.next() else {
            return true;
        };
        if dirty.next().is_none() {
            return true;
        }
        let dirty: Vec<u32> = entry.deps.iter().filter(changed).copied().collect();
        dirty.iter().enumerate().all(|(i, &a)| {
            dirty[i + 1..].iter().all(|&b| {
                let key = edge_key(tetmesh::sort2(a, b));
                self.edge_touches.get(&key).is_none_or(|&t| t <= time)
            })
        })
    }

    /// The entries of `keys` (sorted; candidates with `own` vertices): those of `old`
    /// (sorted) that are up to date, their validity tested again where it may have
    /// changed, the others evaluated; the tests and evaluations run in parallel, in key
    /// order (so independent of the thread count).
    fn refresh<K: Copy + Ord + Send + Sync>(
        &self,
        old: Vec<(K, Entry)>,
        keys: Vec<K>,
        own: usize,
        evaluate: Evaluate<K>,
    ) -> Result<Vec<(K, Entry)>> {
        let keep = self.evaluation.keeps();
        let verify = self.evaluation.verifies();
        let now = self.clock;
        let mut out: Vec<(K, Option<Entry>)> = Vec::with_capacity(keys.len());
        let mut work: Vec<(usize, Work)> = Vec::new();
        let mut old = old.into_iter().peekable();
        for k in keys {
            while old.next_if(|(o, _)| *o < k).is_some() {}
            let kept = old
                .next_if(|(o, e)| *o == k && keep && self.up_to_date(e))
                .map(|(_, e)| e);
            let todo = match kept {
                Some(mut e) => {
                    e.time = now;
                    let todo = if e.found.is_some() && !self.validity_kept(&e) {
                        Work::Validate
                    } else {
                        e.valid_time = now;
                        Work::Keep
                    };
                    out.push((k, Some(e)));
                    todo
                }
                None => {
                    out.push((k, None));
                    Work::Evaluate
                }
            };
            if todo != Work::Keep || verify {
                work.push((out.len() - 1, if verify { Work::Evaluate } else { todo }));
            }
        }
        if work.is_empty() {
            return Ok(out.into_iter().filter_map(|(k, e)| Some((k, e?))).collect());
        }
        let normals = if work.iter().any(|w| w.1 == Work::Evaluate) {
            self.mesh.vertex_normals()
        } else {
            Vec::new()
        };
        let ctx = EnergyContext {
            corners: self.corners,
            options: self.options,
            normals: &normals,
            triangulations: self.triangulations,
            pairs: self.pairs,
        };
        let mesh = &self.mesh;
        let done: Vec<Done> = work
            .par_iter()
            .map(|&(i, todo)| match (todo, &out[i].1) {
                (Work::Validate, Some(Entry { found: Some(m), .. })) => {
                    Done::Validity(moves::still_valid(mesh, m))
                }
                _ => {
                    let mut deps = Vec::new();
                    let found = evaluate(mesh, &ctx, out[i].0, &mut deps);
                    let valid = found.as_ref().is_some_and(|m| moves::still_valid(mesh, m));
                    Done::Evaluation(Entry {
                        time: now,
                        valid_time: now,
                        deps,
                        own,
                        found,
                        valid,
                    })
                }
            })
            .collect();
        for ((i, _), done) in work.into_iter().zip(done) {
            let slot = &mut out[i].1;
            match (done, slot) {
                (Done::Validity(valid), Some(kept)) => {
                    kept.valid = valid;
                    kept.valid_time = now;
                }
                (Done::Evaluation(fresh), Some(kept)) => {
                    // Verifying: a kept entry (its validity kept or tested again now).
                    let valid_now = kept.valid_time == now || self.validity_kept(kept);
                    if kept.found != fresh.found || (valid_now && kept.valid != fresh.valid) {
                        return Err(Error::new(
                            ErrorKind::Algorithm,
                            format!(
                                "optimize: a kept evaluation is out of date: {kept:?}, fresh {fresh:?}"
                            ),
                        ));
                    }
                    if !valid_now {
                        kept.valid = fresh.valid;
                        kept.valid_time = now;
                    }
                }
                (done, slot) => {
                    if let Done::Evaluation(fresh) = done {
                        *slot = Some(fresh);
                    }
                }
            }
        }
        Ok(out.into_iter().filter_map(|(k, e)| Some((k, e?))).collect())
    }

    /// The indices of the entries with a move by ascending ΔE, ties in key order.
    fn order<K>(entries: &[(K, Entry)]) -> Vec<usize> {
        let mut order: Vec<(f64, usize)> = entries
            .iter()
            .enumerate()
            .filter_map(|(i, (_, e))| e.found.as_ref().map(|m| (m.delta_energy, i)))
            .collect();
        // Unique keys: the same order at any thread count.
        order.par_sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        order.into_iter().map(|(_, i)| i).collect()
    }

    /// The edge-removal pass at `temperature`; returns the number of accepted moves.
    fn edge_removals(&mut self, temperature: f64, rng: &mut Rng) -> Result<usize> {
        let old = std::mem::take(&mut self.edges);
        let entries = self.refresh(old, self.mesh.edge_keys(), 2, |mesh, ctx, k, deps| {
            moves::evaluate_edge_removal(mesh, ctx, hash::edge_from_key(k), deps)
        })?;
        let mut touched: FxSet<u64> = FxSet::default();
        let mut accepted = 0;
        for i in Self::order(&entries) {
            let entry = &entries[i].1;
            let Some(m) = &entry.found else {
                continue;
            };
            let MoveKind::EdgeRemoval(e) = m.kind else {
                continue;
            };
            if touched.contains(&edge_key(e)) || !self.try_apply(entry, m, temperature, rng)? {
                continue;
            }
            touched.extend(moves::touched_edges(m).map(edge_key));
            accepted += 1;
        }
        self.edges = entries;
        self.check()?;
        Ok(accepted)
    }

    /// The 2→3 triangle flip pass at `temperature`; returns the number of accepted moves.
    fn triangle_flips(&mut self, temperature: f64, rng: &mut Rng) -> Result<usize> {
        let old = std::mem::take(&mut self.triangles);
        let entries = self.refresh(old, self.mesh.triangle_keys(), 3, |mesh, ctx, k, deps| {
            moves::evaluate_triangle_flip(mesh, ctx, hash::triangle_from_key(k), deps)
        })?;
        let mut touched: FxSet<u128> = FxSet::default();
        let mut accepted = 0;
        for i in Self::order(&entries) {
            let entry = &entries[i].1;
            let Some(m) = &entry.found else {
                continue;
            };
            let MoveKind::TriangleFlip(f) = m.kind else {
                continue;
            };
            if touched.contains(&triangle_key(f)) || !self.try_apply(entry, m, temperature, rng)? {
                continue;
            }
            touched.extend(moves::touched_triangles(m).map(triangle_key));
            accepted += 1;
        }
        self.triangles = entries;
        self.check()?;
        Ok(accepted)
    }

    /// Whether the move of `entry` is still valid ([`moves::still_valid`], kept when
    /// [`Annealer::validity_kept`]).
    fn still_valid(&self, entry: &Entry, m: &Move) -> Result<bool> {
        if !self.evaluation.keeps() || !self.validity_kept(entry) {
            return Ok(moves::still_valid(&self.mesh, m));
        }
        if self.evaluation.verifies() && moves::still_valid(&self.mesh, m) != entry.valid {
            return Err(Error::new(
                ErrorKind::Algorithm,
                format!("optimize: a kept validity is out of date: {entry:?}"),
            ));
        }
        Ok(entry.valid)
    }

    /// Applies `m` (the move of `entry`) if it is still valid and passes the Metropolis
    /// test (u < exp(−ΔE/T), ΔE with the neighbour prior re-evaluated now).
    fn try_apply(
        &mut self,
        entry: &Entry,
        m: &Move,
        temperature: f64,
        rng: &mut Rng,
    ) -> Result<bool> {
        if !self.still_valid(entry, m)? {
            return Ok(false);
        }
        // The neighbour prior now: that of the evaluation while the counts and status of
        // the ends of the move's edges are unchanged (the same sum, so the same bits).
        let ext = self.mesh.ext;
        let counts_kept = self.evaluation.keeps()
            && m.removed_edges
                .iter()
                .chain(&m.created_edges)
                .flatten()
                .all(|&v| v == ext || self.count_stamps[v as usize] <= entry.time);
        let delta = if counts_kept && !self.evaluation.verifies() {
            m.delta_energy
        } else {
            let delta = m.delta_local
                + self.options.omega_adjacency
                    * moves::prior_delta(
                        &self.mesh,
                        self.options,
                        &m.removed_edges,
                        &m.created_edges,
                    );
            if counts_kept && delta.to_bits() != m.delta_energy.to_bits() {
                return Err(Error::new(
                    ErrorKind::Algorithm,
                    format!("optimize: a kept ΔE is out of date: {m:?}, now {delta}"),
                ));
            }
            delta
        };
        let u = rng.next_f64();
        if u >= (-delta / temperature).exp() {
            return Ok(false);
        }
        self.clock += 1;
        for &(id, t) in &m.old {
            self.mesh.remove_tet(id);
            for v in t {
                self.stamps[v as usize] = self.clock;
            }
            for e in tetmesh::edges(t) {
                self.edge_touches.insert(edge_key(e), self.clock);
            }
        }
        for &t in &m.new {
            self.mesh.add_tet(t).map_err(|e| {
                Error::new(
                    ErrorKind::Algorithm,
                    format!("optimize: move failed: {}", e.message),
                )
            })?;
            for v in t {
                self.stamps[v as usize] = self.clock;
            }
            for e in tetmesh::edges(t) {
                self.edge_touches.insert(edge_key(e), self.clock);
            }
        }
        for key in self.mesh.take_flipped_edges() {
            self.edge_flips.insert(key, self.clock);
            for v in hash::edge_from_key(key) {
                if v != ext {
                    self.count_stamps[v as usize] = self.clock;
                }
            }
        }
        Ok(true)
    }

    /// With `check_invariants`: the closed complex's incidences and closedness, and
    /// [`crate::complex::check_tetrahedra`] on the inner tetrahedra (simplicial, manifold,
    /// no overlap).
    fn check(&self) -> Result<()> {
        if self.options.check_invariants {
            self.mesh.check()?;
            let positions = &self.mesh.positions[..self.mesh.ext as usize];
            crate::complex::check_tetrahedra(&self.mesh.inner_tets(), positions)?;
        }
        Ok(())
    }
}
