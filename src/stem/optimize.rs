//! The STEM optimization loop (reference §5, `optimize_topomesh`): iterative vertex
//! displacement under the weighted forces of [`super::forces`], each displacement clipped
//! to a step that shrinks every iteration, matched corners interpolated towards their
//! image positions, the moves checked by the embedding guard ([`super::guard`]) in batches
//! of [`OptimizeOptions::guard_every`] passes, and optional greedy edge flips inside the
//! walls after each guarded batch.
//!
//! Schedule (reference): `iterations + 1` passes; at pass i the step limit is
//! σ₀·0.95^i, the regularization weight ramps linearly from 0 to its maximum over the
//! iterations, and a matched corner sits at ((K − i − 1)·x₀ + (i + 1)·x_image)/K, reaching
//! its image position at the last pass (K = iterations + 1).
//!
//! Guarded batches: the guard checks the positions reached after `guard_every` passes
//! against those before them (and always after the last pass), so the mesh is embedded at
//! the end of every batch, not inside one. Checking every pass (`guard_every` 1) costs the
//! most and does not give better meshes: a move that crosses a wall for a pass or two is
//! often undone by the next passes' forces, and checked one pass at a time it is shortened
//! for good (p194-t2: 27,800 moves undone at 1, 2,550 at 7, the ten estimators within
//! 0.001; the guard's time 4.7 → 0.5 s under the same load).

use std::time::Instant;

use super::forces::{AttachTargets, Attachment, ForceField, ForceWeights};
use super::guard::{GuardStats, apply_moves};
use super::skeleton::Skeleton;
use crate::Result;
use crate::geometry::vec::{Vec3, add, norm, scale};
use crate::mesh::TissueMesh;
use crate::mesh::intersections::crossings_involving;
use crate::progress::Progress;

/// Parameters of [`optimize`], with the reference defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeOptions {
    /// Number of iterations (reference 20; the loop runs one more pass).
    pub iterations: usize,
    /// Initial step limit σ₀ in µm (reference `sigma_deformation` √3/4).
    pub sigma: f64,
    /// Factor applied to the step limit each pass (reference 0.95).
    pub sigma_decay: f64,
    /// Gaussian width of the Taubin weights, µm (reference 10).
    pub taubin_sigma: f64,
    /// Force weights; `regularization` is the maximum of the ramp.
    pub weights: ForceWeights,
    /// Largest distance (µm) at which an image target attracts a vertex.
    pub attach_max_distance: f64,
    /// Longest ray (µm) along its outward normal to its cell's surface that gives an
    /// outer-wall vertex its image target (`stem::surface::ImageTargets`; 0 or no ray hit:
    /// the nearest point within `attach_max_distance`). Default 4 µm: seg_2_ok's image
    /// accuracy 0.920 → 0.925 after a projection along rays of 10 µm; 10 µm gives the same
    /// for 20 % more optimization time.
    pub attach_ray_distance: f64,
    /// Passes whose moves the embedding guard checks together (≥ 1; 1 checks every pass).
    /// Default 7: three guarded batches in the reference's 21 passes.
    pub guard_every: usize,
    /// The image targets are queried afresh every this many passes (≥ 1; 1: every pass),
    /// and in between slid along with the wall vertices ([`super::forces::Attachment`]).
    /// Default 2.
    pub attach_every: usize,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions {
            iterations: 20,
            sigma: 3f64.sqrt() / 4.0,
            sigma_decay: 0.95,
            taubin_sigma: 10.0,
            weights: ForceWeights {
                taubin: 0.65,
                laplacian: 0.7,
                planarization: 0.27,
                epidermis_planarization: 0.05,
                convexity: 0.06,
                regularization: 0.01,
                image: 1.0,
            },
            attach_max_distance: 2.0,
            attach_ray_distance: 4.0,
            guard_every: 7,
            attach_every: 2,
        }
    }
}

/// What [`optimize`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OptimizeReport {
    /// Passes run.
    pub passes: usize,
    /// The embedding guard's counts over all passes.
    pub guard: GuardStats,
    /// Edge flips made between passes.
    pub flips: usize,
    /// Mean displacement per pass and vertex, µm (last pass).
    pub last_mean_step: f64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Seconds spent computing forces, in the embedding guard, and flipping.
    pub stage_seconds: [f64; 3],
}

/// Flips between passes: called with the mesh after each guarded batch, returns the number of
/// flips made (the mesh's triangles may change, its vertices do not).
pub type FlipStep<'a> = dyn FnMut(&mut TissueMesh, &[bool]) -> usize + 'a;

