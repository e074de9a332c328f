//! Property tests over the whole pipeline: seeded random small label volumes of every
//! awkward kind (one-voxel cells, cells with holes, labels in several pieces, cells on the
//! image border, a single cell, two cells, no background, all background, a flat
//! one-voxel-thick image) go through the image analysis and Voronoi-Star, DRACO-Star and
//! DRACO-STEM. Each run must give either a valid mesh — the tissue-mesh invariants, labels
//! that are image labels, STEM's crossing count reported truly — or an error of a kind the
//! pipeline documents with a message; never a panic. STEM's meshes have no crossing
//! triangle pair: where STEM cannot untangle its input (tissues of a few voxels per cell)
//! it fails with an error naming the crossing walls.
//!
//! [`CASES_PER_FAMILY`] seeds per family, [`FAMILIES`] families: 40 volumes, 120 pipeline
//! runs per test run, deterministic (the seeds are fixed; a failure names its family and
//! seed, and `case(family, seed)` rebuilds the volume).

mod random_volumes;

use std::panic::{AssertUnwindSafe, catch_unwind};

use dracostem::ErrorKind;
use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, Method, reconstruct};
use dracostem::image::LabelVolume;
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::mesh::{TissueMesh, invariants};
use dracostem::progress::Progress;
use dracostem::stem::{StemImage, StemOptions, enhance};
use random_volumes::{FAMILIES, case};

/// DRACO-STEM runs of the 40 volumes that give an embedded mesh, as measured (the other
/// DRACO meshes are refused as not untangled, or DRACO itself fails; 27 before the guard
/// checked the optimization's moves in batches of passes, 28 with 3 remeshing iterations,
/// 29 with 2 and the image targets queried every pass, 28 queried every other pass: these
/// tangled few-voxel tissues come out embedded or not at the margin).
const STEM_MESHES_MEASURED: usize = 28;

/// Of those, the meshes made from a DRACO mesh whose walls cross (all crossings removed),
/// as measured (3 before `draco::position` placed bent cells inside themselves: one of
/// those DRACO meshes has no crossing left, the STEM meshes and refusals are as many; 2
/// before the batched guard, 3 with 3 remeshing iterations, 4 with 2 and the image
/// targets queried every pass, 3 every other pass).
const STEM_UNTANGLED_MEASURED: usize = 3;

/// DRACO-STEM runs refused as not untangled, as measured: at most that many (8 before the
/// batched guard, 7 with 3 remeshing iterations, 6 with 2 and the image targets queried
/// every pass, 7 every other pass).
const STEM_REFUSED_MEASURED: usize = 7;

/// Seeds per family.
const CASES_PER_FAMILY: u64 = 4;

/// The error kinds the pipeline documents for inputs it cannot mesh.
fn is_clear_error(e: &dracostem::Error) -> bool {
    matches!(
        e.kind,
        ErrorKind::NoCells | ErrorKind::Algorithm | ErrorKind::InvalidArgument
    ) && !e.message.is_empty()
}

/// What a mesh reported as a success must be.
fn check_mesh(mesh: &TissueMesh, image: &LabelVolume, what: &str, embedded: bool) {
    invariants::check(mesh).unwrap_or_else(|e| panic!("{what}: invalid mesh: {}", e.message));
    assert!(
        !mesh.triangles.is_empty(),
        "{what}: empty mesh reported as success"
    );
    let labels: std::collections::BTreeSet<u32> =
        (0..image.len()).map(|i| image.data().get(i)).collect();
    for pair in &mesh.triangle_cells {
        for l in pair {
            assert!(
                *l == mesh.exterior || labels.contains(l),
                "{what}: label {l} is not in the image"
            );
        }
    }
    if embedded {
        let crossings = crossing_triangle_pairs(mesh);
        assert!(
            crossings.is_empty(),
            "{what}: {} crossing triangle pairs after STEM, e.g. {:?}",
            crossings.len(),
            &crossings[..crossings.len().min(3)]
        );
    }
}

/// Outcome counts, printed by the test.
#[derive(Debug, Default)]
struct Tally {
    meshes: usize,
    errors: usize,
    /// DRACO-STEM runs that gave an (embedded) mesh.
    stem_meshes: usize,
    /// DRACO-STEM runs refused because walls were left intersecting.
    stem_not_embedded: usize,
    /// DRACO-STEM meshes (embedded) made from a DRACO mesh with crossing walls.
    stem_untangled: usize,
}

