//! DRACO-STEM on the fully tiled images of `$DRACOSTEM_DATA` (default `../shared/data`;
//! fails when missing), which have no background around the tissue: every cell touches the
//! image box.
//! - the streaky multi-component patch: cells at the edges of the box have sharply bent
//!   outer walls, which the vertex-mean star folded inside out (DRACO-Star failed);
//! - the ovule crop: carving treated the box as the tissue surface and removed most cells
//!   (Voronoi-Star meshed 21 of 50 cells, DRACO-Star 6); now every cell with an image
//!   corner is kept (ovule 50 of 50, patch at least 103 of 105);
//! - the cell convexity of the Voronoi-CDT mesh of the ovule is a real ratio (it saturated
//!   at 0 on the 21 badly carved cells).

mod data_common;

use data_common::data_dir;

mod draco_common;

use draco_common::{Tissue, assert_mesh_valid};
use dracostem::draco::pipeline::{DracoOptions, DracoOutput, Method, reconstruct};
use dracostem::draco::triangulate::InterfaceTriangulation;
use dracostem::image::{LoadOptions, load};
use dracostem::progress::Progress;
use dracostem::quality::{Estimator, QualityOptions, compute_intrinsic};

const PATCH: &str = "derived/sample_patch_label.inr.gz";
const OVULE: &str = "derived/sample_ovule_label.inr.gz";

/// The least cell convexity of the ovule's Voronoi-CDT mesh: measured 0.431 (worst cell
/// 0.259) when this bound was set (the 21 badly carved cells of before the carving fix
/// gave 0).
const CONVEXITY: f64 = 0.40;

fn tissue(relative: &str) -> Tissue {
    Tissue::load(&data_dir().join(relative))
}

/// Meshes `tissue` with `method` and `triangulation`; the mesh passes the invariants.
fn mesh(tissue: &Tissue, method: Method, triangulation: InterfaceTriangulation) -> DracoOutput {
    let options = DracoOptions {
        method,
        triangulation,
        ..DracoOptions::default()
    };
    let out = reconstruct(tissue.input(), &options, &Progress::none())
        .unwrap_or_else(|e| panic!("{method:?} {triangulation:?}: {e}"));
    assert_mesh_valid(&out.mesh);
    out
}

fn meshed_cells(out: &DracoOutput) -> usize {
    out.mesh.topology().cell_labels.len()
}

#[test]
fn streaky_patch_meshes_with_draco_star_and_cdt() {
    let tissue = tissue(PATCH);
    let mut apex_walls = 0;
    for seed in 0..4 {
        for triangulation in [
            InterfaceTriangulation::Star,
            InterfaceTriangulation::Delaunay,
        ] {
            let options = DracoOptions {
                method: Method::Draco,
                triangulation,
                seed,
                ..DracoOptions::default()
            };
            let out = reconstruct(tissue.input(), &options, &Progress::none())
                .unwrap_or_else(|e| panic!("seed {seed} {triangulation:?}: {e}"));
            assert_mesh_valid(&out.mesh);
            let cells = meshed_cells(&out);
            // At least the 103 of 105 cells that have an image corner. The other two can
            // only be anchored by box corners (`analysis::box_corners`, `draco::attach`);
            // with the default options they are meshed too (capi_reconstruction and
            // cli_mesh check 105), but this bound, over every seed and triangulation
            // here, does not require them.
            assert!(
                cells >= 103,
                "seed {seed} {triangulation:?}: {cells} of 105 cells meshed"
            );
            apex_walls += out.dual.apex_centred.iter().filter(|&&a| a).count();
        }
    }
    assert!(apex_walls > 0, "no bent outer wall met");
}

#[test]
fn streaky_patch_voronoi_keeps_the_cells_along_the_box() {
    let out = mesh(
        &tissue(PATCH),
        Method::Voronoi,
        InterfaceTriangulation::Star,
    );
    let cells = meshed_cells(&out);
    assert!(cells >= 103, "{cells} of 105 cells meshed");
    // The cells at the box edges have bent outer walls, centred on their apex.
    assert!(
        out.dual.apex_centred.iter().any(|&a| a),
        "no bent outer wall"
    );
}

#[test]
fn tiled_ovule_keeps_its_cells() {
    let tissue = tissue(OVULE);
    for (method, least) in [(Method::Voronoi, 50), (Method::Draco, 50)] {
        for triangulation in [
            InterfaceTriangulation::Star,
            InterfaceTriangulation::Delaunay,
        ] {
            let cells = meshed_cells(&mesh(&tissue, method, triangulation));
            assert!(
                cells >= least,
                "{method:?} {triangulation:?}: {cells} of 50 cells meshed"
            );
        }
    }
}

#[test]
fn tiled_ovule_voronoi_cdt_convexity_is_a_real_ratio() {
    // Before the carving fix the 21 cells kept were bent slivers filling on average less
    // than half their hulls, and the reference formula 2 − ΣV_hull/ΣV saturated at 0.
    let out = mesh(
        &tissue(OVULE),
        Method::Voronoi,
        InterfaceTriangulation::Delaunay,
    );
    let quality = compute_intrinsic(&out.mesh, &QualityOptions::default()).unwrap();
    let convexity = quality.get(Estimator::CellConvexity).unwrap();
    let per_cell = quality.cell_values(Estimator::CellConvexity).unwrap();
    let worst = per_cell
        .values
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    eprintln!("ovule Voronoi-CDT cell convexity {convexity:.4}, worst cell {worst:.4}");
    assert!(convexity > CONVEXITY, "cell convexity {convexity}");
    assert_eq!(per_cell.values.len(), 50);
    // The per-cell scores are clamped to [0, 1]: a cell at 0 is one the formula saturated.
    assert!(worst > 0.0, "a cell's convexity saturated at 0");
}

#[test]
fn only_the_tiled_crops_have_their_box_treated_as_a_cut() {
    use dracostem::draco::mask::TissueMask;
    for (relative, tiled) in [
        (PATCH, true),
        (OVULE, true),
        (
            "vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz",
            false,
        ),
        ("vplants/mars_alt_test/seg_2_ok.inr.gz", false),
        (
            "vplants/tissue_meta_display_stack/segmentation.inr.gz",
            false,
        ),
    ] {
        let path = data_dir().join(relative);
        let volume = load(&path, &LoadOptions::default()).unwrap();
        assert_eq!(
            TissueMask::new(&volume, 0.6).box_is_cut(),
            tiled,
            "{relative}"
        );
    }
}
