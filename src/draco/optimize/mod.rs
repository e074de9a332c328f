//! DRACO adjacency-complex optimization (paper §2.3.1, reference §3.3–3.4): the inner
//! adjacency tetrahedrization is closed with the exterior as a virtual cell, then
//! improved by simulated annealing over edge removals (n → 2n − 4, 3→2 included) and
//! 2→3 triangle flips, with the energy
//! E = ω_image·E_image + ω_adjacency·E_prior + ω_geometry·E_geometry + ω_pairs·E_pairs
//! (image 4-tuples matched, neighbour-count prior, tetrahedron shape, and — not in the
//! reference — edges that are not image adjacencies minus edges that are, the pairs the
//! cell 2-adjacency and the wall recall compare), and finally opened again and cleaned.
//!
//! Determinism: candidate energies are computed in parallel but collected in the order
//! of the sorted candidates; the acceptance loop and its random draws (one
//! [`Rng`](crate::rng::Rng) seeded by [`OptimizeOptions::seed`]) are sequential, so the
//! result depends only on the input and the seed, not on the thread count.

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
    options.validate()?;
    validate_complex(complex)?;
    let mut report = OptimizeReport::default();
    let inner = clean_tetrahedrization(&complex.tetrahedra, None);
    let mut mesh = TetMesh::with_exterior(&complex.positions, &inner)
        .map_err(|e| Error::invalid(format!("optimize: input complex: {}", e.message)))?;
    let corner_set = corner_keys(complex, corners, background, mesh.ext);
    let pair_set = pair_signs(&corner_set, complex, pairs, background, mesh.ext);
    report.corners = corner_set.len();
    report.matched_corners.0 = matched(&mesh, &corner_set);
    let triangulations: Vec<moves::RingTriangulations> = (0..=options.exhaustive_ring_size)
        .map(moves::polygon_triangulations)
        .collect();
    let mut rng = Rng::new(options.seed);
    let steps_per_cycle = steps_per_cycle(options);
    for cycle in 0..options.cycles {
        let mut temperature = options.initial_temperature;
        let mut flips = usize::MAX;
        let mut step = 0;
        while temperature > options.minimal_temperature && flips > 0 {
            temperature *= options.lambda;
            let mut pass = Pass {
                mesh: &mut mesh,
                corners: &corner_set,
                pairs: &pair_set,
                options,
                triangulations: &triangulations,
                temperature,
                rng: &mut rng,
            };
            let removals = pass.edge_removals()?;
            let triangle_flips = pass.triangle_flips()?;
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
    report.matched_corners.1 = matched(&mesh, &corner_set);
    let tetrahedra = clean_tetrahedrization(&mesh.inner_tets(), Some(options.min_cell_neighbors));
    let result = AdjacencyComplex {
        labels: complex.labels.clone(),
        positions: complex.positions.clone(),
        tetrahedra,
    };
    Ok((result, report))
}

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

/// One temperature step's state.
struct Pass<'a> {
    mesh: &'a mut TetMesh,
    corners: &'a FxSet<u128>,
    pairs: &'a FxMap<u64, f64>,
    options: &'a OptimizeOptions,
    triangulations: &'a [moves::RingTriangulations],
    temperature: f64,
    rng: &'a mut Rng,
}

impl Pass<'_> {
    /// Evaluates `candidates` with `evaluate` in parallel, in candidate order, then
    /// sorts by ascending ΔE (stable, so ties keep the candidate order).
    fn evaluate<C: Sync + Copy>(
        &self,
        candidates: &[C],
        evaluate: impl Fn(&TetMesh, &EnergyContext, C) -> Option<Move> + Sync,
    ) -> Vec<Move> {
        let normals = self.mesh.vertex_normals();
        let ctx = EnergyContext {
            corners: self.corners,
            options: self.options,
            normals: &normals,
            triangulations: self.triangulations,
            pairs: self.pairs,
        };
        let mesh: &TetMesh = self.mesh;
        let mut moves: Vec<Move> = candidates
            .par_iter()
            .filter_map(|&c| evaluate(mesh, &ctx, c))
            .collect();
        moves.sort_by(|a, b| a.delta_energy.total_cmp(&b.delta_energy));
        moves
    }

    /// The edge-removal pass; returns the number of accepted moves.
    fn edge_removals(&mut self) -> Result<usize> {
        let candidates = self.mesh.sorted_edges();
        let moves = self.evaluate(&candidates, moves::evaluate_edge_removal);
        let mut touched: FxSet<u64> = FxSet::default();
        let mut accepted = 0;
        for m in moves {
            let MoveKind::EdgeRemoval(e) = m.kind else {
                continue;
            };
            if touched.contains(&edge_key(e)) || !self.try_apply(&m)? {
                continue;
            }
            touched.extend(moves::touched_edges(&m).map(edge_key));
            accepted += 1;
        }
        self.check()?;
        Ok(accepted)
    }

    /// The 2→3 triangle flip pass; returns the number of accepted moves.
    fn triangle_flips(&mut self) -> Result<usize> {
        let candidates = self.mesh.sorted_triangles();
        let moves = self.evaluate(&candidates, moves::evaluate_triangle_flip);
        let mut touched: FxSet<u128> = FxSet::default();
        let mut accepted = 0;
        for m in moves {
            let MoveKind::TriangleFlip(f) = m.kind else {
                continue;
            };
            if touched.contains(&triangle_key(f)) || !self.try_apply(&m)? {
                continue;
            }
            touched.extend(moves::touched_triangles(&m).map(triangle_key));
            accepted += 1;
        }
        self.check()?;
        Ok(accepted)
    }

    /// Applies `m` if it is still valid and passes the Metropolis test
    /// (u < exp(−ΔE/T), ΔE with the neighbour prior re-evaluated now).
    fn try_apply(&mut self, m: &Move) -> Result<bool> {
        if !moves::still_valid(self.mesh, m) {
            return Ok(false);
        }
        let delta = m.delta_local
            + self.options.omega_adjacency
                * moves::prior_delta(self.mesh, self.options, &m.removed_edges, &m.created_edges);
        let u = self.rng.next_f64();
        if u >= (-delta / self.temperature).exp() {
            return Ok(false);
        }
        for &(id, _) in &m.old {
            self.mesh.remove_tet(id);
        }
        for &t in &m.new {
            self.mesh.add_tet(t).map_err(|e| {
                Error::new(
                    ErrorKind::Algorithm,
                    format!("optimize: move failed: {}", e.message),
                )
            })?;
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
