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

use std::panic::{AssertUnwindSafe, catch_unwind};

use dracostem::ErrorKind;
use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, Method, reconstruct};
use dracostem::image::{LabelData, LabelVolume};
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::mesh::{TissueMesh, invariants};
use dracostem::progress::Progress;
use dracostem::rng::Rng;
use dracostem::stem::{StemImage, StemOptions, enhance};

/// The background label of every generated volume.
const BACKGROUND: u32 = 1;

/// The kinds of volume generated.
const FAMILIES: [&str; 10] = [
    "voronoi",
    "one-voxel cells",
    "cell with a hole",
    "label in pieces",
    "border cells",
    "single cell",
    "two cells",
    "no background",
    "all background",
    "flat",
];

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

/// A label volume of `shape` from a function of the voxel index.
fn volume(shape: [usize; 3], label: impl Fn(usize, usize, usize) -> u32) -> LabelVolume {
    let [nx, ny, nz] = shape;
    let mut data = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                data.push(label(i, j, k) as u16);
            }
        }
    }
    LabelVolume::new(shape, [1.0; 3], BACKGROUND, LabelData::U16(data)).unwrap()
}

/// `n` random seed points in the box `shape`, with labels from 2.
fn seeds(rng: &mut Rng, shape: [usize; 3], n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|_| {
            [
                rng.uniform(0.0, shape[0] as f64),
                rng.uniform(0.0, shape[1] as f64),
                rng.uniform(0.0, shape[2] as f64),
            ]
        })
        .collect()
}

/// Index of the seed nearest to voxel (i, j, k).
fn nearest(points: &[[f64; 3]], i: usize, j: usize, k: usize) -> usize {
    let p = [i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5];
    let d = |s: &[f64; 3]| (0..3).map(|a| (s[a] - p[a]).powi(2)).sum::<f64>();
    (0..points.len())
        .min_by(|&a, &b| d(&points[a]).total_cmp(&d(&points[b])))
        .unwrap()
}

/// Whether voxel (i, j, k) is inside the ellipsoid inscribed in `shape` (shrunk by `margin`).
fn inside(shape: [usize; 3], margin: f64, i: usize, j: usize, k: usize) -> bool {
    let p = [i, j, k];
    (0..3)
        .map(|a| {
            let c = shape[a] as f64 / 2.0;
            let r = (c - margin).max(0.5);
            ((p[a] as f64 + 0.5 - c) / r).powi(2)
        })
        .sum::<f64>()
        <= 1.0
}

/// Voronoi cells of `n` seeds in a ball of the box, background around.
fn voronoi_ball(rng: &mut Rng, shape: [usize; 3], n: usize, margin: f64) -> LabelVolume {
    let points = seeds(rng, shape, n);
    volume(shape, |i, j, k| {
        if inside(shape, margin, i, j, k) {
            2 + nearest(&points, i, j, k) as u32
        } else {
            BACKGROUND
        }
    })
}

/// The volume of `family` for `seed`.
fn case(family: &str, seed: u64) -> LabelVolume {
    let mut rng =
        Rng::new(seed * 1000 + FAMILIES.iter().position(|f| *f == family).unwrap() as u64);
    let size = |rng: &mut Rng, lo: u64, hi: u64| (lo + rng.below(hi - lo + 1)) as usize;
    match family {
        "voronoi" => {
            let s = [
                size(&mut rng, 10, 16),
                size(&mut rng, 10, 16),
                size(&mut rng, 8, 14),
            ];
            let n = size(&mut rng, 4, 14);
            voronoi_ball(&mut rng, s, n, 1.0)
        }
        "one-voxel cells" => {
            let s = [12, 12, 10];
            let base = voronoi_ball(&mut rng, s, 5, 1.0);
            let singles: Vec<usize> = (0..4)
                .map(|_| rng.below((12 * 12 * 10) as u64) as usize)
                .collect();
            volume(s, |i, j, k| {
                let idx = i + 12 * (j + 12 * k);
                match singles.iter().position(|&v| v == idx) {
                    Some(n) if base.label(i, j, k) != BACKGROUND => 100 + n as u32,
                    _ => base.label(i, j, k),
                }
            })
        }
        "cell with a hole" => {
            // A shell cell around an inner cell (or an inner pocket of background).
            let s = [14, 14, 12];
            let pocket = if rng.below(2) == 0 { BACKGROUND } else { 9 };
            let n = size(&mut rng, 2, 5);
            let base = voronoi_ball(&mut rng, s, n, 0.5);
            volume(s, |i, j, k| {
                let d = [i as f64 - 6.5, j as f64 - 6.5, k as f64 - 5.5];
                let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                if r < 2.0 {
                    pocket
                } else if r < 4.5 {
                    8
                } else {
                    base.label(i, j, k)
                }
            })
        }
        "label in pieces" => {
            let s = [14, 12, 10];
            let n = size(&mut rng, 5, 9);
            let points = seeds(&mut rng, s, n);
            // The last two seeds share a label.
            volume(s, |i, j, k| {
                if !inside(s, 1.0, i, j, k) {
                    return BACKGROUND;
                }
                let c = nearest(&points, i, j, k).min(n - 2);
                2 + c as u32
            })
        }
        "border cells" => {
            // The tissue fills the box except one corner: cells are cut by the box faces.
            let s = [
                size(&mut rng, 8, 14),
                size(&mut rng, 8, 14),
                size(&mut rng, 6, 10),
            ];
            let n = size(&mut rng, 3, 10);
            let points = seeds(&mut rng, s, n);
            volume(s, |i, j, k| {
                if i + j + k < 4 {
                    BACKGROUND
                } else {
                    2 + nearest(&points, i, j, k) as u32
                }
            })
        }
        "single cell" => {
            let s = [
                size(&mut rng, 3, 10),
                size(&mut rng, 3, 10),
                size(&mut rng, 3, 10),
            ];
            volume(s, |i, j, k| {
                if inside(s, 0.5, i, j, k) {
                    2
                } else {
                    BACKGROUND
                }
            })
        }
        "two cells" => {
            let s = [
                size(&mut rng, 6, 12),
                size(&mut rng, 6, 12),
                size(&mut rng, 4, 10),
            ];
            voronoi_ball(&mut rng, s, 2, 0.5)
        }
        "no background" => {
            let s = [
                size(&mut rng, 6, 12),
                size(&mut rng, 6, 12),
                size(&mut rng, 6, 12),
            ];
            let n = size(&mut rng, 2, 10);
            let points = seeds(&mut rng, s, n);
            volume(s, |i, j, k| 2 + nearest(&points, i, j, k) as u32)
        }
        "all background" => {
            let s = [
                size(&mut rng, 1, 8),
                size(&mut rng, 1, 8),
                size(&mut rng, 1, 8),
            ];
            volume(s, |_, _, _| BACKGROUND)
        }
        "flat" => {
            let s = [size(&mut rng, 6, 16), size(&mut rng, 6, 16), 1];
            let n = size(&mut rng, 1, 8);
            let points = seeds(&mut rng, s, n);
            let margin = rng.below(2) == 0;
            volume(s, |i, j, k| {
                if margin && !inside([s[0], s[1], 3], 0.5, i, j, k + 1) {
                    BACKGROUND
                } else {
                    2 + nearest(&points, i, j, k) as u32
                }
            })
        }
        other => panic!("unknown family {other}"),
    }
}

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
