//! Remeshes a tissue mesh (PLY) to the edge length that gives about 150 triangles per cell
//! (`stem::remesh::target_edge_length`, each wall counted once) and prints the timings,
//! triangles per cell, the intrinsic estimators this step affects (triangle eccentricity,
//! vertex valence, triangle area deviation), the exact crossing pairs before and after,
//! and the same for the 1→4 split and a flip pass; writes the remeshed mesh.
//!
//! `cargo run --release --example remesh_bench -- IN.ply [OUT.ply] [--per-cell N]
//!  [--iterations N] [--threads N] [--length L] [--bare]`
//!
//! `--bare`: the remeshing only (no estimators, crossings, split or flip pass), for
//! profiling.

use std::path::PathBuf;
use std::time::Instant;

use dracostem::mesh::TissueMesh;
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::quality::{Estimator, QualityOptions, compute_intrinsic};
use dracostem::stem::flip::{FlipEnergy, flip_edges};
use dracostem::stem::remesh::{RemeshOptions, RemeshReport, remesh, target_edge_length};
use dracostem::stem::split::split_triangles;

struct Args {
    input: PathBuf,
    output: Option<PathBuf>,
    per_cell: f64,
    iterations: usize,
    threads: usize,
    length: Option<f64>,
    bare: bool,
}

fn args() -> Args {
    let mut a = Args {
        input: PathBuf::new(),
        output: None,
        per_cell: 150.0,
        iterations: 5,
        threads: 2,
        length: None,
        bare: false,
    };
    let mut it = std::env::args().skip(1);
    let mut positional = Vec::new();
    while let Some(s) = it.next() {
        let mut value = || it.next().expect("option value");
        match s.as_str() {
            "--per-cell" => a.per_cell = value().parse().expect("number"),
            "--iterations" => a.iterations = value().parse().expect("number"),
            "--threads" => a.threads = value().parse().expect("number"),
            "--length" => a.length = Some(value().parse().expect("number")),
            "--bare" => a.bare = true,
            _ => positional.push(PathBuf::from(s)),
        }
    }
    a.input = positional
        .first()
        .cloned()
        .expect("usage: remesh_bench IN.ply [OUT.ply]");
    a.output = positional.get(1).cloned();
    a
}

fn line(name: &str, mesh: &TissueMesh) -> dracostem::Result<()> {
    let q = compute_intrinsic(mesh, &QualityOptions::default())?;
    let cells = q.cells.max(1) as f64;
    let get = |e| q.get(e).unwrap_or(f64::NAN);
    let (min_angle, below_20) = angles(mesh);
    let t = Instant::now();
    let crossings = crossing_triangle_pairs(mesh).len();
    println!(
        "{name:<10} triangles {:>7}  per cell {:>6.1} (each wall once; {:>6.1} per cell surface)  \
         eccentricity {:.3}  valence {:.3}  area deviation {:.3}  min angle {min_angle:.1}° ({below_20:.2} % below 20°)  crossings {crossings} ({:.2} s)",
        mesh.triangles.len(),
        mesh.triangles.len() as f64 / cells,
        cell_surface_triangles(mesh) / cells,
        get(Estimator::TriangleEccentricity),
        get(Estimator::VertexValence),
        get(Estimator::TriangleAreaDeviation),
        t.elapsed().as_secs_f64(),
    );
    Ok(())
}

