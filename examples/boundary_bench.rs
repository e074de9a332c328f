//! Benchmark of STEM's image-attachment index (`stem::image_target::ImageBoundary`) on a
//! real image (default: p194-t2).
//!
//! `cargo run --release --example boundary_bench [IMAGE] [--repeat N] [--queries N]
//!  [--bin B] [--radius UM] [--mode nearest|mean|fit] [--iterations K] [--max-distance UM]`
//!
//! Prints the build time (best of N), the index's figures and memory, the peak RSS, the
//! query rate of a realistic load run from a rayon parallel map — wall queries at points
//! jittered by ±1 µm (uniform per axis) around random samples of random label pairs, and,
//! around every image corner (jittered the same way), the wall queries of its 6 pairs,
//! the junction queries of its 4 triples and a surface query when the background is one
//! of its labels — and the accuracy of the targets: their distance to the exact voxel
//! staircase of their pair (measured on the image, not the index), then on synthetic
//! shapes with a known surface (an oblique plane, a sphere) the error of each smoothing
//! mode against the true surface.

use std::time::Instant;

use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::image::{LabelData, LabelVolume, LoadOptions, load};
use dracostem::progress::Progress;
use dracostem::rng::Rng;
use dracostem::stem::image_target::{BoundaryOptions, ImageBoundary, Smoothing};
use rayon::prelude::*;

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let data_dir = std::env::var("DRACOSTEM_DATA")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data").into());
    let path = match args.first() {
        Some(a) if !a.starts_with("--") => a.clone(),
        _ => format!("{data_dir}/vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz"),
    };
    let repeat: usize = arg(&args, "--repeat").unwrap_or(3);
    let n_random: usize = arg(&args, "--queries").unwrap_or(1_400_000);
    let max_distance: f64 = arg(&args, "--max-distance").unwrap_or(3.0);
    let mut options = BoundaryOptions::default();
    if let Some(b) = arg(&args, "--bin") {
        options.bin_voxels = b;
    }
    if let Some(r) = arg::<f64>(&args, "--radius") {
        options.smoothing_radius = Some(r);
    }
    if let Some(k) = arg(&args, "--iterations") {
        options.fit_iterations = k;
    }
    if let Some(m) = arg::<String>(&args, "--mode") {
        options.smoothing = parse_mode(&m).ok_or("--mode nearest|mean|fit")?;
    }

    if args.iter().any(|a| a == "--synthetic-only") {
        synthetic_accuracy(&options);
        return Ok(());
    }
    println!("image: {path}");
    println!("threads: {}", rayon::current_num_threads());
    let volume = load(&path, &LoadOptions::default())?;
    let [nx, ny, nz] = volume.shape();
    println!(
        "shape {nx}x{ny}x{nz} ({:.1} M voxels, {} bytes/sample), voxel {:?} µm",
        volume.len() as f64 / 1e6,
        volume.data().bytes_per_sample(),
        volume.voxel_size()
    );
    println!("options: {options:?}, max_distance {max_distance} µm");
    let rss_before = peak_rss_kb();

    let mut best = f64::INFINITY;
    let mut boundary = None;
    for run in 0..repeat.max(1) {
        let cpu0 = cpu_seconds();
        let b = ImageBoundary::build(&volume, &options);
        let s = b.stats();
        println!(
            "build {run}: {:.3} s wall, {:.2} s CPU",
            s.build_seconds,
            cpu_seconds() - cpu0
        );
        best = best.min(s.build_seconds);
        boundary = Some(b);
    }
    let boundary = boundary.ok_or("no build")?;
    let s = boundary.stats();
    println!("best build: {best:.3} s");
    println!(
        "faces {} (surface {}), junction samples {}, pairs {}, triples {}, bins {}",
        s.faces, s.surface_faces, s.junction_samples, s.pairs, s.triples, s.bins
    );
    println!(
        "index memory: {:.1} MB ({:.2} bytes per sample); peak RSS {} kB -> {} kB",
        s.bytes as f64 / 1e6,
        s.bytes as f64 / (s.faces + s.surface_faces + s.junction_samples).max(1) as f64,
        rss_before,
        peak_rss_kb()
    );
    println!("smoothing radius {:.3} µm", boundary.smoothing_radius());

    // ---- query load ----
    let adjacency = analyze(
        &volume,
        &AnalysisOptions {
            components: false,
            ..AnalysisOptions::default()
        },
        &Progress::none(),
    )?;
    let bg = volume.background();
    let mut rng = Rng::new(2017);
    let pairs: Vec<[u32; 2]> = boundary.pairs().collect();
    let mut per_pair = vec![0usize; pairs.len()];
    for _ in 0..n_random {
        per_pair[rng.below(pairs.len() as u64) as usize] += 1;
    }
    let jitter = |rng: &mut Rng, p: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|a| p[a] + rng.uniform(-1.0, 1.0))
    };
    let mut wall_queries: Vec<([u32; 2], [f64; 3])> = Vec::with_capacity(n_random);
    for (pair, &n) in pairs.iter().zip(&per_pair) {
        if n == 0 {
            continue;
        }
        let samples = boundary.wall_samples(*pair);
        for _ in 0..n {
            let p = samples[rng.below(samples.len() as u64) as usize];
            wall_queries.push((*pair, jitter(&mut rng, p)));
        }
    }
    let mut junction_queries: Vec<([u32; 3], [f64; 3])> = Vec::new();
    let mut surface_queries: Vec<[f64; 3]> = Vec::new();
    for c in &adjacency.corners {
        let x = jitter(&mut rng, c.position);
        let l = c.labels;
        for (a, b) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
            wall_queries.push(([l[a], l[b]], x));
        }
        for skip in 0..4 {
            let t: Vec<u32> = (0..4).filter(|&i| i != skip).map(|i| l[i]).collect();
            junction_queries.push(([t[0], t[1], t[2]], x));
        }
        if l.contains(&bg) {
            surface_queries.push(x);
        }
    }
    // Shuffle so that consecutive queries are unrelated (as a mesh's vertex order may be).
    for i in (1..if std::env::var("NOSHUF").is_ok() {
        0
    } else {
        wall_queries.len()
    })
        .rev()
    {
        let j = rng.below(i as u64 + 1) as usize;
        wall_queries.swap(i, j);
    }
    println!(
        "queries: {} wall ({} around corners), {} junction, {} surface",
        wall_queries.len(),
        6 * adjacency.corners.len(),
        junction_queries.len(),
        surface_queries.len()
    );

    if let Some(n) = arg::<usize>(&args, "--hot") {
        // The same n queries over and over (cache-hot): compute cost only.
        let few = &wall_queries[..n.min(wall_queries.len())];
        let t = Instant::now();
        let cpu0 = cpu_seconds();
        let mut found = 0usize;
        let passes = arg::<usize>(&args, "--hot-total").unwrap_or(1_400_000) / few.len().max(1);
        for _ in 0..passes {
            found += few
                .iter()
                .filter(|&&(p, x)| boundary.wall_target(p, x, max_distance).is_some())
                .count();
        }
        let per = t.elapsed().as_secs_f64() / (passes * few.len()) as f64;
        let cpu = (cpu_seconds() - cpu0) / (passes * few.len()) as f64;
        println!(
            "hot: {:.3} µs wall, {:.3} µs CPU per query ({found} found)",
            per * 1e6,
            cpu * 1e6
        );
        if args.iter().any(|a| a == "--hot-only") {
            return Ok(());
        }
    }
    let mut wall_targets = Vec::new();
    let mut best_wall = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let query_repeat: usize = arg(&args, "--query-repeat").unwrap_or(repeat);
    for _ in 0..query_repeat.max(1) {
        let t = Instant::now();
        let cpu0 = cpu_seconds();
        wall_targets = wall_queries
            .par_iter()
            .map(|&(p, x)| boundary.wall_target(p, x, max_distance))
            .collect::<Vec<_>>();
        best_wall = best_wall.min(t.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_seconds() - cpu0);
    }
    let t = Instant::now();
    let junction_targets: Vec<_> = junction_queries
        .par_iter()
        .map(|&(p, x)| boundary.junction_target(p, x, max_distance))
        .collect();
    let t_junction = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let surface_targets: Vec<_> = surface_queries
        .par_iter()
        .map(|&x| boundary.surface_target(x, max_distance))
        .collect();
    let t_surface = t.elapsed().as_secs_f64();
    let rate = wall_queries.len() as f64 / best_wall;
    println!(
        "wall_target: {:.3} s wall, {:.2} s CPU for {} queries = {:.2} M/s ({:.3} s per 1.5 M); {} None",
        best_wall,
        best_cpu,
        wall_queries.len(),
        rate / 1e6,
        1.5e6 / rate,
        wall_targets.iter().filter(|t| t.is_none()).count()
    );
    println!(
        "junction_target: {:.3} s for {} = {:.2} M/s, {} None; surface_target: {:.3} s for {} = {:.2} M/s, {} None",
        t_junction,
        junction_queries.len(),
        junction_queries.len() as f64 / t_junction / 1e6,
        junction_targets.iter().filter(|t| t.is_none()).count(),
        t_surface,
        surface_queries.len(),
        surface_queries.len() as f64 / t_surface / 1e6,
        surface_targets.iter().filter(|t| t.is_none()).count()
    );

    if args.iter().any(|a| a == "--speed-only") {
        return Ok(());
    }
    // ---- accuracy against the image's staircase ----
    let step = (wall_queries.len() / 200_000).max(1);
    let distances: Vec<f64> = (0..wall_queries.len())
        .into_par_iter()
        .step_by(step)
        .filter_map(|i| {
            let t = wall_targets[i]?;
            staircase_distance(&volume, wall_queries[i].0, t)
        })
        .collect();
    let vmax = volume.voxel_size().iter().copied().fold(0.0, f64::max);
    print_distribution("wall target to the pair's staircase", &distances, vmax);
    let moved: Vec<f64> = (0..wall_queries.len())
        .step_by(step)
        .filter_map(|i| wall_targets[i].map(|t| norm(sub(t, wall_queries[i].1))))
        .collect();
    print_distribution("query to its wall target", &moved, vmax);

    // ---- accuracy against a known surface ----
    synthetic_accuracy(&options);
    Ok(())
}

