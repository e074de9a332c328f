//! DRACO on the library's own generated tissues (`image::synth`): the hard dome is as hard
//! for the plain Delaunay of barycenters as real meristems (p194-t2 0.68, seg_2_ok 0.74),
//! Voronoi-Star stays below 0.80, DRACO-Star beats it and reaches 0.90 (the thread-count
//! independence is in `tests/determinism.rs`).

mod draco_common;

use draco_common::{Tissue, assert_mesh_valid, cell_2_adjacency, delaunay_hardness};
use dracostem::complex::check_tetrahedra;
use dracostem::draco::pipeline::{DracoOptions, DracoOutput, Method, reconstruct};
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::progress::Progress;

fn synth_tissue(params: &SynthParams) -> Tissue {
    Tissue::analysed(dome_tissue(params).unwrap().volume)
}

fn run(tissue: &Tissue, method: Method) -> DracoOutput {
    let options = DracoOptions {
        method,
        ..DracoOptions::default()
    };
    reconstruct(tissue.input(), &options, &Progress::none()).unwrap()
}

#[test]
fn hard_synthetic_dome_is_as_hard_as_real_meristems_and_draco_recovers_it() {
    let tissue = synth_tissue(&SynthParams::hard(1));
    let cells = tissue.adjacency.cells.len();
    assert!(cells >= 300, "{cells} cells");
    let hardness = delaunay_hardness(&tissue);
    assert!(
        (0.64..0.78).contains(&hardness),
        "plain Delaunay recovers {hardness:.3} of the corner cell pairs (real: 0.68-0.74)"
    );
    let voronoi = run(&tissue, Method::Voronoi);
    let draco = run(&tissue, Method::Draco);
    for out in [&voronoi, &draco] {
        assert_mesh_valid(&out.mesh);
        check_tetrahedra(&out.complex.tetrahedra, &out.complex.positions).unwrap();
        assert!(out.mesh.topology().cell_labels.len() >= cells - 5);
    }
    let corners = &tissue.adjacency.corners;
    let (v, d) = (
        cell_2_adjacency(&voronoi.mesh, corners),
        cell_2_adjacency(&draco.mesh, corners),
    );
    eprintln!("hardness {hardness:.4}, Voronoi-Star {v:.4}, DRACO-Star {d:.4}");
    assert!(v < 0.80, "Voronoi-Star cell 2-adjacency {v}");
    assert!(d > v, "DRACO {d} not above Voronoi {v}");
    assert!(d >= 0.90, "DRACO-Star cell 2-adjacency {d}");
}

#[test]
fn untangling_removes_most_crossing_walls_without_losing_quality() {
    use dracostem::mesh::intersections::crossing_triangle_pairs;
    use dracostem::quality::{ImageReference, QualityOptions, compute_with_reference};
    let tissue = synth_tissue(&SynthParams::hard(1));
    let run_with = |untangle: bool| {
        let mut options = DracoOptions::default();
        options.dual.untangle = untangle;
        let out = reconstruct(tissue.input(), &options, &Progress::none()).unwrap();
        assert_mesh_valid(&out.mesh);
        let reference = ImageReference {
            cells: &tissue.adjacency.cells,
            corners: &tissue.adjacency.corners,
        };
        let quality = compute_with_reference(
            &out.mesh,
            &tissue.volume,
            reference,
            &QualityOptions::default(),
        )
        .unwrap();
        (crossing_triangle_pairs(&out.mesh).len(), quality.mean)
    };
    let (tangled, tangled_mean) = run_with(false);
    let (untangled, untangled_mean) = run_with(true);
    eprintln!("crossings {tangled} -> {untangled}, mean {tangled_mean:.4} -> {untangled_mean:.4}");
    assert!(
        tangled > 100,
        "{tangled} crossings with the reference placement"
    );
    assert!(untangled * 20 <= tangled, "{untangled} crossings left");
    assert!(untangled_mean >= tangled_mean - 0.01);
}
