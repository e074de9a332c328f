//! Benchmark of the voxel pass on a real image (default: p194-t2, 126 M voxels).
//!
//! `cargo run --release --example analysis_bench [IMAGE] [--repeat N]`
//! Prints load, scan/merge/components seconds, the counts, peak RSS (VmHWM) and, for
//! comparison, the time of `gzip -dc IMAGE > /dev/null`.

use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::image::{LoadOptions, load};
use dracostem::progress::Progress;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let data_dir = std::env::var("DRACOSTEM_DATA")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data").into());
    let path = args
        .iter()
        .find(|a| !a.starts_with("--") && a.parse::<usize>().is_err())
        .cloned()
        .unwrap_or_else(|| {
            format!("{data_dir}/vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz")
        });
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .and_then(|i| args.get(i + 1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(3usize);

    println!("image: {path}");
    println!("threads: {}", rayon::current_num_threads());
    let start = Instant::now();
    let volume = load(&path, &LoadOptions::default())?;
    println!("load: {:.3} s", start.elapsed().as_secs_f64());
    let [nx, ny, nz] = volume.shape();
    println!(
        "shape: {nx}x{ny}x{nz} ({} M voxels, {} bytes/sample)",
        volume.len() / 1_000_000,
        volume.data().bytes_per_sample()
    );

    let mut best = f64::INFINITY;
    let mut result = None;
    for run in 0..repeat.max(1) {
        let start = Instant::now();
        let cpu0 = cpu_seconds();
        let a = analyze(&volume, &AnalysisOptions::default(), &Progress::none())?;
        let total = start.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - cpu0;
        let steps: Vec<String> = a
            .timings
            .iter()
            .map(|(n, t)| format!("{n} {t:.3}"))
            .collect();
        println!(
            "run {run}: total {total:.3} s wall, {cpu:.2} s CPU ({})",
            steps.join(", ")
        );
        best = best.min(total);
        result = Some(a);
    }
    let a = result.ok_or("no run")?;
    // CPU time of the pass without the component step (wall time is unreliable on a
    // shared machine).
    let no_components = AnalysisOptions {
        components: false,
        ..AnalysisOptions::default()
    };
    let cpu0 = cpu_seconds();
    for _ in 0..repeat.max(1) {
        analyze(&volume, &no_components, &Progress::none())?;
    }
    let cpu_pass = (cpu_seconds() - cpu0) / repeat.max(1) as f64;
    println!("CPU per run without components: {cpu_pass:.2} s");
    let scan_merge = a.timing("scan").unwrap_or(0.0) + a.timing("merge").unwrap_or(0.0);
    println!("analysis (cells, walls, cubes, layers) last run: {scan_merge:.3} s");
    println!(
        "components last run: {:.3} s",
        a.timing("components").unwrap_or(0.0)
    );
    println!("best total: {best:.3} s");
    println!(
        "cells {}, adjacent pairs {} ({} cell-cell), junctions {}, corners {}",
        a.cells.len(),
        a.adjacent_pair_count(),
        a.cell_pairs().len(),
        a.junctions.len(),
        a.corners.len()
    );
    println!(
        "L1 {}, L2 {}, margin cells {}, border cells {}",
        a.l1_cells().len(),
        a.l2_cells().len(),
        a.margin_cells().len(),
        a.border_labels.len()
    );
    println!(
        "multi-component labels {:?}, cell components {}, background components {}",
        a.multi_component_labels,
        a.cell_component_count(),
        a.background_components
    );
    println!("cubes by label count: {:?}", &a.cube_label_counts[1..]);
    println!("peak RSS (VmHWM): {}", peak_rss());

    let start = Instant::now();
    let status = std::process::Command::new("sh")
        .arg("-c")
        .arg("gzip -dc \"$0\" > /dev/null")
        .arg(&path)
        .status()?;
    println!(
        "gzip -dc: {:.3} s ({status})",
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// User + system CPU seconds of this process (all threads), from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after_name = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    // Fields 14 and 15 of stat (utime, stime) are at 11 and 12 after the name.
    let ticks: f64 = [11, 12]
        .iter()
        .filter_map(|&i| fields.get(i).and_then(|f| f.parse::<f64>().ok()))
        .sum();
    ticks / 100.0
}

fn peak_rss() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(|l| l["VmHWM:".len()..].trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}
