//! STEM figures on one image: DRACO-Star, then STEM with the default options (and the
//! variants asked for), printing the time of every stage, the triangles per cell, the
//! intersecting pairs and the ten estimators with their mean and min.
//!
//!     cargo run --release --example stem_bench -- IMAGE [key=value ...]
//!
//! Keys are the C API's `stem_*` option keys without the prefix, e.g. `weight_image=0`,
//! `iterations=10`, `edge_length=1.5`; several runs are separated by `--`.

use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, reconstruct};
use dracostem::image::{LoadOptions, load};
use dracostem::mesh::TissueMesh;
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::progress::Progress;
use dracostem::quality::{
    Estimator, ImageReference, QualityOptions, compute_intrinsic, compute_with_reference,
};
use dracostem::stem::{StemImage, StemOptions, enhance_observed};
use std::time::Instant;

fn set(options: &mut StemOptions, key: &str, value: &str) {
    let f = || value.parse::<f64>().expect("a number");
    let n = || value.parse::<usize>().expect("a count");
    let w = &mut options.optimize.weights;
    match key {
        "edge_length" => options.edge_length = Some(f()),
        "triangles_per_cell" => options.triangles_per_cell = f(),
        "split" => options.split = value == "true",
        "remesh_iterations" => options.remesh_iterations = n(),
        "project_surface" => options.project_surface = value == "true",
        "iterations" => options.optimize.iterations = n(),
        "attach_every" => options.optimize.attach_every = n(),
        "sigma" => options.optimize.sigma = f(),
        "attach_max_distance" => options.optimize.attach_max_distance = f(),
        "attach_ray_distance" => options.optimize.attach_ray_distance = f(),
        "project_ray_distance" => options.project_ray_distance = f(),
        "weight_taubin" => w.taubin = f(),
        "weight_laplacian" => w.laplacian = f(),
        "weight_planarization" => w.planarization = f(),
        "weight_epidermis_planarization" => w.epidermis_planarization = f(),
        "weight_convexity" => w.convexity = f(),
        "weight_regularization" => w.regularization = f(),
        "weight_image" => w.image = f(),
        "flip_passes" => options.flip_passes = n(),
        "smoothing_iterations" => options.smoothing_iterations = n(),
        "polish_iterations" => options.polish_iterations = n(),
        "untangle_rounds" => options.untangle_rounds = n(),
        "untangle_reach" => options.untangle_reach = f(),
        "untangle_free_corners" => options.untangle_free_corners = value == "true",
        "require_embedded" => options.require_embedded = value == "true",
        _ => panic!("unknown key {key}"),
    }
}

fn scores(
    label: &str,
    mesh: &TissueMesh,
    volume: &dracostem::image::LabelVolume,
    reference: ImageReference,
) {
    let q = compute_with_reference(mesh, volume, reference, &QualityOptions::default()).unwrap();
    let cells = mesh.topology().cell_labels.len();
    print!("{label:>12} |");
    for e in Estimator::TEN {
        print!(" {:.3}", q.get(e).unwrap_or(f64::NAN));
    }
    println!(
        " | mean {:.3} min {:.3} | vol.err {:.3} 4-adj {:.3} | {} cells, {:.1} tri/cell, {} crossings",
        q.mean,
        q.min,
        q.get(Estimator::CellVolumeError).unwrap_or(f64::NAN),
        q.get(Estimator::Cell4Adjacency).unwrap_or(f64::NAN),
        cells,
        mesh.triangles.len() as f64 / cells.max(1) as f64,
        crossing_triangle_pairs(mesh).len()
    );
    if std::env::var_os("STEM_BENCH_CELLS").is_some() {
        per_cell_accuracy(&q, mesh, reference.cells);
    }
}

