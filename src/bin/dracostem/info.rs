//! `dracostem info IMAGE`: dimensions, voxel size, cells, adjacencies, corners, layers and
//! the time of each step, as text or as one JSON object.

use crate::args::InfoArgs;
use crate::json::{Json, JsonObject};
use crate::progress::{TerminalProgress, timed};
use crate::{CliError, CliResult, demo};
use dracostem::analysis::{AnalysisOptions, ImageAdjacency, analyze};
use dracostem::image::{LabelVolume, LoadOptions, load};
use dracostem::progress::Progress;
use std::io::Write;
use std::path::Path;

/// Runs `info`.
pub fn run(args: &InfoArgs) -> CliResult {
    let load_options = LoadOptions {
        background: args.background,
        ..LoadOptions::default()
    };
    let (path, volume, load_seconds) = match &args.image {
        None => {
            let (volume, seconds) = timed(|| demo::demo_tissue(1));
            (Path::new("demo"), volume?, seconds)
        }
        Some(path) => {
            let (volume, seconds) = timed(|| load(path, &load_options));
            (path.as_path(), volume?, seconds)
        }
    };
    let reporter = TerminalProgress::new();
    let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
    let progress = Progress::new(&callback);
    let (adjacency, analysis_seconds) =
        timed(|| analyze(&volume, &AnalysisOptions::default(), &progress));
    reporter.finish();
    let adjacency = adjacency?;
    if let Some(xyz) = &args.barycenters {
        write_barycenters(&adjacency, xyz)?;
    }
    let seconds = [("load", load_seconds), ("analysis", analysis_seconds)];
    if args.json {
        println!("{}", to_json(path, &volume, &adjacency, &seconds).to_text());
    } else {
        print_text(path, &volume, &adjacency, &seconds);
    }
    Ok(())
}

fn layer_count(adjacency: &ImageAdjacency, layer: u8) -> usize {
    adjacency.cells.iter().filter(|c| c.layer == layer).count()
}

fn to_json(
    path: &Path,
    volume: &LabelVolume,
    adjacency: &ImageAdjacency,
    seconds: &[(&str, f64)],
) -> Json {
    let all_pairs: Vec<[u32; 2]> = adjacency.walls.iter().map(|w| w.labels).collect();
    let corners: Vec<[u32; 4]> = adjacency.corners.iter().map(|c| c.labels).collect();
    let mut timing = Json::object();
    for (name, s) in seconds {
        timing.push(name, *s);
    }
    for (name, s) in &adjacency.timings {
        timing.push(&format!("analysis_{name}"), *s);
    }
    Json::object()
        .with("image", path.display().to_string())
        .with("shape", volume.shape())
        .with("voxel_size", volume.voxel_size())
        .with("sample_bytes", volume.data().bytes_per_sample())
        .with("background", volume.background())
        .with("cells", adjacency.cells.len())
        .with(
            "labels",
            adjacency.cells.iter().map(|c| c.label).collect::<Vec<_>>(),
        )
        .with("adjacent_pairs", all_pairs)
        .with("cell_pairs", adjacency.cell_pairs())
        .with("junctions", adjacency.junctions.len())
        .with("corners", corners)
        .with("l1_cells", layer_count(adjacency, 1))
        .with("l2_cells", layer_count(adjacency, 2))
        .with(
            "multi_component_labels",
            adjacency.multi_component_labels.clone(),
        )
        .with("border_labels", adjacency.border_labels.len())
        .with("seconds", timing)
}

fn print_text(
    path: &Path,
    volume: &LabelVolume,
    adjacency: &ImageAdjacency,
    seconds: &[(&str, f64)],
) {
    let [nx, ny, nz] = volume.shape();
    let [vx, vy, vz] = volume.voxel_size();
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "image           {}", path.display());
    let _ = writeln!(
        out,
        "dimensions      {nx} x {ny} x {nz} voxels of {} bytes",
        volume.data().bytes_per_sample()
    );
    let _ = writeln!(out, "voxel size      {vx} x {vy} x {vz} µm");
    let _ = writeln!(out, "background      {}", volume.background());
    let _ = writeln!(out, "cells           {}", adjacency.cells.len());
    let _ = writeln!(
        out,
        "adjacent pairs  {} ({} between cells)",
        adjacency.walls.len(),
        adjacency.cell_pairs().len()
    );
    let _ = writeln!(out, "junctions       {}", adjacency.junctions.len());
    let _ = writeln!(out, "corners         {}", adjacency.corners.len());
    let _ = writeln!(
        out,
        "layers          L1 {}, L2 {}",
        layer_count(adjacency, 1),
        layer_count(adjacency, 2)
    );
    let _ = writeln!(
        out,
        "multi-component {} labels",
        adjacency.multi_component_labels.len()
    );
    let times: Vec<String> = seconds
        .iter()
        .map(|(n, s)| format!("{n} {s:.3} s"))
        .collect();
    let _ = writeln!(out, "time            {}", times.join(", "));
}

fn write_barycenters(adjacency: &ImageAdjacency, path: &Path) -> CliResult {
    let mut text =
        String::from("# cell barycenters (x y z, µm), one cell per line in label order\n");
    for cell in &adjacency.cells {
        let [x, y, z] = cell.barycenter;
        text.push_str(&format!("{x:.17e} {y:.17e} {z:.17e}\n"));
    }
    std::fs::write(path, text).map_err(|e| CliError {
        message: format!("{}: cannot write barycenters: {e}", path.display()),
        code: 1,
    })
}
