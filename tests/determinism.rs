//! Every parallel step gives the same result at 1, 2 and 4 threads: the image analysis, the
//! DRACO reconstruction (Delaunay, carving, annealing, dual, triangulation) for DRACO-Star,
//! Voronoi-Star and the layer complexes, and the quality estimators, each run inside a
//! rayon pool of that many threads on a generated meristem. (STEM's counterpart is
//! `stem_is_the_same_with_1_2_and_4_threads` in `tests/stem_pipeline.rs`, the sheet path's
//! in `tests/draco_sheet.rs`.)

use dracostem::analysis::{AnalysisOptions, ImageAdjacency, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, DracoOutput, Method, reconstruct};
use dracostem::image::LabelVolume;
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::mesh::TissueMesh;
use dracostem::progress::Progress;
use dracostem::quality::{ImageReference, Quality, QualityOptions, compute_with_reference};

const THREADS: [usize; 3] = [1, 2, 4];

/// `f` run in a pool of `n` threads.
fn with_threads<R: Send>(n: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("thread pool")
        .install(f)
}

/// The results at every count of [`THREADS`], asserted equal to the first; returns it.
fn same_at_every_thread_count<R: Send + PartialEq + std::fmt::Debug>(
    what: &str,
    f: impl Fn() -> R + Sync,
) -> R {
    let mut results: Vec<R> = THREADS.iter().map(|&n| with_threads(n, &f)).collect();
    for (n, r) in THREADS.iter().zip(&results).skip(1) {
        assert!(
            *r == results[0],
            "{what}: the result at {n} threads differs from the one at 1 thread"
        );
    }
    results.swap_remove(0)
}

fn analysed(volume: &LabelVolume) -> ImageAdjacency {
    let mut a = analyze(volume, &AnalysisOptions::default(), &Progress::none()).unwrap();
    a.timings.clear();
    a
}

fn draco(volume: &LabelVolume, adjacency: &ImageAdjacency, method: Method) -> DracoOutput {
    let options = DracoOptions {
        method,
        seed: 5,
        ..DracoOptions::default()
    };
    let input = DracoInput::new(volume, adjacency);
    reconstruct(input, &options, &Progress::none()).unwrap()
}

fn quality(volume: &LabelVolume, adjacency: &ImageAdjacency, mesh: &TissueMesh) -> Quality {
    let reference = ImageReference {
        cells: &adjacency.cells,
        corners: &adjacency.corners,
    };
    let mut q =
        compute_with_reference(mesh, volume, reference, &QualityOptions::default()).unwrap();
    q.seconds = 0.0;
    q
}

/// The parts of a reconstruction that are results (not timings): the mesh and the rest
/// in `Debug` form (exact for floats).
fn outcome(out: DracoOutput) -> (TissueMesh, String) {
    let facts = (
        out.complex,
        out.dual.positions,
        out.unmeshed.iter().map(|u| u.label).collect::<Vec<_>>(),
        out.separate_cells,
        out.optimize_report
            .map(|r| (r.steps, r.edge_removals, r.triangle_flips)),
    );
    (out.mesh, format!("{facts:?}"))
}

#[test]
fn the_whole_pipeline_is_the_same_at_1_2_and_4_threads() {
    // About 150 cells with an L1 layer (the hard dome, 3/4 of its size).
    let volume = dome_tissue(&SynthParams {
        shape: [120, 120, 96],
        ..SynthParams::meristem(4)
    })
    .unwrap()
    .volume;
    let adjacency = same_at_every_thread_count("analysis", || analysed(&volume));
    assert!(
        adjacency.cells.len() > 100,
        "{} cells",
        adjacency.cells.len()
    );
    for method in [Method::Draco, Method::Voronoi, Method::Layers] {
        let (mesh, _) = same_at_every_thread_count(&format!("{method:?} reconstruction"), || {
            outcome(draco(&volume, &adjacency, method))
        });
        assert!(
            mesh.triangles.len() > 1000,
            "{method:?}: {} triangles",
            mesh.triangles.len()
        );
        if method == Method::Draco {
            same_at_every_thread_count("quality", || quality(&volume, &adjacency, &mesh));
        }
    }
}
