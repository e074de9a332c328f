//! The sheet reconstruction (`draco::sheet`) on generated tissues: 1, 2 and 3 box cells,
//! a row and a 2×2 sheet of box cells meshed with exact walls (every image wall in the
//! mesh; a mesh wall that is not an image wall only between two cells of one ambiguous
//! corner, where four cells meet along a line) and cell volumes within 5 % of the boxes;
//! a generated epidermis-only dome (every cell that does not touch the background set to
//! the background) with every cell closed and DRACO's cell 2-adjacency above Voronoi's.

mod draco_common;

use std::collections::HashSet;

use draco_common::{
    Tissue, assert_mesh_valid, cell_2_adjacency, image_walls, mesh_walls, pairs_of,
};
use dracostem::ErrorKind;
use dracostem::draco::pipeline::{
    DracoInput, DracoOptions, DracoOutput, Method, Reconstruction, reconstruct,
};
use dracostem::image::derive::epidermis_only;
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::mesh::properties::cell_geometry;
use dracostem::progress::Progress;
use dracostem::quality::blocks::{Blocks, block_image};

/// Box cells of 4 µm on a `dims` grid (labels 2, 3, ... or `labels`, 1 = background) with
/// 1 µm of background around, 0.5 µm voxels.
fn boxes(dims: [usize; 3], labels: Option<Vec<u32>>) -> Tissue {
    let mut b = Blocks::grid(dims, 1.0, 4.0);
    if let Some(labels) = labels {
        b.labels = labels;
    }
    let shape = dims.map(|d| ((2.0 + d as f64 * 4.0) / 0.5) as usize + 1);
    Tissue::analysed(block_image(&b, shape, 0.5))
}

fn mesh(tissue: &Tissue, method: Method) -> DracoOutput {
    let options = DracoOptions {
        method,
        ..DracoOptions::default()
    };
    reconstruct(tissue.input(), &options, &Progress::none())
        .unwrap_or_else(|e| panic!("{method:?}: {e}"))
}

/// Checks the exact walls and volumes of a box tissue meshed by DRACO (see the module
/// comment); returns the output.
fn check_boxes(tissue: &Tissue) -> DracoOutput {
    let out = mesh(tissue, Method::Draco);
    assert_eq!(out.reconstruction, Reconstruction::Sheet);
    assert_mesh_valid(&out.mesh);
    assert!(out.unmeshed.is_empty(), "{:?}", out.unmeshed);
    let topo = out.mesh.topology();
    assert_eq!(topo.cell_labels.len(), tissue.adjacency.cells.len());
    let image: HashSet<[u32; 2]> = image_walls(tissue).into_iter().collect();
    let meshed: HashSet<[u32; 2]> = mesh_walls(&out.mesh).into_iter().collect();
    for wall in &image {
        assert!(meshed.contains(wall), "image wall {wall:?} not in the mesh");
    }
    let corner_pairs = pairs_of(tissue.adjacency.corners.iter().map(|c| c.labels));
    for wall in meshed.difference(&image) {
        assert!(
            corner_pairs.contains(wall),
            "mesh wall {wall:?} is neither an image wall nor a corner pair"
        );
    }
    for cell in cell_geometry(&out.mesh, &topo) {
        let expected = tissue.adjacency.cell(cell.label).unwrap().volume;
        assert!(
            (cell.volume - expected).abs() <= 0.05 * expected,
            "cell {}: volume {} for {expected}",
            cell.label,
            cell.volume
        );
    }
    out
}

#[test]
fn one_box_cell_is_its_closed_outer_surface() {
    let tissue = boxes([1, 1, 1], None);
    let out = check_boxes(&tissue);
    assert_eq!(mesh_walls(&out.mesh), vec![[2, 1]]);
    // Its 8 corners are dual vertices: a hexahedron, each face a quadrilateral.
    assert_eq!(out.dual.positions.len(), 8);
    for method in [Method::Voronoi, Method::Layers] {
        assert_mesh_valid(&mesh(&tissue, method).mesh);
    }
}

#[test]
fn two_box_cells_share_their_wall() {
    let out = check_boxes(&boxes([2, 1, 1], None));
    assert_eq!(mesh_walls(&out.mesh), vec![[2, 1], [2, 3], [3, 1]]);
}

#[test]
fn three_box_cells_in_a_row_or_an_l() {
    check_boxes(&boxes([3, 1, 1], None));
    // 2 3 / . 4: cells 2 and 4 meet along the notch line only.
    check_boxes(&boxes([2, 2, 1], Some(vec![2, 3, 1, 4])));
    // Four in a row: collinear barycenters.
    check_boxes(&boxes([4, 1, 1], None));
}

#[test]
fn a_sheet_of_box_cells_is_reconstructed_in_2d() {
    let out = check_boxes(&boxes([2, 2, 1], None));
    // Four cells meet along the central line: one diagonal wall between two of them.
    let diagonals = mesh_walls(&out.mesh)
        .into_iter()
        .filter(|w| *w == [2, 5] || *w == [3, 4])
        .count();
    assert_eq!(diagonals, 1);
    check_boxes(&boxes([3, 3, 1], None));
}

#[test]
fn no_cell_is_still_an_error() {
    let tissue = boxes([1, 1, 1], None);
    let input = DracoInput {
        cells: &[],
        walls: &[],
        corners: &[],
        volume: &tissue.volume,
    };
    let err = reconstruct(input, &DracoOptions::default(), &Progress::none()).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NoCells);
}

/// The generated dome with an L1 layer, every cell not touching the background set to
/// the background: a closed shell of cells over an unlabelled interior.
fn generated_epidermis() -> Tissue {
    let params = SynthParams {
        l1_thickness: 0.6 * SynthParams::default().cell_size,
        base_z: 0.0,
        ..SynthParams::default()
    };
    Tissue::analysed(epidermis_only(&dome_tissue(&params).unwrap().volume))
}

#[test]
fn generated_epidermis_only_dome_meshes_every_cell_and_draco_beats_voronoi() {
    let tissue = generated_epidermis();
    let cells = tissue.adjacency.cells.len();
    assert!(cells >= 30, "{cells} cells");
    let mut adjacency = Vec::new();
    for method in [Method::Voronoi, Method::Draco, Method::Layers] {
        let out = mesh(&tissue, method);
        assert_eq!(out.reconstruction, Reconstruction::Sheet, "{method:?}");
        assert_mesh_valid(&out.mesh);
        assert_eq!(out.mesh.topology().cell_labels.len(), cells, "{method:?}");
        assert!(out.unmeshed.is_empty());
        adjacency.push(cell_2_adjacency(&out.mesh, &tissue.adjacency.corners));
    }
    eprintln!(
        "cell 2-adjacency: Voronoi {:.4}, DRACO {:.4}, layers {:.4}",
        adjacency[0], adjacency[1], adjacency[2]
    );
    assert!(
        adjacency[1] > adjacency[0],
        "DRACO {} Voronoi {}",
        adjacency[1],
        adjacency[0]
    );
    assert!(adjacency[1] >= 0.85, "DRACO {}", adjacency[1]);
}

#[test]
fn sheet_reconstruction_is_the_same_with_1_2_and_4_threads() {
    let tissue = generated_epidermis();
    let with_threads = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| mesh(&tissue, Method::Draco).mesh)
    };
    let one = with_threads(1);
    for n in [2, 4] {
        assert!(
            with_threads(n) == one,
            "sheet mesh at {n} threads differs from 1 thread"
        );
    }
}
