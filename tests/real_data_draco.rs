//! Voronoi-Star and DRACO-Star on real meristem segmentations of `$DRACOSTEM_DATA` (default
//! `../shared/data`; fails when missing): the plain Delaunay of the barycenters (checked by
//! brute force: empty circumspheres, tiling the hull) recovers the stated share of the
//! image adjacencies (p194-t2 ≈ 0.68, seg_2_ok ≈ 0.74: measured on these images with the
//! checked Delaunay and the test's own Jaccard of `draco_common::pairs_of`), both meshes pass
//! the invariants, and DRACO's cell 2-adjacency is above Voronoi's and at least 0.90; DRACO's
//! cell 2-adjacency and wall recall reach the stated figures (issue 8, point 4). Every
//! cell with an image corner is meshed (p194-t2, seg_2_ok, the PlantSeg ovule crop, the
//! 3D U-Net patch, the MARS-ALT outer-layers image); the cells without one are listed with
//! the reason. The epidermis-only derivative of p194-t2 is reconstructed as a sheet with
//! all its 286 cells.

mod data_common;

use data_common::data_dir;

mod draco_common;

use draco_common::{Tissue, assert_mesh_valid, cell_2_adjacency, delaunay_hardness};
use dracostem::draco::pipeline::{DracoOptions, DracoOutput, Method, Reconstruction, reconstruct};
use dracostem::image::derive::epidermis_only;
use dracostem::progress::Progress;
use dracostem::quality::walls::wall_recall;

fn tissue(relative: &str) -> Tissue {
    Tissue::load(&data_dir().join(relative))
}

/// DRACO's figures asserted on an image (issue 8, point 4): the cell 2-adjacency and the
/// wall recall (image walls of ≥ 1 µm² present in the mesh) at least these.
struct Adjacency {
    two: f64,
    recall: f64,
}

/// Asserts DRACO's `out` reaches `wanted` on `tissue`.
fn assert_adjacency(relative: &str, tissue: &Tissue, out: &DracoOutput, wanted: &Adjacency) {
    let two = cell_2_adjacency(&out.mesh, &tissue.adjacency.corners);
    let recall = wall_recall(
        &out.mesh,
        &tissue.adjacency.walls,
        tissue.volume.background(),
        1.0,
    );
    eprintln!(
        "{relative}: DRACO cell 2-adjacency {two:.4}, wall recall {:.4} ({} of {} walls)",
        recall.recall, recall.found, recall.image_walls
    );
    assert!(two >= wanted.two, "{relative}: cell 2-adjacency {two}");
    assert!(
        recall.recall >= wanted.recall,
        "{relative}: wall recall {}, missing {:?}",
        recall.recall,
        recall.missing
    );
}