fn parse_mode(m: &str) -> Option<Smoothing> {
    match m {
        "nearest" => Some(Smoothing::Nearest),
        "mean" => Some(Smoothing::Mean),
        "fit" => Some(Smoothing::Fit),
        _ => None,
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Distance from `t` to the union of the voxel-face squares between the two labels of
/// `pair`, looked for among the voxels within 3 voxels of `t` (None if none there).
fn staircase_distance(volume: &LabelVolume, pair: [u32; 2], t: [f64; 3]) -> Option<f64> {
    let vs = volume.voxel_size();
    let shape = volume.shape();
    let c: [i64; 3] = std::array::from_fn(|a| (t[a] / vs[a]).round() as i64);
    let range = |a: usize| {
        let lo = (c[a] - 3).max(0);
        let hi = (c[a] + 3).min(shape[a] as i64 - 1);
        lo..=hi
    };
    let mut best = f64::INFINITY;
    for k in range(2) {
        for j in range(1) {
            for i in range(0) {
                let p = [i as usize, j as usize, k as usize];
                let l = volume.label(p[0], p[1], p[2]);
                if l != pair[0] && l != pair[1] {
                    continue;
                }
                for axis in 0..3 {
                    let mut q = p;
                    q[axis] += 1;
                    if q[axis] >= shape[axis] {
                        continue;
                    }
                    let m = volume.label(q[0], q[1], q[2]);
                    if m == l || (m != pair[0] && m != pair[1]) {
                        continue;
                    }
                    let mut d2 = 0.0;
                    for a in 0..3 {
                        let centre = (p[a] + q[a]) as f64 * vs[a] / 2.0;
                        let d = if a == axis {
                            (t[a] - centre).abs()
                        } else {
                            ((t[a] - centre).abs() - vs[a] / 2.0).max(0.0)
                        };
                        d2 += d * d;
                    }
                    best = best.min(d2);
                }
            }
        }
    }
    best.is_finite().then(|| best.sqrt())
}

fn print_distribution(what: &str, values: &[f64], voxel: f64) {
    if values.is_empty() {
        println!("{what}: no value");
        return;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let q = |f: f64| v[((v.len() - 1) as f64 * f) as usize];
    println!(
        "{what} ({} targets): mean {:.4} µm ({:.3} voxel), median {:.4}, p95 {:.4}, p99 {:.4}, max {:.4} µm",
        v.len(),
        mean,
        mean / voxel,
        q(0.5),
        q(0.95),
        q(0.99),
        q(1.0)
    );
}

/// A u16 volume with label `f(position)`.
fn synthetic(shape: [usize; 3], v: f64, f: impl Fn([f64; 3]) -> u16 + Sync) -> LabelVolume {
    let [nx, ny, nz] = shape;
    let data: Vec<u16> = (0..nx * ny * nz)
        .into_par_iter()
        .map(|n| {
            let (i, j, k) = (n % nx, n / nx % ny, n / (nx * ny));
            f([i as f64 * v, j as f64 * v, k as f64 * v])
        })
        .collect();
    LabelVolume::new(shape, [v; 3], 1, LabelData::U16(data)).expect("valid volume")
}

/// Error of each smoothing mode against a known surface: an oblique plane between two
/// cells and a sphere cell in the background, queries within 1 µm of the surface.
fn synthetic_accuracy(base: &BoundaryOptions) {
    let v = 0.2;
    let n = {
        let n = [0.8, 0.5, 0.33];
        let l = norm(n);
        n.map(|x| x / l)
    };
    let c = 11.0;
    let plane = synthetic([100, 100, 100], v, |p| if dot(p, n) < c { 2 } else { 3 });
    let centre = [10.03, 9.97, 10.11];
    let radius = 6.0;
    let sphere = synthetic([100, 100, 100], v, |p| {
        if norm(sub(p, centre)) <= radius { 2 } else { 1 }
    });
    println!(
        "synthetic surfaces, voxel {v} µm: oblique plane, sphere of radius {radius} µm (error: signed distance of the target to the true surface)"
    );
    for mode in [Smoothing::Nearest, Smoothing::Mean, Smoothing::Fit] {
        let options = BoundaryOptions {
            smoothing: mode,
            ..*base
        };
        let ip = ImageBoundary::build(&plane, &options);
        let is = ImageBoundary::build(&sphere, &options);
        let mut rng = Rng::new(3);
        // Errors of queries within 1 voxel of the surface, and of all (within 1 µm).
        let mut plane_err = [Vec::new(), Vec::new()];
        let mut sphere_err = [Vec::new(), Vec::new()];
        for _ in 0..40_000 {
            let mut x = [
                rng.uniform(6.0, 14.0),
                rng.uniform(6.0, 14.0),
                rng.uniform(6.0, 14.0),
            ];
            let offset = rng.uniform(-1.0, 1.0);
            let h = dot(x, n) - c - offset;
            x = std::array::from_fn(|a| x[a] - h * n[a]);
            if let Some(t) = ip.wall_target([2, 3], x, 3.0) {
                let e = dot(t, n) - c;
                plane_err[1].push(e);
                if offset.abs() <= v {
                    plane_err[0].push(e);
                }
            }
            let d = [rng.normal(), rng.normal(), rng.normal()];
            let l = norm(d);
            let offset = rng.uniform(-1.0, 1.0);
            let x: [f64; 3] = std::array::from_fn(|a| centre[a] + d[a] / l * (radius + offset));
            if let Some(t) = is.surface_target(x, 3.0) {
                let e = norm(sub(t, centre)) - radius;
                sphere_err[1].push(e);
                if offset.abs() <= v {
                    sphere_err[0].push(e);
                }
            }
        }
        let summary = |e: &[f64]| {
            let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
            let max = e.iter().map(|x| x.abs()).fold(0.0, f64::max);
            format!("rms {:.3} max {:.3}", rms / v, max / v)
        };
        println!(
            "  {mode:?} (errors in voxels; near = query within 1 voxel, all = within 1 µm): plane near {}, all {}; sphere near {}, all {}",
            summary(&plane_err[0]),
            summary(&plane_err[1]),
            summary(&sphere_err[0]),
            summary(&sphere_err[1])
        );
    }
}

/// User + system CPU seconds of this process (all threads), from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after_name = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    let ticks: f64 = [11, 12]
        .iter()
        .filter_map(|&i| fields.get(i).and_then(|f| f.parse::<f64>().ok()))
        .sum();
    ticks / 100.0
}

fn peak_rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM")).and_then(|l| {
                l["VmHWM:".len()..]
                    .trim()
                    .trim_end_matches("kB")
                    .trim()
                    .parse()
                    .ok()
            })
        })
        .unwrap_or(0)
}
