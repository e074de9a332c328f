//! Voronoi-Star and DRACO-Star pipelines on synthetic tissues: adjacency-complex invariants
//! after carving, mesh invariants, cell 2-adjacency against the image corners, degenerate
//! inputs.

mod draco_common;

use draco_common::{Tissue, TissueParams, assert_mesh_valid, cell_2_adjacency, synthetic_tissue};
use dracostem::ErrorKind;
use dracostem::analysis::CellStats;
use dracostem::complex::check_tetrahedra;
use dracostem::draco::carve::{CarveOptions, carve};
use dracostem::draco::pipeline::{DracoOptions, Method, delaunay_complex, reconstruct};
use dracostem::draco::triangulate::InterfaceTriangulation;
use dracostem::progress::Progress;

fn voronoi_options() -> DracoOptions {
    DracoOptions {
        method: Method::Voronoi,
        ..DracoOptions::default()
    }
}

fn small_tissue() -> Tissue {
    synthetic_tissue(&TissueParams {
        cells: 60,
        radius: 12.0,
        voxel: 0.5,
        anisotropy: 1.0,
        weight_spread: 0.0,
        seed: 7,
    })
}

/// A tissue hard enough for Voronoi (anisotropic, weighted cells), as real meristems are.
fn hard_tissue() -> Tissue {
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
fn delaunay_and_carved_complexes_are_valid_tetrahedrizations() {
    let tissue = small_tissue();
    let corners = &tissue.adjacency.corners;
    let delaunay = delaunay_complex(&tissue.adjacency.cells, 1, 1.0).unwrap();
    check_tetrahedra(&delaunay.tetrahedra, &delaunay.positions).unwrap();
    let (carved, report) =
        carve(&delaunay, &tissue.volume, corners, &CarveOptions::default()).unwrap();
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
    let mut used = vec![false; carved.labels.len()];
    carved
        .tetrahedra
        .iter()
        .flatten()
        .for_each(|&v| used[v as usize] = true);
    assert!(used.iter().all(|&u| u), "a kept cell is in no tetrahedron");
}

#[test]
fn voronoi_star_mesh_is_valid() {
    let tissue = small_tissue();
    let out = reconstruct(tissue.input(), &voronoi_options(), &Progress::none()).unwrap();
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
    let jaccard = cell_2_adjacency(&out.mesh, &tissue.adjacency.corners);
    assert!(
        jaccard > 0.5 && jaccard <= 1.0,
        "cell 2-adjacency {jaccard}"
    );
}

#[test]
fn delaunay_interface_triangulation_is_valid_and_adds_no_vertex() {
    let tissue = small_tissue();
    let options = DracoOptions {
        triangulation: InterfaceTriangulation::Delaunay,
        ..voronoi_options()
    };
    let out = reconstruct(tissue.input(), &options, &Progress::none()).unwrap();
    assert_mesh_valid(&out.mesh);
    assert!(out.mesh.vertices.len() < out.dual.complex.count(0) + out.dual.complex.count(2));
}

#[test]
fn pipeline_is_deterministic() {
    let tissue = small_tissue();
    let a = reconstruct(tissue.input(), &voronoi_options(), &Progress::none()).unwrap();
    let b = reconstruct(tissue.input(), &voronoi_options(), &Progress::none()).unwrap();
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
    let err = delaunay_complex(&three, 1, 1.0).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NoCells);
    let flat: Vec<CellStats> = (0..9)
        .map(|i| {
            cell(
                i + 2,
                [(i % 3) as f64, (i / 3) as f64 + 0.1 * i as f64, 0.0],
            )
        })
        .collect();
    let err = delaunay_complex(&flat, 1, 1.0).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NoCells);
}

#[test]
fn voronoi_star_on_a_hard_tissue_is_valid_and_below_080() {
    let tissue = hard_tissue();
    assert!(
        tissue.adjacency.cells.len() >= 300,
        "{} cells",
        tissue.adjacency.cells.len()
    );
    let out = reconstruct(tissue.input(), &voronoi_options(), &Progress::none()).unwrap();
    assert_mesh_valid(&out.mesh);
    assert!(
        out.complex.labels.len() >= 290,
        "{} cells kept",
        out.complex.labels.len()
    );
    let jaccard = cell_2_adjacency(&out.mesh, &tissue.adjacency.corners);
    assert!(
        (0.5..0.80).contains(&jaccard),
        "Voronoi-Star cell 2-adjacency {jaccard}"
    );
}

#[test]
fn draco_star_on_a_hard_tissue_beats_voronoi_and_reaches_090() {
    let tissue = hard_tissue();
    let corners = &tissue.adjacency.corners;
    let voronoi = reconstruct(tissue.input(), &voronoi_options(), &Progress::none()).unwrap();
    let draco = reconstruct(tissue.input(), &DracoOptions::default(), &Progress::none()).unwrap();
    assert_mesh_valid(&draco.mesh);
    check_tetrahedra(&draco.complex.tetrahedra, &draco.complex.positions).unwrap();
    let (v, d) = (
        cell_2_adjacency(&voronoi.mesh, corners),
        cell_2_adjacency(&draco.mesh, corners),
    );
    eprintln!("cell 2-adjacency: Voronoi-Star {v:.4}, DRACO-Star {d:.4}");
    assert!(d > v, "DRACO {d} not above Voronoi {v}");
    assert!(d >= 0.90, "DRACO cell 2-adjacency {d}");
}
