//! Voronoi-Star pipeline on synthetic tissues: adjacency-complex invariants after carving,
//! mesh invariants, cell 2-adjacency against the image corners, degenerate inputs.

mod draco_common;

use draco_common::{
    TissueParams, assert_mesh_valid, bowyer_watson, cell_2_adjacency, synthetic_tissue,
};
use dracostem::ErrorKind;
use dracostem::analysis::CellStats;
use dracostem::complex::check_tetrahedra;
use dracostem::draco::carve::{CarveOptions, carve};
use dracostem::draco::pipeline::{
    DracoInput, DracoOptions, Method, delaunay_complex, reconstruct_with,
};
use dracostem::draco::triangulate::InterfaceTriangulation;
use dracostem::progress::Progress;

fn voronoi_options() -> DracoOptions {
    DracoOptions {
        method: Method::Voronoi,
        ..DracoOptions::default()
    }
}

fn small_tissue() -> draco_common::Tissue {
    synthetic_tissue(&TissueParams {
        cells: 60,
        radius: 12.0,
        voxel: 0.5,
        anisotropy: 1.0,
        weight_spread: 0.0,
        seed: 7,
    })
}

#[test]
fn delaunay_and_carved_complexes_are_valid_tetrahedrizations() {
    let tissue = small_tissue();
    let delaunay = delaunay_complex(&tissue.cells, 1, 1.0, &bowyer_watson).unwrap();
    check_tetrahedra(&delaunay.tetrahedra, &delaunay.positions).unwrap();
    let (carved, report) = carve(
        &delaunay,
        &tissue.volume,
        &tissue.corners,
        &CarveOptions::default(),
    )
    .unwrap();
    let stats = check_tetrahedra(&carved.tetrahedra, &carved.positions).unwrap();
    assert!(
        report.carved_tetrahedra > 0,
        "the hull of a ball tissue has tetrahedra to carve"
    );
    assert!(stats.tetrahedra > 0 && stats.tetrahedra < delaunay.tetrahedra.len());
    assert_eq!(
        carved.labels.len() + report.dropped_cells,
        delaunay.labels.len()
    );
    // Every remaining cell is in a tetrahedron.
    let mut used = vec![false; carved.labels.len()];
    carved
        .tetrahedra
        .iter()
        .flatten()
        .for_each(|&v| used[v as usize] = true);
    assert!(used.iter().all(|&u| u));
}

#[test]
fn voronoi_star_mesh_is_valid() {
    let tissue = small_tissue();
    let input = DracoInput {
        volume: &tissue.volume,
        cells: &tissue.cells,
        corners: &tissue.corners,
    };
    let out =
        reconstruct_with(input, &voronoi_options(), &bowyer_watson, &Progress::none()).unwrap();
    assert_mesh_valid(&out.mesh);
    // Every cell of the carved complex has a closed surface in the mesh.
    let mut cells: Vec<u32> = out
        .mesh
        .triangle_cells
        .iter()
        .flatten()
        .copied()
        .filter(|&c| c != 1)
        .collect();
    cells.sort_unstable();
    cells.dedup();
    assert_eq!(cells, out.complex.labels);
    // Star: one centre per interface plus one dual vertex per (inner or exterior) tetrahedron.
    assert_eq!(
        out.mesh.vertices.len(),
        out.dual.complex.count(0) + out.dual.complex.count(2)
    );
    let jaccard = cell_2_adjacency(&out.mesh, &tissue.corners);
    assert!(
        jaccard > 0.5 && jaccard <= 1.0,
        "cell 2-adjacency {jaccard}"
    );
}

#[test]
fn delaunay_interface_triangulation_is_valid_and_adds_no_vertex() {
    let tissue = small_tissue();
    let input = DracoInput {
        volume: &tissue.volume,
        cells: &tissue.cells,
        corners: &tissue.corners,
    };
    let options = DracoOptions {
        triangulation: InterfaceTriangulation::Delaunay,
        ..voronoi_options()
    };
    let out = reconstruct_with(input, &options, &bowyer_watson, &Progress::none()).unwrap();
    assert_mesh_valid(&out.mesh);
    assert!(out.mesh.vertices.len() < out.dual.complex.count(0) + out.dual.complex.count(2));
}

#[test]
fn pipeline_is_deterministic() {
    let tissue = small_tissue();
    let input = DracoInput {
        volume: &tissue.volume,
        cells: &tissue.cells,
        corners: &tissue.corners,
    };
    let a = reconstruct_with(input, &voronoi_options(), &bowyer_watson, &Progress::none()).unwrap();
    let b = reconstruct_with(input, &voronoi_options(), &bowyer_watson, &Progress::none()).unwrap();
    assert_eq!(a.mesh, b.mesh);
}

fn cell(label: u32, barycenter: [f64; 3]) -> CellStats {
    CellStats {
        label,
        voxel_count: 1,
        volume: 1.0,
        barycenter,
        layer: 0,
        at_margin: false,
        components: 1,
    }
}

#[test]
fn too_few_or_coplanar_cells_are_a_no_cells_error() {
    let three: Vec<CellStats> = (0..3).map(|i| cell(i + 2, [i as f64, 0.0, 0.0])).collect();
    let err = delaunay_complex(&three, 1, 1.0, &bowyer_watson).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NoCells);
    let flat: Vec<CellStats> = (0..9)
        .map(|i| {
            cell(
                i + 2,
                [(i % 3) as f64, (i / 3) as f64 + 0.1 * i as f64, 0.0],
            )
        })
        .collect();
    let err = delaunay_complex(&flat, 1, 1.0, &bowyer_watson).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NoCells);
}

#[test]
fn draco_method_reports_unavailable_until_the_optimizer_lands() {
    let tissue = small_tissue();
    let input = DracoInput {
        volume: &tissue.volume,
        cells: &tissue.cells,
        corners: &tissue.corners,
    };
    let err = reconstruct_with(
        input,
        &DracoOptions::default(),
        &bowyer_watson,
        &Progress::none(),
    )
    .unwrap_err();
    assert_eq!(err.kind, ErrorKind::Algorithm);
}

/// A tissue hard enough for Voronoi (anisotropic, weighted cells), as real meristems are.
fn hard_tissue() -> draco_common::Tissue {
    synthetic_tissue(&TissueParams {
        cells: 380,
        radius: 21.0,
        voxel: 0.5,
        anisotropy: 1.6,
        weight_spread: 1.0,
        seed: 11,
    })
}

#[test]
fn voronoi_star_on_a_hard_tissue_is_valid_and_below_080() {
    let tissue = hard_tissue();
    assert!(tissue.cells.len() >= 300, "{} cells", tissue.cells.len());
    let input = DracoInput {
        volume: &tissue.volume,
        cells: &tissue.cells,
        corners: &tissue.corners,
    };
    let out =
        reconstruct_with(input, &voronoi_options(), &bowyer_watson, &Progress::none()).unwrap();
    assert_mesh_valid(&out.mesh);
    assert!(
        out.complex.labels.len() >= 290,
        "{} cells kept",
        out.complex.labels.len()
    );
    let jaccard = cell_2_adjacency(&out.mesh, &tissue.corners);
    assert!(
        (0.5..0.80).contains(&jaccard),
        "Voronoi-Star cell 2-adjacency {jaccard}"
    );
}
