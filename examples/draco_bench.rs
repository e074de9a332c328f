//! Voronoi-Star against DRACO-Star on one label image: the paper's cell 2-adjacency (Jaccard
//! of the label pairs of the image's 4-label corners and of the mesh corners, background
//! included), the hardness figure of the plain Delaunay of the barycenters (Jaccard of its
//! edges against the cell pairs of the image's 4-label corners, background excluded), and
//! the time of every step.
//!
//! Usage:
//! `cargo run --release --example draco_bench -- IMAGE [seed]` or
//! `cargo run --release --example draco_bench -- --synth-hard SEED` (image::synth's hard dome).

#[path = "../tests/draco_common/mod.rs"]
mod draco_common;

use std::time::Instant;

use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::draco::pipeline::{DracoOptions, Method, reconstruct};
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::image::{LabelVolume, LoadOptions, load};
use dracostem::progress::Progress;

use draco_common::{Tissue, cell_2_adjacency, delaunay_hardness};

fn volume_from_args(args: &[String]) -> dracostem::Result<(String, LabelVolume, f64, u64)> {
    let start = Instant::now();
    if args.first().map(String::as_str) == Some("--synth-hard") {
        let seed = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
        let tissue = dome_tissue(&SynthParams::hard(seed))?;
        return Ok((
            format!("synth hard seed {seed}"),
            tissue.volume,
            start.elapsed().as_secs_f64(),
            seed,
        ));
    }
    let path = args
        .first()
        .cloned()
        .expect("usage: draco_bench IMAGE [seed] | --synth-hard SEED");
    let seed = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let volume = load(&path, &LoadOptions::default())?;
    Ok((path, volume, start.elapsed().as_secs_f64(), seed))
}

fn main() -> dracostem::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (name, volume, load_seconds, seed) = volume_from_args(&args)?;
    let start = Instant::now();
    let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none())?;
    let analysis_seconds = start.elapsed().as_secs_f64();
    println!(
        "{name}: {:?} voxels, {} cells, {} corners; load {load_seconds:.3} s, analysis {analysis_seconds:.3} s",
        volume.shape(),
        adjacency.cells.len(),
        adjacency.corners.len()
    );
    let tissue = Tissue { volume, adjacency };
    println!(
        "plain Delaunay of barycenters: cell-pair Jaccard {:.4}",
        delaunay_hardness(&tissue)
    );
    for method in [Method::Voronoi, Method::Draco] {
        let options = DracoOptions {
            method,
            seed,
            ..DracoOptions::default()
        };
        let start = Instant::now();
        let out = reconstruct(tissue.input(), &options, &Progress::none())?;
        let total = start.elapsed().as_secs_f64();
        let t = out.timings;
        println!(
            "{method:?}-Star: cell 2-adjacency {:.4}; {} cells meshed, {} triangles; seconds: delaunay {:.3}, carve {:.3}, optimize {:.3}, dual {:.3}, triangulate {:.3}, total {total:.3} ({} threads)",
            cell_2_adjacency(&out.mesh, &tissue.adjacency.corners),
            out.mesh.topology().cell_labels.len(),
            out.mesh.triangles.len(),
            t.delaunay.as_secs_f64(),
            t.carve.as_secs_f64(),
            t.optimize.as_secs_f64(),
            t.dual.as_secs_f64(),
            t.triangulate.as_secs_f64(),
            rayon::current_num_threads()
        );
        if let Some(r) = &out.optimize_report {
            println!(
                "  optimize: {} steps, {} edge removals, {} triangle flips, matched corners {} -> {} of {}",
                r.steps,
                r.edge_removals,
                r.triangle_flips,
                r.matched_corners.0,
                r.matched_corners.1,
                r.corners
            );
        }
    }
    Ok(())
}
