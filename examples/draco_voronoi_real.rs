//! Voronoi-Star on a real label image: prints the cell 2-adjacency (Jaccard of the label
//! pairs of image and mesh corners, background included) and the time per step.
//!
//! Usage: `cargo run --release --example draco_voronoi_real -- FILE.inr.gz [z_scale]`.
//! Until `geometry::delaunay` and `analysis::analyze` are on main it uses the test helpers
//! (brute-force Bowyer–Watson, plain 2×2×2 corner extraction).

#[path = "../tests/draco_common/mod.rs"]
mod draco_common;

use std::time::Instant;

use dracostem::draco::pipeline::{DracoInput, DracoOptions, Method, reconstruct_with};
use dracostem::image::LoadOptions;
use dracostem::progress::Progress;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or("usage: draco_voronoi_real FILE [z_scale]")?;
    let z_scale: f64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(1.0);
    let start = Instant::now();
    let volume = dracostem::image::inr::read_inr(path.as_ref(), &LoadOptions::default())?;
    let load = start.elapsed();
    let start = Instant::now();
    let (cells, corners) = draco_common::analyze(&volume);
    let analysis = start.elapsed();
    let input = DracoInput {
        volume: &volume,
        cells: &cells,
        corners: &corners,
    };
    let options = DracoOptions {
        method: Method::Voronoi,
        delaunay_z_scale: z_scale,
        ..DracoOptions::default()
    };
    let out = reconstruct_with(
        input,
        &options,
        &draco_common::bowyer_watson,
        &Progress::none(),
    )?;
    let jaccard = draco_common::cell_2_adjacency(&out.mesh, &corners);
    println!(
        "{path}: {:?} voxels, {} cells, {} corners",
        volume.shape(),
        cells.len(),
        corners.len()
    );
    println!("load {load:.2?}, analysis (test helper) {analysis:.2?}");
    println!("timings {:?}", out.timings);
    println!(
        "carving {:?}; kept {} cells, {} tetrahedra",
        out.carve_report,
        out.complex.labels.len(),
        out.complex.tetrahedra.len()
    );
    println!(
        "mesh {} vertices, {} triangles",
        out.mesh.vertices.len(),
        out.mesh.triangles.len()
    );
    println!("Voronoi-Star cell 2-adjacency {jaccard:.4}");
    Ok(())
}
