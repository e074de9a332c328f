//! Voronoi-Star against DRACO-Star on one label image: the paper's cell 2-adjacency (Jaccard
//! of the label pairs of the image's 4-label corners and of the mesh corners, background
//! included), the hardness figure of the plain Delaunay of the barycenters (Jaccard of its
//! edges against the cell pairs of the image's 4-label corners, background excluded), and
//! the time of every step.
//!
//! Usage:
//! `cargo run --release --example draco_bench -- IMAGE [seed]` or
//! `cargo run --release --example draco_bench -- --synth-hard SEED` (image::synth's hard dome).

use std::collections::BTreeSet;
use std::time::Instant;

use dracostem::analysis::{AnalysisOptions, Corner, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, Method, delaunay_complex, reconstruct};
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::image::{LabelVolume, LoadOptions, load};
use dracostem::mesh::TissueMesh;
use dracostem::progress::Progress;

fn pairs_of(tuples: impl IntoIterator<Item = [u32; 4]>, skip: Option<u32>) -> BTreeSet<[u32; 2]> {
    let mut pairs = BTreeSet::new();
    for t in tuples {
        for a in 0..4 {
            for b in a + 1..4 {
                if skip.is_some_and(|s| t[a] == s || t[b] == s) {
                    continue;
                }
                pairs.insert([t[a].min(t[b]), t[a].max(t[b])]);
            }
        }
    }
    pairs
}

fn jaccard(a: &BTreeSet<[u32; 2]>, b: &BTreeSet<[u32; 2]>) -> f64 {
    let inter = a.intersection(b).count();
    inter as f64 / (a.len() + b.len() - inter).max(1) as f64
}

fn cell_2_adjacency(mesh: &TissueMesh, corners: &[Corner]) -> f64 {
    let image = pairs_of(corners.iter().map(|c| c.labels), None);
    let mesh = pairs_of(mesh.topology().corners().iter().map(|c| c.labels), None);
    jaccard(&image, &mesh)
}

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
    let background = volume.background();
    println!(
        "{name}: {:?} voxels, {} cells, {} corners; load {load_seconds:.3} s, analysis {analysis_seconds:.3} s",
        volume.shape(),
        adjacency.cells.len(),
        adjacency.corners.len()
    );
    let delaunay = delaunay_complex(&adjacency.cells, background, 1.0)?;
    let delaunay_pairs = pairs_of(
        delaunay
            .tetrahedra
            .iter()
            .map(|t| t.map(|v| delaunay.labels[v as usize])),
        None,
    );
    let image_cell_pairs = pairs_of(adjacency.corners.iter().map(|c| c.labels), Some(background));
    println!(
        "plain Delaunay of barycenters: cell-pair Jaccard {:.4} ({} edges, {} image corner cell pairs)",
        jaccard(&delaunay_pairs, &image_cell_pairs),
        delaunay_pairs.len(),
        image_cell_pairs.len()
    );
    for method in [Method::Voronoi, Method::Draco] {
        let options = DracoOptions {
            method,
            seed,
            ..DracoOptions::default()
        };
        let start = Instant::now();
        let out = reconstruct(
            DracoInput::new(&volume, &adjacency),
            &options,
            &Progress::none(),
        )?;
        let total = start.elapsed().as_secs_f64();
        let t = out.timings;
        println!(
            "{method:?}-Star: cell 2-adjacency {:.4}; {} cells meshed, {} triangles; seconds: delaunay {:.3}, carve {:.3}, optimize {:.3}, dual {:.3}, triangulate {:.3}, total {total:.3} ({} threads)",
            cell_2_adjacency(&out.mesh, &adjacency.corners),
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