/// Runs the three pipelines on `image`, checking each outcome (STEM's mesh must have no
/// crossing triangle pair, and its report must say so).
fn run_case(image: &LabelVolume, what: &str, tally: &mut Tally) {
    let progress = Progress::none();
    let adjacency = match analyze(image, &AnalysisOptions::default(), &progress) {
        Ok(a) => a,
        Err(e) => {
            assert!(
                is_clear_error(&e),
                "{what}: analysis: {:?} {}",
                e.kind,
                e.message
            );
            tally.errors += 3;
            return;
        }
    };
    let input = DracoInput::new(image, &adjacency);
    for method in [Method::Voronoi, Method::Draco] {
        let what = format!("{what} {method:?}");
        let options = DracoOptions {
            method,
            ..DracoOptions::default()
        };
        let draco = match reconstruct(input, &options, &progress) {
            Ok(out) => out,
            Err(e) => {
                assert!(is_clear_error(&e), "{what}: {:?} {}", e.kind, e.message);
                tally.errors += if method == Method::Draco { 2 } else { 1 };
                continue;
            }
        };
        check_mesh(&draco.mesh, image, &what, false);
        tally.meshes += 1;
        if method == Method::Draco {
            let stem_image = StemImage {
                volume: image,
                corners: &adjacency.corners,
            };
            match enhance(
                &draco.mesh,
                Some(stem_image),
                &StemOptions::default(),
                &progress,
            ) {
                Ok((mesh, report)) => {
                    check_mesh(&mesh, image, &format!("{what}-STEM"), true);
                    assert_eq!(
                        report.crossing_triangle_pairs,
                        crossing_triangle_pairs(&mesh).len(),
                        "{what}-STEM: the report's crossing count"
                    );
                    tally.meshes += 1;
                    tally.stem_meshes += 1;
                    if report.input_crossings > 0 {
                        tally.stem_untangled += 1;
                    }
                }
                Err(e) => {
                    assert!(
                        is_clear_error(&e),
                        "{what}-STEM: {:?} {}",
                        e.kind,
                        e.message
                    );
                    tally.errors += 1;
                    if e.message.contains("could not untangle") {
                        tally.stem_not_embedded += 1;
                    }
                }
            }
        }
    }
}

/// Runs every case; returns the failures (panics and failed checks), one line each.
fn run_all() -> (Vec<String>, Tally) {
    let start = std::time::Instant::now();
    let mut tally = Tally::default();
    let mut failures = Vec::new();
    for family in FAMILIES {
        for seed in 0..CASES_PER_FAMILY {
            let what = format!("{family} seed {seed}");
            let image = case(family, seed);
            let result = catch_unwind(AssertUnwindSafe(|| run_case(&image, &what, &mut tally)));
            if let Err(p) = result {
                let message = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                failures.push(format!("{what} ({:?}): {message}", image.shape()));
            }
        }
    }
    eprintln!(
        "{} volumes, {} pipeline runs: {tally:?}, {} failures, {:.1} s",
        FAMILIES.len() as u64 * CASES_PER_FAMILY,
        3 * FAMILIES.len() as u64 * CASES_PER_FAMILY,
        failures.len(),
        start.elapsed().as_secs_f64()
    );
    (failures, tally)
}

/// Every case: a valid mesh (invariants, image labels; after STEM no crossing triangle
/// pair) or a clear error, never a panic. STEM refuses (an `Algorithm` error naming the
/// crossing walls) the tissues whose DRACO mesh it cannot untangle — cells a few voxels
/// across; the counts of STEM meshes, and of those whose DRACO input had crossing walls,
/// are bounded below by the measured counts, so that a change refusing more shows here.
#[test]
fn random_small_volumes_give_a_valid_mesh_or_a_clear_error() {
    let (failures, tally) = run_all();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(tally.meshes > 0 && tally.errors > 0, "{tally:?}");
    assert!(
        tally.stem_meshes >= STEM_MESHES_MEASURED,
        "{} DRACO-STEM meshes, {STEM_MESHES_MEASURED} measured ({tally:?})",
        tally.stem_meshes
    );
    assert!(
        tally.stem_not_embedded <= STEM_REFUSED_MEASURED,
        "{} DRACO-STEM meshes refused, {STEM_REFUSED_MEASURED} measured ({tally:?})",
        tally.stem_not_embedded
    );
    assert!(
        tally.stem_untangled >= STEM_UNTANGLED_MEASURED,
        "{} DRACO-STEM meshes untangled, {STEM_UNTANGLED_MEASURED} measured ({tally:?})",
        tally.stem_untangled
    );
}
