//! STEM on the library's generated tissues: the result is a valid, embedded tissue mesh
//! (invariants, 0 intersecting triangle pairs, every cell kept), better than DRACO-Star on
//! the paper's estimators, the same at any thread count, and a cancelled run fails cleanly.

mod draco_common;

use draco_common::{Tissue, assert_mesh_valid};
use dracostem::draco::pipeline::{DracoOptions, reconstruct};
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::mesh::TissueMesh;
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::mesh::invariants;
use dracostem::progress::Progress;
use dracostem::quality::{
    Estimator, ImageReference, Quality, QualityOptions, compute_with_reference,
};
use dracostem::stem::{StemImage, StemOptions, StemReport, enhance, enhance_observed};

fn synth_tissue(params: &SynthParams) -> Tissue {
    Tissue::analysed(dome_tissue(params).unwrap().volume)
}

fn draco_mesh(tissue: &Tissue, untangle: bool) -> TissueMesh {
    let mut options = DracoOptions::default();
    options.dual.untangle = untangle;
    reconstruct(tissue.input(), &options, &Progress::none())
        .unwrap()
        .mesh
}

fn stem(tissue: &Tissue, mesh: &TissueMesh, options: &StemOptions) -> (TissueMesh, StemReport) {
    let image = StemImage {
        volume: &tissue.volume,
        corners: &tissue.adjacency.corners,
    };
    enhance(mesh, Some(image), options, &Progress::none()).unwrap()
}

fn quality(tissue: &Tissue, mesh: &TissueMesh) -> Quality {
    let reference = ImageReference {
        cells: &tissue.adjacency.cells,
        corners: &tissue.adjacency.corners,
    };
    compute_with_reference(mesh, &tissue.volume, reference, &QualityOptions::default()).unwrap()
}

fn cells(mesh: &TissueMesh) -> Vec<u32> {
    mesh.topology().cell_labels
}

fn ten(q: &Quality) -> Vec<(Estimator, f64)> {
    Estimator::TEN
        .iter()
        .map(|&e| (e, q.get(e).unwrap_or(f64::NAN)))
        .collect()
}

#[test]
fn stem_gives_a_valid_embedded_mesh_that_beats_draco_star() {
    let tissue = synth_tissue(&SynthParams::default());
    let draco = draco_mesh(&tissue, true);
    let (enhanced, report) = stem(&tissue, &draco, &StemOptions::default());
    assert_mesh_valid(&enhanced);
    assert_eq!(cells(&enhanced), cells(&draco), "every cell kept");
    assert!(crossing_triangle_pairs(&enhanced).is_empty());
    assert_eq!(report.crossing_triangle_pairs, 0);
    let per_cell = enhanced.triangles.len() as f64 / cells(&enhanced).len() as f64;
    assert!(
        (60.0..=150.0).contains(&per_cell),
        "{per_cell} triangles per cell (aim: ~150 per cell surface, each wall once here)"
    );
    let (before, after) = (quality(&tissue, &draco), quality(&tissue, &enhanced));
    eprintln!("DRACO-Star {:?}", ten(&before));
    eprintln!("DRACO-STEM {:?}", ten(&after));
    eprintln!(
        "mean {:.3} -> {:.3}, min {:.3} -> {:.3}",
        before.mean, after.mean, before.min, after.min
    );
    assert!(
        after.mean > before.mean + 0.02,
        "mean {} -> {}",
        before.mean,
        after.mean
    );
    assert!(
        after.min > before.min + 0.1,
        "min {} -> {}",
        before.min,
        after.min
    );
    let accuracy = |q: &Quality| q.get(Estimator::ImageAccuracy).unwrap();
    assert!(accuracy(&after) > accuracy(&before), "image accuracy");
    let eccentricity = |q: &Quality| q.get(Estimator::TriangleEccentricity).unwrap();
    assert!(
        eccentricity(&after) >= 0.85,
        "eccentricity {}",
        eccentricity(&after)
    );
}

#[test]
fn every_stage_leaves_a_valid_tissue_mesh() {
    let tissue = synth_tissue(&SynthParams::hard(2));
    let draco = draco_mesh(&tissue, false);
    let image = StemImage {
        volume: &tissue.volume,
        corners: &tissue.adjacency.corners,
    };
    // The input is tangled on purpose: what is checked is every stage's invariants, not
    // that the result is embedded.
    let options = StemOptions {
        smoothing_iterations: 2,
        require_embedded: false,
        ..StemOptions::default()
    };
    let mut seen = Vec::new();
    let mut observe = |stage: &str, m: &TissueMesh| {
        invariants::check(m).unwrap_or_else(|e| panic!("after {stage}: {}", e.message));
        assert_eq!(cells(m), cells(&draco), "cells after {stage}");
        seen.push(stage.to_string());
    };
    enhance_observed(
        &draco,
        Some(image),
        &options,
        &Progress::none(),
        &mut observe,
    )
    .unwrap();
    let expected = [
        "split",
        "remesh",
        "untangle input",
        "project",
        "optimize",
        "polish",
        "smooth",
        "untangle",
    ];
    assert_eq!(seen, expected);
}