/// Optimizes the vertex positions of `mesh` in place (see the module documentation).
/// `fixed[v]` vertices never move; `corners` are (vertex, image position) pairs moved by
/// interpolation; `tolerated` are the intersecting triangle pairs the mesh starts with
/// (updated: the ones still intersecting at the end). Cancellable through `progress`
/// (the mesh is then left as the last guarded batch made it, embedded: callers that
/// promise an unchanged mesh work on a copy).
#[allow(clippy::too_many_arguments)]
pub fn optimize(
    mesh: &mut TissueMesh,
    fixed: &[bool],
    corners: &[(u32, Vec3)],
    targets: Option<&dyn AttachTargets>,
    options: &OptimizeOptions,
    tolerated: &mut Vec<[u32; 2]>,
    mut flips: Option<&mut FlipStep>,
    progress: &Progress,
) -> Result<OptimizeReport> {
    let start = Instant::now();
    let mut report = OptimizeReport::default();
    let passes = options.iterations + 1;
    let initial: Vec<(u32, Vec3, Vec3)> = corners
        .iter()
        .map(|&(v, p)| (v, mesh.vertices[v as usize], p))
        .collect();
    let mut pinned = fixed.to_vec();
    for &(v, _) in corners {
        pinned[v as usize] = true;
    }
    let mut topo = mesh.topology();
    let mut skeleton = Skeleton::new(mesh, &topo, Some(&pinned));
    let guard_every = options.guard_every.max(1);
    // The positions before the current batch of unguarded passes.
    let mut batch_start: Option<Vec<Vec3>> = None;
    // The image targets of the last pass.
    let mut attachment: Option<Attachment> = None;
    for pass in 0..passes {
        if let Err(e) = progress.report("stem optimize", pass as f64 / passes as f64) {
            // Cancelled inside a batch: back to its (embedded) start.
            if let Some(start) = batch_start {
                mesh.vertices = start;
            }
            return Err(e);
        }
        let sigma = options.sigma * options.sigma_decay.powi(pass as i32);
        let mut weights = options.weights;
        let ramp = if options.iterations == 0 {
            1.0
        } else {
            ((pass + 1) as f64 / options.iterations as f64).min(1.0)
        };
        weights.regularization *= ramp;
        let t = Instant::now();
        let forces = {
            let field = ForceField::new(mesh, &topo, &skeleton);
            let taubin = field.taubin(options.taubin_sigma);
            attachment = targets.filter(|_| weights.image != 0.0).map(|t| {
                let fresh = pass % options.attach_every.max(1) == 0;
                let previous = attachment.as_ref().filter(|_| !fresh);
                field.attachment(t, options.attach_max_distance, previous)
            });
            field.total(&weights, &taubin, &pinned, attachment.as_ref())
        };
        let mut proposed: Vec<Vec3> = mesh
            .vertices
            .iter()
            .zip(&forces)
            .map(|(&x, &f)| add(x, clip(f, sigma)))
            .collect();
        let k = passes as f64;
        for &(v, x0, xi) in &initial {
            let s = (pass + 1) as f64 / k;
            proposed[v as usize] = add(scale(x0, 1.0 - s), scale(xi, s));
        }
        report.stage_seconds[0] += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let before = mesh.vertices.clone();
        let guarded = (pass + 1) % guard_every == 0 || pass + 1 == passes;
        if guarded {
            if let Some(start) = batch_start.take() {
                mesh.vertices = start;
            }
            report.guard.add(apply_moves(
                mesh,
                &topo.vertex_triangles,
                &proposed,
                tolerated,
            ));
        } else {
            batch_start.get_or_insert_with(|| mesh.vertices.clone());
            mesh.vertices.clone_from(&proposed);
        }
        report.stage_seconds[1] += t.elapsed().as_secs_f64();
        let t = Instant::now();
        report.last_mean_step = before
            .iter()
            .zip(&mesh.vertices)
            .map(|(a, b)| norm(crate::geometry::vec::sub(*a, *b)))
            .sum::<f64>()
            / before.len().max(1) as f64;
        if let (Some(flip), true) = (flips.as_mut(), guarded) {
            let old_tolerated_vertices = tolerated_vertices(mesh, tolerated);
            let made = flip(mesh, &pinned);
            if made > 0 {
                report.flips += made;
                topo = mesh.topology();
                skeleton = Skeleton::new(mesh, &topo, Some(&pinned));
                // Triangle indices may have changed: find the tolerated pairs again.
                let mut around: Vec<u32> = old_tolerated_vertices
                    .iter()
                    .flat_map(|&v| topo.vertex_triangles.row(v as usize).iter().copied())
                    .collect();
                around.sort_unstable();
                around.dedup();
                *tolerated = crossings_involving(mesh, &around);
            }
        }
        report.stage_seconds[2] += t.elapsed().as_secs_f64();
        report.passes += 1;
    }
    progress.report("stem optimize", 1.0)?;
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// `v` shortened to at most `limit` long.
fn clip(v: Vec3, limit: f64) -> Vec3 {
    let n = norm(v);
    if n > limit { scale(v, limit / n) } else { v }
}

/// The vertices of the triangles of the tolerated pairs (sorted, unique).
fn tolerated_vertices(mesh: &TissueMesh, tolerated: &[[u32; 2]]) -> Vec<u32> {
    let mut v: Vec<u32> = tolerated
        .iter()
        .flatten()
        .flat_map(|&t| mesh.triangles[t as usize])
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec::{distance, normalize};
    use crate::mesh::intersections::crossing_triangle_pairs;
    use crate::mesh::invariants;
    use crate::mesh::test_meshes::icosphere;

    /// Targets on a sphere of radius `r` around the origin.
    struct Sphere(f64);

    impl AttachTargets for Sphere {
        fn wall(&self, _: [u32; 2], x: Vec3, max: f64) -> Option<Vec3> {
            let p = scale(normalize(x), self.0);
            (distance(p, x) <= max).then_some(p)
        }
        fn junction(&self, pair: [u32; 3], x: Vec3, max: f64) -> Option<Vec3> {
            self.wall([pair[0], pair[1]], x, max)
        }
    }

    fn radius_error(mesh: &TissueMesh, r: f64) -> f64 {
        mesh.vertices
            .iter()
            .map(|&x| (norm(x) - r).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn attachment_pulls_a_sphere_onto_a_larger_one_without_crossings() {
        let mut mesh = icosphere(2.0, [0.0; 3], 3, 2);
        let fixed = vec![false; mesh.vertices.len()];
        let options = OptimizeOptions {
            weights: ForceWeights {
                image: 1.0,
                ..OptimizeOptions::default().weights
            },
            ..OptimizeOptions::default()
        };
        let mut tolerated = Vec::new();
        let report = optimize(
            &mut mesh,
            &fixed,
            &[],
            Some(&Sphere(2.5)),
            &options,
            &mut tolerated,
            None,
            &Progress::none(),
        )
        .unwrap();
        assert_eq!(report.passes, 21);
        invariants::check(&mesh).unwrap();
        assert!(crossing_triangle_pairs(&mesh).is_empty());
        let err = radius_error(&mesh, 2.5);
        assert!(err < 0.1, "max radius error {err}");
        // Without the attachment, smoothing and convexity keep it near radius 2.
        let mut plain = icosphere(2.0, [0.0; 3], 3, 2);
        optimize(
            &mut plain,
            &fixed,
            &[],
            None,
            &options,
            &mut tolerated,
            None,
            &Progress::none(),
        )
        .unwrap();
        assert!(radius_error(&plain, 2.5) > 0.3);
        // Querying the targets every third pass (sliding them in between) pulls it on too.
        let mut sparse = icosphere(2.0, [0.0; 3], 3, 2);
        let every_third = OptimizeOptions {
            attach_every: 3,
            ..options.clone()
        };
        optimize(
            &mut sparse,
            &fixed,
            &[],
            Some(&Sphere(2.5)),
            &every_third,
            &mut tolerated,
            None,
            &Progress::none(),
        )
        .unwrap();
        assert_ne!(sparse.vertices, mesh.vertices);
        let sparse_err = radius_error(&sparse, 2.5);
        assert!(
            sparse_err < 0.1,
            "every third pass: max radius error {sparse_err}"
        );
    }

    #[test]
    fn corners_reach_their_image_positions_and_fixed_vertices_stay() {
        let mut mesh = icosphere(2.0, [0.0; 3], 2, 2);
        let mut fixed = vec![false; mesh.vertices.len()];
        fixed[3] = true;
        let target = add(mesh.vertices[0], [0.1, -0.05, 0.02]);
        let x3 = mesh.vertices[3];
        let mut tolerated = Vec::new();
        optimize(
            &mut mesh,
            &fixed,
            &[(0, target)],
            None,
            &OptimizeOptions::default(),
            &mut tolerated,
            None,
            &Progress::none(),
        )
        .unwrap();
        assert_eq!(mesh.vertices[3], x3);
        assert!(distance(mesh.vertices[0], target) < 1e-12);
    }

    #[test]
    fn same_result_with_one_and_two_threads() {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let mut mesh = icosphere(2.0, [0.0; 3], 3, 2);
                    // A bumpy start.
                    for (i, v) in mesh.vertices.iter_mut().enumerate() {
                        let s = 1.0 + 0.05 * ((i * 7919 % 13) as f64 / 13.0 - 0.5);
                        *v = scale(*v, s);
                    }
                    let fixed = vec![false; mesh.vertices.len()];
                    let mut tolerated = Vec::new();
                    optimize(
                        &mut mesh,
                        &fixed,
                        &[],
                        Some(&Sphere(2.2)),
                        &OptimizeOptions::default(),
                        &mut tolerated,
                        None,
                        &Progress::none(),
                    )
                    .unwrap();
                    mesh
                })
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn a_cancel_inside_a_batch_leaves_the_mesh_as_the_last_guarded_batch_made_it() {
        let run = |stop_at: f64| {
            let mut mesh = icosphere(2.0, [0.0; 3], 2, 2);
            let fixed = vec![false; mesh.vertices.len()];
            let stop = move |_: &str, f: f64| f < stop_at;
            let mut tolerated = Vec::new();
            let options = OptimizeOptions {
                guard_every: 7,
                ..OptimizeOptions::default()
            };
            let result = optimize(
                &mut mesh,
                &fixed,
                &[],
                Some(&Sphere(2.4)),
                &options,
                &mut tolerated,
                None,
                &Progress::new(&stop),
            );
            assert!(result.is_err());
            mesh
        };
        // Cancelled at the start of pass 7 (7/21 ≥ 0.3), right after the first batch, and
        // at pass 9 (9/21 ≥ 0.4), inside the second: the same mesh.
        let after_batch = run(0.3);
        assert_ne!(after_batch, icosphere(2.0, [0.0; 3], 2, 2));
        assert_eq!(run(0.4), after_batch);
    }

    #[test]
    fn batched_guard_keeps_a_sphere_pulled_into_its_neighbour_embedded() {
        // Two spheres 0.3 apart; the attachment pulls the first onto a sphere of radius
        // 2.6 around its centre, deep into the second.
        let mut mesh = icosphere(2.0, [0.0; 3], 3, 2);
        let other = icosphere(2.0, [4.3, 0.0, 0.0], 3, 3);
        let n = mesh.vertices.len() as u32;
        mesh.vertices.extend(other.vertices);
        mesh.triangles
            .extend(other.triangles.iter().map(|t| t.map(|v| v + n)));
        mesh.triangle_cells.extend(other.triangle_cells);
        assert!(crossing_triangle_pairs(&mesh).is_empty());
        let fixed: Vec<bool> = (0..mesh.vertices.len() as u32).map(|v| v >= n).collect();
        for guard_every in [1, 7, 21] {
            let mut m = mesh.clone();
            let options = OptimizeOptions {
                guard_every,
                weights: ForceWeights {
                    image: 1.0,
                    ..OptimizeOptions::default().weights
                },
                ..OptimizeOptions::default()
            };
            let mut tolerated = Vec::new();
            let report = optimize(
                &mut m,
                &fixed,
                &[],
                Some(&Sphere(2.6)),
                &options,
                &mut tolerated,
                None,
                &Progress::none(),
            )
            .unwrap();
            assert!(
                report.guard.shortened + report.guard.rejected > 0,
                "{guard_every}"
            );
            assert!(crossing_triangle_pairs(&m).is_empty(), "{guard_every}");
            invariants::check(&m).unwrap();
        }
    }

    #[test]
    fn a_cancelled_optimization_says_so() {
        let mut mesh = icosphere(2.0, [0.0; 3], 2, 2);
        let fixed = vec![false; mesh.vertices.len()];
        let stop = |_: &str, f: f64| f < 0.3;
        let progress = Progress::new(&stop);
        let mut tolerated = Vec::new();
        let err = optimize(
            &mut mesh,
            &fixed,
            &[],
            None,
            &OptimizeOptions::default(),
            &mut tolerated,
            None,
            &progress,
        )
        .unwrap_err();
        assert_eq!(err.kind, crate::ErrorKind::Cancelled);
    }
}
