//! The voxel pass on the real label images of `$DRACOSTEM_DATA` (default `../shared/data`),
//! checked against the figures stated in the data README (adjacent pairs in 6-connectivity,
//! cell-cell pairs, border cells, multi-component labels, background components).
//! Fails when the data directory is missing.

mod data_common;

use data_common::data_dir;

use dracostem::analysis::{AnalysisOptions, ImageAdjacency, analyze};
use dracostem::image::{LoadOptions, load};
use dracostem::progress::Progress;

fn analyze_file(relative: &str, background: u32) -> ImageAdjacency {
    let path = data_dir().join(relative);
    let options = LoadOptions {
        background,
        ..LoadOptions::default()
    };
    let volume = load(&path, &options).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let a = analyze(&volume, &AnalysisOptions::default(), &Progress::none())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    check_invariants(&a, volume.len() as u64);
    a
}

/// Properties every analysis must have, whatever the image.
fn check_invariants(a: &ImageAdjacency, voxels: u64) {
    let counted: u64 = a.cells.iter().map(|c| c.voxel_count).sum();
    assert_eq!(counted + a.background_voxels, voxels);
    assert!(a.cells.windows(2).all(|w| w[0].label < w[1].label));
    assert!(a.walls.windows(2).all(|w| w[0].labels < w[1].labels));
    assert!(a.walls.iter().all(|w| w.labels[0] < w.labels[1]));
    assert!(a.junctions.windows(2).all(|w| w[0].labels < w[1].labels));
    assert!(a.corners.windows(2).all(|w| w[0].labels < w[1].labels));
    // Every 3-subset of a corner is a junction.
    for c in &a.corners {
        let l = c.labels;
        for t in [
            [l[0], l[1], l[2]],
            [l[0], l[1], l[3]],
            [l[0], l[2], l[3]],
            [l[1], l[2], l[3]],
        ] {
            assert!(
                a.junctions.binary_search_by_key(&t, |j| j.labels).is_ok(),
                "corner {l:?} without junction {t:?}"
            );
        }
    }
    let total_cubes: u64 = a.cube_label_counts.iter().sum();
    let expected: u64 = a.shape.iter().map(|&n| n as u64 - 1).product();
    assert_eq!(total_cubes, expected);
    let cell_components = a.cell_component_count();
    assert!(cell_components >= a.cells.len() as u64);
    for c in &a.cells {
        assert!(c.components >= 1, "cell {} has no component", c.label);
        assert!(c.volume > 0.0);
    }
}

fn pair_counts(a: &ImageAdjacency) -> (usize, usize) {
    (a.adjacent_pair_count(), a.cell_pairs().len())
}

#[test]
fn p194_t2_matches_the_readme() {
    let a = analyze_file(
        "vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz",
        1,
    );
    assert_eq!(a.cells.len(), 974);
    assert_eq!(a.background_voxels, 32_121_572);
    assert_eq!(pair_counts(&a), (6389, 6103));
    assert_eq!(a.border_labels.len(), 202);
    assert_eq!(a.multi_component_labels.len(), 3);
    assert_eq!(a.cell(949).map(|c| c.voxel_count), Some(1_223_478));
    let sizes: Vec<u64> = a.cells.iter().map(|c| c.voxel_count).collect();
    assert_eq!(sizes.iter().min(), Some(&723));
    // Layers: L1 non-empty, disjoint from the margin, every L2 cell touches an L1 cell.
    let l1 = a.l1_cells();
    assert!(!l1.is_empty());
    for &l in &a.l2_cells() {
        assert!(!a.cell(l).unwrap().at_margin);
        assert!(l1.iter().any(|&m| a.wall(l, m).is_some()));
    }
    assert!(!a.corners.is_empty());
}

#[test]
fn p194_t1_matches_the_readme() {
    let a = analyze_file(
        "vplants/tissue_data/p194-t1_imgSeg_SegExp_CellShapeCorr.inr.gz",
        1,
    );
    assert_eq!(a.cells.len(), 1091);
    assert_eq!(a.background_voxels, 7_995_525);
    assert_eq!(pair_counts(&a), (6926, 6721));
    assert_eq!(a.border_labels.len(), 413);
    assert_eq!(a.multi_component_labels.len(), 4);
    assert_eq!(a.background_components, 2);
}

#[test]
fn tissueshape_test_matches_the_readme() {
    let a = analyze_file("vplants/tissueshape_test/segmentation.inr.gz", 1);
    assert_eq!(a.cells.len(), 356);
    assert_eq!(pair_counts(&a), (2265, 2016));
    assert!(a.border_labels.is_empty());
    assert_eq!(a.multi_component_labels.len(), 1);
    assert_eq!(a.background_components, 2);
}

#[test]
fn seg_2_ok_matches_the_readme() {
    let a = analyze_file("vplants/mars_alt_test/seg_2_ok.inr.gz", 1);
    assert_eq!(a.cells.len(), 581);
    assert_eq!(pair_counts(&a), (3892, 3589));
    assert!(a.border_labels.is_empty());
    assert!(a.multi_component_labels.is_empty());
}

#[test]
fn crop_100_matches_the_readme() {
    let a = analyze_file("vplants/tissue_meta_display_stack/segmentation.inr.gz", 1);
    assert_eq!(a.cells.len(), 253);
    assert_eq!(a.background_voxels, 427_254);
    assert_eq!(pair_counts(&a), (1384, 1322));
    assert_eq!(a.border_labels.len(), 162);
    assert_eq!(a.multi_component_labels.len(), 4);
}

#[test]
fn eight_bit_recoding_has_every_label_multi_component() {
    let a = analyze_file("draco_stem/8bit_image.inr.gz", 1);
    assert_eq!(a.cells.len(), 254);
    assert_eq!(a.multi_component_labels.len(), 254);
    assert_eq!(a.cell_component_count(), 977);
    assert_eq!(a.background_voxels, 32_121_572);
}

#[test]
fn derived_ovule_and_patch_pair_counts() {
    // No background in these tilings: label 0 (a few unlabelled voxels) is taken as the
    // background so that every value stays a distinct label, as the README counts them.
    let ovule = analyze_file("derived/sample_ovule_label.inr.gz", 0);
    assert_eq!(ovule.cells.len(), 50);
    assert_eq!(ovule.background_voxels, 13);
    assert_eq!(ovule.adjacent_pair_count(), 205);
    assert_eq!(ovule.border_labels.len(), 50);
    let patch = analyze_file("derived/sample_patch_label.inr.gz", 0);
    assert_eq!(patch.cells.len(), 106);
    assert_eq!(patch.background_voxels, 690);
    assert_eq!(patch.adjacent_pair_count(), 573);
}