/// Voronoi-Star and DRACO-Star on `relative`: the plain Delaunay hardness is as stated,
/// the cells meshed are `meshed_cells` (Voronoi, DRACO), DRACO reaches `wanted` and beats
/// Voronoi's cell 2-adjacency.
fn check(relative: &str, stated_hardness: f64, meshed_cells: [usize; 2], wanted: &Adjacency) {
    let tissue = tissue(relative);
    let hardness = delaunay_hardness(&tissue);
    assert!(
        (hardness - stated_hardness).abs() < 0.01,
        "{relative}: plain Delaunay {hardness:.4}, stated {stated_hardness}"
    );
    let mut jaccard = Vec::new();
    for (method, cells) in [Method::Voronoi, Method::Draco]
        .into_iter()
        .zip(meshed_cells)
    {
        let options = DracoOptions {
            method,
            ..DracoOptions::default()
        };
        let out = reconstruct(tissue.input(), &options, &Progress::none()).unwrap();
        assert_mesh_valid(&out.mesh);
        let meshed = assert_every_anchored_cell_meshed(relative, &tissue, &out);
        assert_eq!(meshed, cells, "{relative} {method:?}");
        jaccard.push(cell_2_adjacency(&out.mesh, &tissue.adjacency.corners));
        if method == Method::Draco {
            assert_adjacency(relative, &tissue, &out, wanted);
        }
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
    // Every cell meshed (before the attachment of left-out cells: 580 of 581).
    // Cell 2-adjacency 0.985, wall recall 0.994 (before the pair term: 0.971, 0.991).
    check(
        "vplants/mars_alt_test/seg_2_ok.inr.gz",
        0.74,
        [581, 581],
        &Adjacency {
            two: 0.98,
            recall: 0.993,
        },
    );
}

#[test]
fn p194_t2_draco_beats_voronoi() {
    check(
        "vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz",
        0.68,
        // DRACO: every cell (before the attachment of left-out cells 965, before the near
        // corners 973: cell 311 has no corner, now anchored by its near corner
        // 1-244-311-945). Voronoi: cell 311 listed, no boundary triangle faces it.
        [973, 974],
        // Cell 2-adjacency 0.9450, wall recall 0.9894 (before the near corners: 0.9457 and
        // 0.9890, the 4-tuples of cell 311, which the analysis has none of, now count as
        // extra; cells placed inside their voxels: before, 0.9445 and 0.9871; before the
        // pair term: 0.927, 0.980).
        &Adjacency {
            two: 0.9445,
            recall: 0.9890,
        },
    );
}

/// Every image cell with an image corner is in the mesh; the others are listed in
/// `unmeshed` with the reason; returns the number meshed.
fn assert_every_anchored_cell_meshed(relative: &str, tissue: &Tissue, out: &DracoOutput) -> usize {
    let meshed = out.mesh.topology().cell_labels;
    let anchored = |l: u32| {
        tissue
            .adjacency
            .corners
            .iter()
            .any(|c| c.labels.contains(&l))
    };
    for cell in &tissue.adjacency.cells {
        let l = cell.label;
        if meshed.binary_search(&l).is_ok() {
            continue;
        }
        let listed = out.unmeshed.iter().find(|u| u.label == l);
        assert!(listed.is_some(), "{relative}: cell {l} dropped silently");
        assert!(
            !anchored(l),
            "{relative}: cell {l} has a corner but is not meshed: {listed:?}"
        );
    }
    assert_eq!(
        meshed.len() + out.unmeshed.len(),
        tissue.adjacency.cells.len()
    );
    meshed.len()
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
    assert_every_anchored_cell_meshed(relative, &tissue, &out)
}

#[test]
fn every_cell_of_the_crops_and_the_outer_layers_image_is_meshed() {
    for (relative, cells) in [
        ("derived/sample_ovule_label.inr.gz", 50),
        // 103 before the box corners anchored the attachment.
        ("derived/sample_patch_label.inr.gz", 105),
        ("vplants/tissueshape_test/segmentation.inr.gz", 356),
    ] {
        let meshed = meshed_cells(relative, Method::Draco);
        assert_eq!(meshed, cells, "{relative}");
    }
}

#[test]
fn crops_draco_adjacency() {
    // The estimator's reference is the analysis corners: the exterior pairs of the cells
    // cut by the box (every cell of these tiled crops) count as extra, which bounds the
    // cell 2-adjacency (ovule 0.74; 0.91 with the box corners in the reference).
    // Before the pair term: ovule 0.699 / 0.975, patch 0.616 / 0.814.
    for (relative, wanted) in [
        (
            "derived/sample_ovule_label.inr.gz",
            Adjacency {
                two: 0.73,
                recall: 0.99,
            },
        ),
        (
            "derived/sample_patch_label.inr.gz",
            Adjacency {
                two: 0.69,
                recall: 0.90,
            },
        ),
    ] {
        let tissue = tissue(relative);
        let out = reconstruct(tissue.input(), &DracoOptions::default(), &Progress::none()).unwrap();
        assert_mesh_valid(&out.mesh);
        assert_adjacency(relative, &tissue, &out, &wanted);
    }
}

#[test]
fn p194_t2_epidermis_only_is_a_sheet_with_every_cell() {
    let full = dracostem::image::load(
        data_dir().join("vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz"),
        &dracostem::image::LoadOptions::default(),
    )
    .unwrap();
    let tissue = Tissue::analysed(epidermis_only(&full));
    assert_eq!(tissue.adjacency.cells.len(), 286);
    let mut adjacency = Vec::new();
    for method in [Method::Voronoi, Method::Draco, Method::Layers] {
        let options = DracoOptions {
            method,
            ..DracoOptions::default()
        };
        let out = reconstruct(tissue.input(), &options, &Progress::none())
            .unwrap_or_else(|e| panic!("{method:?}: {e}"));
        assert_eq!(out.reconstruction, Reconstruction::Sheet, "{method:?}");
        assert_mesh_valid(&out.mesh);
        assert_eq!(out.mesh.topology().cell_labels.len(), 286, "{method:?}");
        assert!(out.unmeshed.is_empty());
        adjacency.push(cell_2_adjacency(&out.mesh, &tissue.adjacency.corners));
    }
    eprintln!(
        "p194-t2 epidermis: cell 2-adjacency Voronoi {:.4}, DRACO {:.4}, layers {:.4}",
        adjacency[0], adjacency[1], adjacency[2]
    );
    assert!(adjacency[1] > adjacency[0] + 0.05, "{adjacency:?}");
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
