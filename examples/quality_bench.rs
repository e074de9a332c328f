//! Times the quality estimators on a p194-t2-sized problem: a 10×10×10 block tissue
//! (1000 cells, faces split 4×4 → 105,600 triangles) in a 501³ image (126 M voxels of
//! 0.25 µm), exact and with jittered vertices. Prints the table and the timings, writes
//! `quality.svg` and `quality.json` into the directory given as first argument (default
//! the current directory).
//!
//! `cargo run --release --example quality_bench -- /tmp/quality`

use std::time::Instant;

use dracostem::mesh::TissueMesh;
use dracostem::quality::blocks::{
    Blocks, block_image, block_mesh_subdivided, image_cells, lattice_corners,
};
use dracostem::quality::{
    ImageReference, QualityOptions, compute_intrinsic, compute_with_reference, report,
    voxelize::voxelize,
};
use dracostem::rng::Rng;

fn main() -> dracostem::Result<()> {
    let out = std::env::args().nth(1).unwrap_or_else(|| ".".to_string());
    std::fs::create_dir_all(&out)
        .map_err(|e| dracostem::Error::new(dracostem::ErrorKind::Io, e.to_string()))?;
    // Cells of 50 voxels (12.5 µm), walls between voxel centres, 0.5 voxel of margin.
    let blocks = Blocks::grid([10, 10, 10], 0.125, 12.5);
    let t = Instant::now();
    let image = block_image(&blocks, [501, 501, 501], 0.25);
    let cells = image_cells(&image);
    let corners = lattice_corners(&blocks, [0.0; 3]);
    println!(
        "image {:?} ({} voxels), {} cells, {} corners built in {:.2} s",
        image.shape(),
        image.len(),
        cells.len(),
        corners.len(),
        t.elapsed().as_secs_f64()
    );
    let exact = block_mesh_subdivided(&blocks, 4);
    let jittered = jitter(&exact, 0.8, 42);
    println!(
        "mesh: {} vertices, {} triangles",
        exact.vertices.len(),
        exact.triangles.len()
    );
    let reference = ImageReference {
        cells: &cells,
        corners: &corners,
    };
    let options = QualityOptions::default();
    let t = Instant::now();
    let vox = voxelize(&jittered, image.shape(), image.voxel_size())?;
    println!(
        "voxelization alone: {:.3} s ({} runs, {} overlapping voxels)",
        t.elapsed().as_secs_f64(),
        vox.runs.len(),
        vox.overlap_voxels
    );
    let intrinsic = compute_intrinsic(&jittered, &options)?;
    println!("intrinsic estimators: {:.3} s", intrinsic.seconds);
    let q_exact = compute_with_reference(&exact, &image, reference, &options)?;
    let q_jitter = compute_with_reference(&jittered, &image, reference, &options)?;
    println!(
        "all twelve: exact {:.3} s, jittered {:.3} s (threads: {})",
        q_exact.seconds,
        q_jitter.seconds,
        rayon::current_num_threads()
    );
    let meshes = [("exact blocks", &q_exact), ("jittered ±0.8 µm", &q_jitter)];
    println!("{}", report::table(&meshes));
    println!("{}", report::json(&q_jitter));
    let write = |name: &str, text: String| {
        std::fs::write(format!("{out}/{name}"), text)
            .map_err(|e| dracostem::Error::new(dracostem::ErrorKind::Io, e.to_string()))
    };
    write("quality.svg", report::spider_svg(&meshes))?;
    write("quality.json", report::json(&q_jitter))?;
    Ok(())
}

/// Moves every vertex uniformly within ±`amplitude` µm per axis (cells stay closed: the
/// vertices are shared).
fn jitter(mesh: &TissueMesh, amplitude: f64, seed: u64) -> TissueMesh {
    let mut rng = Rng::new(seed);
    let mut out = mesh.clone();
    for p in &mut out.vertices {
        for x in p.iter_mut() {
            *x += rng.uniform(-amplitude, amplitude);
        }
    }
    out
}