/// The smallest triangle angle (degrees) and the percentage of triangles with an angle
/// below 20°.
fn angles(mesh: &TissueMesh) -> (f64, f64) {
    let mut min = 180.0f64;
    let mut below = 0usize;
    for t in 0..mesh.triangles.len() {
        let p = mesh.triangle_points(t);
        let mut smallest = 180.0f64;
        for k in 0..3 {
            let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
            let cr = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let s = (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
            smallest = smallest.min(s.atan2(dot).to_degrees());
        }
        min = min.min(smallest);
        below += usize::from(smallest < 20.0);
    }
    (
        min,
        100.0 * below as f64 / mesh.triangles.len().max(1) as f64,
    )
}

/// Signed volume of every cell (ascending labels), by the divergence theorem.
fn cell_volumes(mesh: &TissueMesh) -> std::collections::BTreeMap<u32, f64> {
    let mut out = std::collections::BTreeMap::new();
    let o = mesh.vertices.first().copied().unwrap_or([0.0; 3]);
    for (t, &[a, b]) in mesh.triangle_cells.iter().enumerate() {
        let [p, q, r] = mesh
            .triangle_points(t)
            .map(|x| [x[0] - o[0], x[1] - o[1], x[2] - o[2]]);
        let v = (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
            + p[2] * (q[0] * r[1] - q[1] * r[0]))
            / 6.0;
        *out.entry(a).or_insert(0.0) += v;
        if b != mesh.exterior {
            *out.entry(b).or_insert(0.0) -= v;
        }
    }
    out
}

/// Mean and largest relative change of the cell volumes.
fn volume_change(before: &TissueMesh, after: &TissueMesh) -> (f64, f64) {
    let (a, b) = (cell_volumes(before), cell_volumes(after));
    let changes: Vec<f64> = a
        .iter()
        .map(|(c, v)| ((b.get(c).copied().unwrap_or(0.0) - v) / v).abs())
        .collect();
    let mean = changes.iter().sum::<f64>() / changes.len().max(1) as f64;
    (mean, changes.iter().copied().fold(0.0, f64::max))
}

/// Triangles counted once per cell they bound (an inner wall triangle twice).
fn cell_surface_triangles(mesh: &TissueMesh) -> f64 {
    mesh.triangle_cells
        .iter()
        .map(|c| if c[1] == mesh.exterior { 1.0 } else { 2.0 })
        .sum()
}

/// Process CPU seconds (all threads): a load-independent measure on a shared machine.
fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// The remeshing alone: its times and counts, and the output written.
/// The remeshing of `mesh` at edge length `l` with the asked iterations, and its CPU
/// seconds.
fn timed_remesh(
    a: &Args,
    mesh: &TissueMesh,
    l: f64,
) -> dracostem::Result<(TissueMesh, RemeshReport, f64)> {
    let options = RemeshOptions {
        iterations: a.iterations,
        ..RemeshOptions::new(l)
    };
    let cpu = cpu_seconds();
    let (out, report) = remesh(mesh, &[], &options)?;
    Ok((out, report, cpu_seconds() - cpu))
}

fn bare(a: &Args, mesh: &TissueMesh, l: f64) -> dracostem::Result<()> {
    let (out, report, cpu) = timed_remesh(a, mesh, l)?;
    println!(
        "remesh L {l:.3}: {:.3} s wall, {cpu:.3} s CPU (split {:.3}, collapse {:.3}, flip {:.3}, \
         smooth {:.3}); {} splits, {} collapses, {} flips, {} moves, {} refused; {} triangles",
        report.seconds,
        report.stage_seconds[0],
        report.stage_seconds[1],
        report.stage_seconds[2],
        report.stage_seconds[3],
        report.splits,
        report.collapses,
        report.flips,
        report.smoothing_moves,
        report.rejected,
        out.triangles.len()
    );
    if let Some(path) = &a.output {
        dracostem::io::write(&out, path, dracostem::io::Format::from_path(path)?)?;
    }
    Ok(())
}

fn main() -> dracostem::Result<()> {
    let a = args();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .expect("thread pool");
    pool.install(|| run(&a))
}

fn run(a: &Args) -> dracostem::Result<()> {
    let mesh = dracostem::io::read(&a.input)?;
    let l = a
        .length
        .unwrap_or_else(|| target_edge_length(&mesh, a.per_cell));
    if a.bare {
        return bare(a, &mesh, l);
    }
    println!(
        "{}: {} cells, target edge length {l:.3} µm ({} triangles per cell), {} threads",
        a.input.display(),
        mesh.topology().cell_labels.len(),
        a.per_cell,
        a.threads
    );
    line("input", &mesh)?;

    let t = Instant::now();
    let split = split_triangles(&mesh);
    let split_seconds = t.elapsed().as_secs_f64();
    line("split 1→4", &split)?;
    println!("           split: {split_seconds:.3} s");

    let (out, report, cpu) = timed_remesh(a, &mesh, l)?;
    line("remeshed", &out)?;
    println!(
        "           remesh: {:.3} s wall, {cpu:.3} s CPU (split {:.3}, collapse {:.3}, flip {:.3}, smooth {:.3}); \
         {} splits, {} collapses, {} flips, {} moves; refused {} ({} crossing, {} fold, {} rule)",
        report.seconds,
        report.stage_seconds[0],
        report.stage_seconds[1],
        report.stage_seconds[2],
        report.stage_seconds[3],
        report.splits,
        report.collapses,
        report.flips,
        report.smoothing_moves,
        report.rejected,
        report.rejected_crossing,
        report.rejected_fold,
        report.rejected_rule
    );

    let (mean, max) = volume_change(&mesh, &out);
    println!(
        "           cell volume change: mean {:.3} %, largest {:.3} %",
        100.0 * mean,
        100.0 * max
    );

    let mut flipped = out.clone();
    let f = flip_edges(&mut flipped, &[], &FlipEnergy::default(), 3);
    line("+ flips", &flipped)?;
    println!(
        "           flip_edges: {:.3} s, {} flips in {} passes, refused {} crossing, {} shape, {} fold",
        f.seconds, f.flips, f.passes, f.rejected_crossing, f.rejected_shape, f.rejected_fold
    );
    if let Some(path) = &a.output {
        dracostem::io::write(&out, path, dracostem::io::Format::from_path(path)?)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