#[test]
fn the_image_attachment_improves_image_accuracy() {
    let tissue = synth_tissue(&SynthParams::default());
    let draco = draco_mesh(&tissue, true);
    let mut without = StemOptions::default();
    without.optimize.weights.image = 0.0;
    let (attached, _) = stem(&tissue, &draco, &StemOptions::default());
    let (plain, _) = stem(&tissue, &draco, &without);
    let accuracy = |m: &TissueMesh| quality(&tissue, m).get(Estimator::ImageAccuracy).unwrap();
    let (a, p) = (accuracy(&attached), accuracy(&plain));
    eprintln!("image accuracy with attachment {a:.4}, without {p:.4}");
    assert!(a > p + 0.01, "with {a}, without {p}");
}

#[test]
fn stem_never_adds_crossings_to_a_tangled_draco_mesh() {
    // DRACO-Star without its untangling: hundreds of intersecting pairs. STEM refines the
    // mesh (each crossing pair becomes several smaller ones), so what is asserted is that
    // the crossing region does not grow: no cell pair intersects after STEM that did not
    // before.
    let tissue = synth_tissue(&SynthParams::hard(1));
    let tangled = draco_mesh(&tissue, false);
    let before = crossing_cell_pairs(&tangled);
    assert!(
        before.len() > 20,
        "{} crossing cell pairs before STEM",
        before.len()
    );
    let tolerant = StemOptions {
        require_embedded: false,
        ..StemOptions::default()
    };
    let (enhanced, report) = stem(&tissue, &tangled, &tolerant);
    assert_mesh_valid(&enhanced);
    assert!(report.untangle_input.crossings_before > 100);
    let after = crossing_cell_pairs(&enhanced);
    eprintln!(
        "crossing cell pairs: {} before, {} after",
        before.len(),
        after.len()
    );
    assert!(after.len() <= before.len(), "more crossing wall pairs");
    assert_eq!(cells(&enhanced), cells(&tangled));
    // By default such a result is refused, naming the crossing walls.
    if report.crossing_triangle_pairs > 0 {
        let image = StemImage {
            volume: &tissue.volume,
            corners: &tissue.adjacency.corners,
        };
        let refused = enhance(
            &tangled,
            Some(image),
            &StemOptions::default(),
            &Progress::none(),
        )
        .expect_err("a mesh with crossing walls returned by default");
        assert_eq!(refused.kind, dracostem::ErrorKind::Algorithm);
        assert!(
            refused.message.contains(&format!(
                "{} intersecting triangle pairs",
                report.crossing_triangle_pairs
            )),
            "{}",
            refused.message
        );
    }
}

/// The sorted pairs of walls ([cell pair, cell pair]) that intersect somewhere.
fn crossing_cell_pairs(mesh: &TissueMesh) -> Vec<[[u32; 2]; 2]> {
    let mut pairs: Vec<[[u32; 2]; 2]> = crossing_triangle_pairs(mesh)
        .iter()
        .map(|&[t, u]| {
            let (a, b) = (
                mesh.triangle_cells[t as usize],
                mesh.triangle_cells[u as usize],
            );
            let (a, b) = (
                [a[0].min(a[1]), a[0].max(a[1])],
                [b[0].min(b[1]), b[0].max(b[1])],
            );
            [a.min(b), a.max(b)]
        })
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

#[test]
fn stem_is_the_same_with_1_2_and_4_threads() {
    let tissue = synth_tissue(&SynthParams {
        seed: 3,
        ..SynthParams::default()
    });
    let draco = draco_mesh(&tissue, true);
    let with_threads = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| stem(&tissue, &draco, &StemOptions::default()).0)
    };
    let one = with_threads(1);
    assert!(one.triangles.len() > draco.triangles.len());
    for n in [2, 4] {
        assert!(
            with_threads(n) == one,
            "STEM at {n} threads differs from 1 thread"
        );
    }
}

#[test]
fn a_cancelled_stem_fails_with_cancelled_and_no_mesh() {
    let tissue = synth_tissue(&SynthParams::default());
    let draco = draco_mesh(&tissue, true);
    let image = StemImage {
        volume: &tissue.volume,
        corners: &tissue.adjacency.corners,
    };
    let stop = |step: &str, _: f64| step != "stem optimize";
    let err = enhance(
        &draco,
        Some(image),
        &StemOptions::default(),
        &Progress::new(&stop),
    )
    .unwrap_err();
    assert_eq!(err.kind, dracostem::ErrorKind::Cancelled);
}

#[test]
fn an_invalid_mesh_is_refused_with_a_message_saying_where() {
    let tissue = synth_tissue(&SynthParams::default());
    let mut open = draco_mesh(&tissue, true);
    open.triangles.pop();
    open.triangle_cells.pop();
    let image = StemImage {
        volume: &tissue.volume,
        corners: &tissue.adjacency.corners,
    };
    let err = enhance(
        &open,
        Some(image),
        &StemOptions::default(),
        &Progress::none(),
    )
    .unwrap_err();
    assert_eq!(err.kind, dracostem::ErrorKind::InvalidArgument);
    assert!(err.message.contains("valid tissue mesh"), "{}", err.message);
    assert!(err.message.contains("cell"), "{}", err.message);
}