/// Quantiles of the per-cell image accuracy, for outer cells (touching the exterior) and
/// inner ones (STEM_BENCH_CELLS=1): is the image error at the surface or everywhere?
fn per_cell_accuracy(
    q: &dracostem::quality::Quality,
    mesh: &TissueMesh,
    cells: &[dracostem::analysis::CellStats],
) {
    let Some(acc) = q.cell_values(Estimator::ImageAccuracy) else {
        return;
    };
    let mut outer = std::collections::BTreeSet::new();
    for pair in &mesh.triangle_cells {
        if pair.contains(&mesh.exterior) {
            outer.extend(pair.iter().copied().filter(|&l| l != mesh.exterior));
        }
    }
    let by_label: std::collections::BTreeMap<u32, &dracostem::analysis::CellStats> =
        cells.iter().map(|c| (c.label, c)).collect();
    let volume_of = |l: u32| by_label.get(&l).map_or(0.0, |c| c.volume);
    let margin = |l: u32| by_label.get(&l).is_some_and(|c| c.at_margin);
    let class = |l: u32| match (margin(l), outer.contains(&l)) {
        (true, _) => "cut by the box",
        (false, true) => "outer",
        (false, false) => "inner",
    };
    let mut worst: Vec<(f64, u32)> = acc
        .labels
        .iter()
        .zip(&acc.values)
        .map(|(l, a)| (*a, *l))
        .collect();
    let loss_of = |&(a, l): &(f64, u32)| (1.0 - a) * volume_of(l);
    worst.sort_by(|a, b| loss_of(b).total_cmp(&loss_of(a)));
    let mut mesh_volume = std::collections::BTreeMap::<u32, f64>::new();
    for (t, pair) in mesh.triangles.iter().zip(&mesh.triangle_cells) {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
        let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        *mesh_volume.entry(pair[0]).or_default() += det / 6.0;
        *mesh_volume.entry(pair[1]).or_default() -= det / 6.0;
    }
    for &(a, l) in worst.iter().take(12) {
        let c = by_label[&l];
        print!("      mesh volume {:.0} µm³;", mesh_volume[&l].abs());
        let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
        for (t, pair) in mesh.triangles.iter().zip(&mesh.triangle_cells) {
            if pair.contains(&l) {
                for &v in t {
                    for k in 0..3 {
                        lo[k] = lo[k].min(mesh.vertices[v as usize][k]);
                        hi[k] = hi[k].max(mesh.vertices[v as usize][k]);
                    }
                }
            }
        }
        println!(
            "      cell {l} ({}): accuracy {a:.3}, {:.0} µm³ at {:.1?}; mesh box {:.1?}..{:.1?}",
            class(l),
            c.volume,
            c.barycenter,
            lo,
            hi
        );
    }
    let total: f64 = acc.labels.iter().map(|&l| volume_of(l)).sum();
    for name in ["cut by the box", "outer", "inner"] {
        let (mut loss, mut vol) = (0.0, 0.0);
        for (l, a) in acc.labels.iter().zip(&acc.values) {
            if class(*l) == name {
                loss += (1.0 - a) * volume_of(*l);
                vol += volume_of(*l);
            }
        }
        println!(
            "    {name}: {:.1} % of the volume, volume-weighted accuracy {:.3}, {:.3} of the global loss",
            100.0 * vol / total,
            1.0 - loss / vol.max(1e-12),
            loss / total
        );
    }
    for name in ["cut by the box", "outer", "inner"] {
        let mut sorted: Vec<f64> = acc
            .labels
            .iter()
            .zip(&acc.values)
            .filter(|(l, _)| class(**l) == name)
            .map(|(_, a)| *a)
            .collect();
        if sorted.is_empty() {
            continue;
        }
        sorted.sort_by(f64::total_cmp);
        let at = |f: f64| sorted[((sorted.len() - 1) as f64 * f) as usize];
        println!(
            "    {name} cells ({}): image accuracy min {:.3} p10 {:.3} p25 {:.3} median {:.3} p75 {:.3} mean {:.3}",
            sorted.len(),
            at(0.0),
            at(0.1),
            at(0.25),
            at(0.5),
            at(0.75),
            sorted.iter().sum::<f64>() / sorted.len() as f64
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .expect("usage: stem_bench IMAGE [key=value ...] [-- ...]");
    let t = Instant::now();
    let volume = load(path, &LoadOptions::default()).unwrap();
    let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none()).unwrap();
    println!("load + analysis {:.2} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    // STEM_BENCH_MESH=FILE.ply: start from that mesh instead of DRACO-Star's.
    let draco = match std::env::var_os("STEM_BENCH_MESH") {
        Some(file) => dracostem::io::read(std::path::Path::new(&file)).unwrap(),
        None => {
            reconstruct(
                DracoInput::new(&volume, &adjacency),
                &DracoOptions::default(),
                &Progress::none(),
            )
            .unwrap()
            .mesh
        }
    };
    println!("DRACO-Star {:.2} s", t.elapsed().as_secs_f64());
    let reference = ImageReference {
        cells: &adjacency.cells,
        corners: &adjacency.corners,
    };
    print!("{:>12} |", "estimators");
    for e in Estimator::TEN {
        print!(" {}", &e.key()[..5]);
    }
    println!();
    scores("DRACO-Star", &draco, &volume, reference);
    let runs: Vec<&[String]> = args[1..].split(|a| a == "--").collect();
    for run in runs {
        let mut options = StemOptions::default();
        for kv in run {
            let (k, v) = kv.split_once('=').expect("key=value");
            set(&mut options, k, v);
        }
        let image = StemImage {
            volume: &volume,
            corners: &adjacency.corners,
        };
        let mut observe = |stage: &str, m: &TissueMesh| {
            let q = compute_intrinsic(m, &QualityOptions::default()).unwrap();
            let get = |e| q.get(e).unwrap_or(f64::NAN);
            println!(
                "  after {stage:>14}: {} triangles, {} crossings, eccentricity {:.3}, valence {:.3}, area deviation {:.3}",
                m.triangles.len(),
                crossing_triangle_pairs(m).len(),
                get(Estimator::TriangleEccentricity),
                get(Estimator::VertexValence),
                get(Estimator::TriangleAreaDeviation),
            );
            // STEM_BENCH_STAGES=DIR: each stage's mesh written to DIR/STAGE.ply, and its
            // image accuracy printed.
            if let Some(dir) = std::env::var_os("STEM_BENCH_STAGES") {
                let q = compute_with_reference(m, &volume, reference, &QualityOptions::default())
                    .unwrap();
                println!(
                    "  {stage:>20}: image accuracy {:.3}",
                    q.get(Estimator::ImageAccuracy).unwrap_or(f64::NAN)
                );
                let path =
                    std::path::Path::new(&dir).join(format!("{}.ply", stage.replace(' ', "_")));
                dracostem::io::write(m, &path, dracostem::io::Format::Ply).unwrap();
            }
        };
        let (mesh, r) = match enhance_observed(
            &draco,
            Some(image),
            &options,
            &Progress::none(),
            &mut observe,
        ) {
            Ok(x) => x,
            Err(e) => {
                println!("STEM {run:?} failed: {}", e.message);
                continue;
            }
        };
        println!(
            "STEM {:?}: L {:.3} µm | untangle {:.3}+{:.3} s ({} -> {}), split {:.3} s, remesh {:.3} s ({} splits, {} collapses, {} flips), attach {:.3} s ({} samples), project {:.3} s, optimize {:.3} s (forces/guard/flips {:.2?}; {} passes, {} rounds, {} shortened, {} undone, {} flips), polish {:.3} s, total {:.3} s",
            run,
            r.edge_length,
            r.untangle_input.seconds,
            r.untangle.seconds,
            r.input_crossings,
            r.crossing_triangle_pairs,
            r.split.1,
            r.remesh.seconds,
            r.remesh.splits,
            r.remesh.collapses,
            r.remesh.flips,
            r.attach.1,
            r.attach.0,
            r.project.1,
            r.optimize.seconds,
            r.optimize.stage_seconds,
            r.optimize.passes,
            r.optimize.guard.rounds,
            r.optimize.guard.shortened,
            r.optimize.guard.rejected,
            r.optimize.flips,
            r.polish.seconds,
            r.seconds
        );
        scores("DRACO-STEM", &mesh, &volume, reference);
        if let Some(out) = std::env::var_os("STEM_BENCH_OUT") {
            dracostem::io::write(
                &mesh,
                std::path::Path::new(&out),
                dracostem::io::Format::Ply,
            )
            .unwrap();
        }
    }
}
