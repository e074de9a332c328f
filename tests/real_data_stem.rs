//! STEM on the real meristem segmentations of `$DRACOSTEM_DATA` (default `../shared/data`;
//! fails when missing), default settings: every cell of the DRACO-Star mesh is kept, every
//! stage leaves a valid tissue mesh, the mesh is at most ~150 triangles per cell, its
//! triangles are regular, its mean and minimum estimator rise over DRACO-Star's, and its
//! walls do not cross: the crossings DRACO-Star leaves (seg_2_ok 5 pairs, p194-t2 89,
//! where cells are cut by the image box) are all removed — STEM's default refuses a mesh
//! with crossing walls, and the count is asserted here too.

mod data_common;
mod draco_common;

use data_common::data_dir;
use draco_common::{Tissue, assert_mesh_valid};
use dracostem::draco::pipeline::{DracoOptions, reconstruct};
use dracostem::mesh::TissueMesh;
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::progress::Progress;
use dracostem::quality::{
    Estimator, ImageReference, Quality, QualityOptions, compute_with_reference,
};
use dracostem::stem::{StemImage, StemOptions, enhance_observed};

fn quality(tissue: &Tissue, mesh: &TissueMesh) -> Quality {
    let reference = ImageReference {
        cells: &tissue.adjacency.cells,
        corners: &tissue.adjacency.corners,
    };
    compute_with_reference(mesh, &tissue.volume, reference, &QualityOptions::default()).unwrap()
}

/// The DRACO-Star mesh of `tissue` (default options).
fn draco_star(tissue: &Tissue) -> TissueMesh {
    reconstruct(tissue.input(), &DracoOptions::default(), &Progress::none())
        .unwrap()
        .mesh
}

/// The image STEM attaches `tissue`'s meshes to.
fn stem_image(tissue: &Tissue) -> StemImage<'_> {
    StemImage {
        volume: &tissue.volume,
        corners: &tissue.adjacency.corners,
    }
}

/// DRACO-Star then STEM on `relative`; returns the crossing pairs before and after.
fn draco_stem(relative: &str) -> (usize, usize) {
    let tissue = Tissue::load(&data_dir().join(relative));
    let draco = draco_star(&tissue);
    let mut stages = 0;
    let (stem, report) = enhance_observed(
        &draco,
        Some(stem_image(&tissue)),
        &StemOptions::default(),
        &Progress::none(),
        &mut |_, m: &TissueMesh| {
            assert_mesh_valid(m);
            stages += 1;
        },
    )
    .unwrap();
    assert!(stages >= 6, "{relative}: {stages} stages observed");
    let cells = |m: &TissueMesh| m.topology().cell_labels;
    assert_eq!(cells(&stem), cells(&draco), "{relative}: every cell kept");
    let per_cell = stem.triangles.len() as f64 / cells(&stem).len() as f64;
    assert!(
        per_cell <= 150.0,
        "{relative}: {per_cell:.1} triangles per cell"
    );
    let (before, after) = (quality(&tissue, &draco), quality(&tissue, &stem));
    let get = |q: &Quality, e| q.get(e).unwrap();
    eprintln!(
        "{relative}: mean {:.3} -> {:.3}, min {:.3} -> {:.3}, image accuracy {:.3} -> {:.3}, \
         eccentricity {:.3} -> {:.3}, {per_cell:.1} triangles per cell, {:.1} s",
        before.mean,
        after.mean,
        before.min,
        after.min,
        get(&before, Estimator::ImageAccuracy),
        get(&after, Estimator::ImageAccuracy),
        get(&before, Estimator::TriangleEccentricity),
        get(&after, Estimator::TriangleEccentricity),
        report.seconds
    );
    assert!(after.mean > before.mean + 0.05, "{relative}: mean");
    assert!(after.min > before.min + 0.3, "{relative}: min");
    assert!(get(&after, Estimator::ImageAccuracy) > get(&before, Estimator::ImageAccuracy) + 0.03);
    assert!(
        get(&after, Estimator::TriangleEccentricity) >= 0.88,
        "{relative}: eccentricity"
    );
    let c2 = Estimator::Cell2Adjacency;
    assert!(
        get(&after, c2) >= get(&before, c2),
        "{relative}: cell 2-adjacency"
    );
    let crossings = (
        crossing_triangle_pairs(&draco).len(),
        crossing_triangle_pairs(&stem).len(),
    );
    assert_eq!(report.crossing_triangle_pairs, crossings.1);
    crossings
}

#[test]
fn stem_on_seg_2_ok_is_embedded_and_better_than_draco_star() {
    let (before, after) = draco_stem("vplants/mars_alt_test/seg_2_ok.inr.gz");
    eprintln!("seg_2_ok: {before} crossing pairs from DRACO-Star, {after} after STEM");
    assert_eq!(after, 0, "seg_2_ok: crossing pairs after STEM");
}

#[test]
fn stem_on_p194_t2_keeps_every_cell_and_beats_draco_star() {
    let (before, after) =
        draco_stem("vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz");
    eprintln!("p194-t2: {before} crossing pairs from DRACO-Star, {after} after STEM");
    assert!(
        before > 0,
        "p194-t2: DRACO-Star has no crossing left to remove"
    );
    assert_eq!(after, 0, "p194-t2: crossing pairs after STEM");
}

/// Another edge length than the default: the tangles DRACO-Star leaves on p194-t2 are
/// untangled whatever the mesh density, not by luck of one remeshing. At 2.2 µm the
/// untangling used to leave 22 pairs around a corner where five cells meet under the image
/// box (cells 890, 918, 947, 950 and the exterior, image corners within a voxel of each
/// other); the relaxation with the corners freed from their image positions removes them.
#[test]
fn stem_on_p194_t2_is_embedded_at_a_coarser_edge_length() {
    let tissue = Tissue::load(
        &data_dir().join("vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz"),
    );
    let draco = draco_star(&tissue);
    let options = StemOptions {
        edge_length: Some(2.2),
        require_embedded: false,
        ..StemOptions::default()
    };
    let (stem, report) = enhance_observed(
        &draco,
        Some(stem_image(&tissue)),
        &options,
        &Progress::none(),
        &mut |_, m: &TissueMesh| assert_mesh_valid(m),
    )
    .unwrap();
    assert_eq!(
        stem.topology().cell_labels,
        draco.topology().cell_labels,
        "every cell kept"
    );
    assert_eq!(crossing_triangle_pairs(&stem).len(), 0, "crossing pairs");
    assert_eq!(report.crossing_triangle_pairs, 0);
}
