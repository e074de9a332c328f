//! Measures how fast `image::load` reads a label image, against `gzip -dc FILE >/dev/null`,
//! and prints the peak resident memory (VmHWM).
//!
//! `cargo run --release --example load_bench -- [FILE]` (default: p194-t2 from
//! `$DRACOSTEM_DATA`, or `../shared/data`).

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Instant;

use dracostem::image::{LoadOptions, load};

fn default_file() -> PathBuf {
    let data = std::env::var("DRACOSTEM_DATA")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data").to_string());
    PathBuf::from(data).join("vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz")
}

fn peak_memory_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(default_file);
    let runs = 3;
    let mut best = f64::INFINITY;
    for _ in 0..runs {
        let start = Instant::now();
        let volume = match load(&path, &LoadOptions::default()) {
            Ok(v) => v,
            Err(e) => {
                eprintln!("load failed: {e}");
                std::process::exit(1);
            }
        };
        best = best.min(start.elapsed().as_secs_f64());
        std::hint::black_box(&volume);
        println!(
            "shape {:?}, {} bytes/sample, voxel {:?}",
            volume.shape(),
            volume.data().bytes_per_sample(),
            volume.voxel_size()
        );
    }
    println!("image::load: best of {runs}: {best:.3} s");
    let mut gunzip = f64::INFINITY;
    for _ in 0..runs {
        let start = Instant::now();
        let status = Command::new("gzip")
            .arg("-dc")
            .arg(&path)
            .stdout(Stdio::null())
            .status();
        match status {
            Ok(s) if s.success() => gunzip = gunzip.min(start.elapsed().as_secs_f64()),
            _ => {
                println!("gzip -dc failed or is not a gzip file; no comparison");
                break;
            }
        }
    }
    if gunzip.is_finite() {
        println!("gzip -dc FILE >/dev/null: best of {runs}: {gunzip:.3} s");
    }
    match peak_memory_kib() {
        Some(kib) => println!(
            "peak resident memory (VmHWM): {:.1} MiB",
            kib as f64 / 1024.0
        ),
        None => println!("peak resident memory unavailable"),
    }
}
