//! Voronoi-Star and DRACO-Star on real meristem segmentations of `$DRACOSTEM_DATA` (default
//! `../shared/data`; fails when missing): the plain Delaunay of the barycenters recovers the
//! stated share of the image adjacencies (p194-t2 ≈ 0.68, seg_2_ok ≈ 0.74), both meshes pass
//! the invariants, and DRACO's cell 2-adjacency is above Voronoi's and at least 0.90.

mod data_common;

use data_common::data_dir;

mod draco_common;

use draco_common::{Tissue, assert_mesh_valid, cell_2_adjacency, delaunay_hardness};
use dracostem::draco::pipeline::{DracoOptions, Method, reconstruct};
use dracostem::progress::Progress;

fn tissue(relative: &str) -> Tissue {
    Tissue::load(&data_dir().join(relative))
}

fn check(relative: &str, stated_hardness: f64) {
    let tissue = tissue(relative);
    let hardness = delaunay_hardness(&tissue);
    assert!(
        (hardness - stated_hardness).abs() < 0.01,
        "{relative}: plain Delaunay {hardness:.4}, stated {stated_hardness}"
    );
    let mut jaccard = Vec::new();
    for method in [Method::Voronoi, Method::Draco] {
        let options = DracoOptions {
            method,
            ..DracoOptions::default()
        };
        let out = reconstruct(tissue.input(), &options, &Progress::none()).unwrap();
        assert_mesh_valid(&out.mesh);
        let meshed = out.mesh.topology().cell_labels.len();
        assert!(
            meshed as f64 >= 0.98 * tissue.adjacency.cells.len() as f64,
            "{relative} {method:?}: {meshed} of {} cells meshed",
            tissue.adjacency.cells.len()
        );
        jaccard.push(cell_2_adjacency(&out.mesh, &tissue.adjacency.corners));
    }
    let (v, d) = (jaccard[0], jaccard[1]);
    eprintln!("{relative}: hardness {hardness:.4}, Voronoi-Star {v:.4}, DRACO-Star {d:.4}");
    assert!(v < 0.80, "{relative}: Voronoi-Star {v}");
    assert!(
        d > v && d >= 0.90,
        "{relative}: DRACO-Star {d}, Voronoi-Star {v}"
    );
}

#[test]
fn seg_2_ok_draco_beats_voronoi() {
    check("vplants/mars_alt_test/seg_2_ok.inr.gz", 0.74);
}

#[test]
fn p194_t2_draco_beats_voronoi() {
    check(
        "vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz",
        0.68,
    );
}

/// Meshes `relative` with `method`: the mesh passes the invariants; returns the cells meshed.
fn meshed_cells(relative: &str, method: Method) -> usize {
    let tissue = tissue(relative);
    let options = DracoOptions {
        method,
        ..DracoOptions::default()
    };
    let out = reconstruct(tissue.input(), &options, &Progress::none())
        .unwrap_or_else(|e| panic!("{relative} {method:?}: {e}"));
    assert_mesh_valid(&out.mesh);
    out.mesh.topology().cell_labels.len()
}

#[test]
fn eight_bit_recoding_with_disjoint_labels_still_meshes() {
    // One label on several distant cells: barycenters outside their cells turn some dual
    // cells inside out, which the dualization repairs.
    for method in [Method::Voronoi, Method::Draco] {
        let cells = meshed_cells("draco_stem/8bit_image.inr.gz", method);
        assert!(cells >= 250, "{method:?}: {cells} of 254 labels meshed");
    }
}

#[test]
fn streaky_fully_tiled_patch_meshes_with_voronoi() {
    let cells = meshed_cells("derived/sample_patch_label.inr.gz", Method::Voronoi);
    assert!(cells >= 90, "{cells} of 105 cells meshed");
}
