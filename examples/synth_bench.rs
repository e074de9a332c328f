//! Generates the synthetic tissue presets and prints their size and generation time.
//!
//! `cargo run --release --example synth_bench [-- SEED]`

use std::time::Instant;

use dracostem::image::synth::{SphereParams, SynthParams, dome_tissue, sphere_tissue};

/// User + system CPU seconds of this process so far (all threads), from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after_name = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // Fields 14 and 15 of the stat line (utime, stime) are at 11 and 12 after the name.
    (ticks(11) + ticks(12)) / 100.0
}

fn main() {
    let seed = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    for (name, params) in [
        (
            "default",
            SynthParams {
                seed,
                ..SynthParams::default()
            },
        ),
        ("hard", SynthParams::hard(seed)),
        ("meristem (hard + L1)", SynthParams::meristem(seed)),
        (
            "hard without warp",
            SynthParams {
                warp_amplitude: 0.0,
                ..SynthParams::hard(seed)
            },
        ),
    ] {
        let start = Instant::now();
        let cpu = cpu_seconds();
        match dome_tissue(&params) {
            Ok(t) => println!(
                "dome {name}: {:?} voxels, {} cells ({} seeds kept), {:.3} s wall, {:.2} s CPU",
                t.volume.shape(),
                t.volume.cell_count(),
                t.seeds.len(),
                start.elapsed().as_secs_f64(),
                cpu_seconds() - cpu
            ),
            Err(e) => println!("dome {name}: error {e}"),
        }
    }
    let start = Instant::now();
    match sphere_tissue(&SphereParams {
        seed,
        ..SphereParams::default()
    }) {
        Ok(t) => println!(
            "sphere: {:?} voxels, {} cells, {:.3} s",
            t.volume.shape(),
            t.volume.cell_count(),
            start.elapsed().as_secs_f64()
        ),
        Err(e) => println!("sphere: error {e}"),
    }
}
