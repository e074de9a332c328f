//! Times the DRACO adjacency-complex optimization on a real label image as the pipeline
//! runs it (the carved Delaunay complex with its attached cells, the image corners and the
//! walls' pair targets) and prints the cell-adjacency Jaccard indices of the carved
//! (Voronoi) complex and of the optimized (DRACO) complex against the image, and a
//! fingerprint of the optimized complex (equal fingerprints: bit-identical results).
//!
//! Usage: `cargo run --release --example optimize_bench [image.inr.gz] [cycles] [seed] [runs]`
//! (default image: `$DRACOSTEM_DATA/vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz`;
//! `runs` optimizations are timed, default 1, and their median printed).

use dracostem::analysis::{AnalysisOptions, Corner, analyze};
use dracostem::draco::AdjacencyComplex;
use dracostem::draco::optimize::{OptimizeOptions, optimize_with_targets};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, carved_delaunay, image_pairs};
use dracostem::image::{LoadOptions, load};
use dracostem::progress::Progress;
use std::collections::BTreeSet;
use std::hash::{Hash, Hasher};
use std::time::Instant;

fn jaccard<T: Ord>(a: &BTreeSet<T>, b: &BTreeSet<T>) -> f64 {
    let inter = a.intersection(b).count();
    inter as f64 / (a.len() + b.len() - inter).max(1) as f64
}

/// Cell–cell pairs (background excluded) of the image corners.
fn corner_pairs(corners: &[Corner], background: u32) -> BTreeSet<[u32; 2]> {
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
    let runs: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1).max(1);

    let start = Instant::now();
    let volume = load(std::path::Path::new(&path), &LoadOptions::default())?;
    let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none())?;
    let corners: &[Corner] = &adjacency.corners;
    let background = volume.background();
    println!(
        "{path}: {} cells, {} corners, load+analysis {:.2} s",
        adjacency.cells.len(),
        corners.len(),
        start.elapsed().as_secs_f64()
    );
    let input = DracoInput::new(&volume, &adjacency);
    let start = Instant::now();
    let (carved, _) = carved_delaunay(input, &DracoOptions::default())?;
    println!(
        "carved {} tets, {:.2} s",
        carved.tetrahedra.len(),
        start.elapsed().as_secs_f64()
    );
    let options = OptimizeOptions {
        cycles,
        seed,
        ..OptimizeOptions::default()
    };
    let tuples: Vec<[u32; 4]> = corners.iter().map(|c| c.labels).collect();
    let pairs = image_pairs(input, options.pair_wall_area);
    let mut seconds = Vec::with_capacity(runs);
    let mut result = None;
    for _ in 0..runs {
        let start = Instant::now();
        let out = optimize_with_targets(
            &carved,
            &tuples,
            &pairs,
            background,
            &options,
            &Progress::none(),
        )?;
        seconds.push(start.elapsed().as_secs_f64());
        result = Some(out);
    }
    let Some((optimized, report)) = result else {
        return Ok(());
    };
    seconds.sort_by(f64::total_cmp);
    println!(
        "optimize: {cycles} cycles, {} steps, {} edge removals, {} triangle flips, median {:.2} s of {runs} runs {:.2?} ({} threads)",
        report.steps,
        report.edge_removals,
        report.triangle_flips,
        seconds[seconds.len() / 2],
        seconds,
        rayon::current_num_threads()
    );
    println!(
        "matched corners (exterior included): {} -> {} of {}",
        report.matched_corners.0, report.matched_corners.1, report.corners
    );
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    optimized.tetrahedra.hash(&mut hasher);
    println!("fingerprint {:016x}", hasher.finish());
    let image = corner_pairs(corners, background);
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
