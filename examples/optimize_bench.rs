//! Times the DRACO adjacency-complex optimization on a real label image and prints the
//! cell-adjacency Jaccard indices of the carved Delaunay (Voronoi) complex and of the
//! optimized (DRACO) complex against the image.
//!
//! Usage: `cargo run --release --example optimize_bench [image.inr.gz] [cycles] [seed]`
//! (default image: `$DRACOSTEM_DATA/vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz`).

use dracostem::analysis::{AnalysisOptions, Corner, analyze};
use dracostem::draco::AdjacencyComplex;
use dracostem::draco::carve::{CarveOptions, carve};
use dracostem::draco::optimize::{OptimizeOptions, optimize_with_corners};
use dracostem::draco::pipeline::delaunay_complex;
use dracostem::image::{LoadOptions, load};
use dracostem::progress::Progress;
use std::collections::BTreeSet;
use std::time::Instant;

fn jaccard<T: Ord>(a: &BTreeSet<T>, b: &BTreeSet<T>) -> f64 {
    let inter = a.intersection(b).count();
    inter as f64 / (a.len() + b.len() - inter).max(1) as f64
}

/// Cell–cell pairs (background excluded) of the image corners.
fn image_pairs(corners: &[Corner], background: u32) -> BTreeSet<[u32; 2]> {
    let mut out = BTreeSet::new();
    for c in corners {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (c.labels[i], c.labels[j]);
                if a != background && b != background {
                    out.insert([a.min(b), a.max(b)]);
                }
            }
        }
    }
    out
}

fn complex_pairs(c: &AdjacencyComplex) -> BTreeSet<[u32; 2]> {
    let mut out = BTreeSet::new();
    for t in &c.tetrahedra {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (c.labels[t[i] as usize], c.labels[t[j] as usize]);
                out.insert([a.min(b), a.max(b)]);
            }
        }
    }
    out
}

fn complex_tuples(c: &AdjacencyComplex) -> BTreeSet<[u32; 4]> {
    c.tetrahedra
        .iter()
        .map(|t| {
            let mut l = t.map(|v| c.labels[v as usize]);
            l.sort_unstable();
            l
        })
        .collect()
}

fn main() -> dracostem::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let data = std::env::var("DRACOSTEM_DATA")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data").to_string());
    let path = args.get(1).cloned().unwrap_or_else(|| {
        format!("{data}/vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz")
    });
    let cycles: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);

    let start = Instant::now();
    let volume = load(std::path::Path::new(&path), &LoadOptions::default())?;
    let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none())?;
    let (cells, corners) = (adjacency.cells, adjacency.corners);
    let background = volume.background();
    println!(
        "{path}: {} cells, {} corners, load+analysis {:.2} s",
        cells.len(),
        corners.len(),
        start.elapsed().as_secs_f64()
    );
    let start = Instant::now();
    let delaunay = delaunay_complex(&cells, background, 1.0)?;
    let (carved, _) = carve(&delaunay, &volume, &corners, &CarveOptions::default())?;
    println!(
        "delaunay {} tets, carved {} tets, {:.2} s",
        delaunay.tetrahedra.len(),
        carved.tetrahedra.len(),
        start.elapsed().as_secs_f64()
    );
    let options = OptimizeOptions {
        cycles,
        seed,
        ..OptimizeOptions::default()
    };
    let tuples: Vec<[u32; 4]> = corners.iter().map(|c| c.labels).collect();
    let start = Instant::now();
    let (optimized, report) =
        optimize_with_corners(&carved, &tuples, background, &options, &Progress::none())?;
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "optimize: {cycles} cycles, {} steps, {} edge removals, {} triangle flips, {:.2} s ({} threads)",
        report.steps,
        report.edge_removals,
        report.triangle_flips,
        seconds,
        rayon::current_num_threads()
    );
    println!(
        "matched corners (exterior included): {} -> {} of {}",
        report.matched_corners.0, report.matched_corners.1, report.corners
    );
    let image = image_pairs(&corners, background);
    let inner_corners: BTreeSet<[u32; 4]> = corners
        .iter()
        .map(|c| c.labels)
        .filter(|l| !l.contains(&background))
        .collect();
    for (name, c) in [
        ("Voronoi (carved Delaunay)", &carved),
        ("DRACO (optimized)", &optimized),
    ] {
        println!(
            "{name}: {} tets, cell-pair Jaccard {:.3}, inner 4-tuple Jaccard {:.3}",
            c.tetrahedra.len(),
            jaccard(&complex_pairs(c), &image),
            jaccard(&complex_tuples(c), &inner_corners)
        );
    }
    dracostem::complex::check_tetrahedra(&optimized.tetrahedra, &optimized.positions)?;
    println!("optimized complex passes complex::check_tetrahedra");
    Ok(())
}
