//! STEM on the command line: the JSON of a STEM report (shared by `mesh --method
//! draco-stem` and `enhance`) and the `enhance MESH.ply IMAGE -o OUT` command (its options,
//! and the STEM options it shares with `mesh`, are in `args.rs`).

use crate::args::EnhanceArgs;
use crate::json::{Json, JsonObject};
use crate::progress::{TerminalProgress, timed};
use crate::{CliResult, quality};
use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::image::{LoadOptions, load};
use dracostem::io::{Format, WriteOptions, read, write_with};
use dracostem::progress::Progress;
use dracostem::stem::{StemImage, StemReport, enhance};

/// The STEM report as a JSON object (counts per stage).
pub fn report_json(r: &StemReport) -> Json {
    Json::object()
        .with("edge_length", r.edge_length)
        .with("input_crossings", r.input_crossings)
        .with("split_triangles", r.split.0)
        .with(
            "remesh",
            Json::object()
                .with("splits", r.remesh.splits)
                .with("collapses", r.remesh.collapses)
                .with("flips", r.remesh.flips),
        )
        .with("attach_samples", r.attach.0)
        .with(
            "optimize",
            Json::object()
                .with("passes", r.optimize.passes)
                .with("shortened", r.optimize.guard.shortened)
                .with("rejected", r.optimize.guard.rejected)
                .with("flips", r.optimize.flips),
        )
        .with("crossings_after_untangle", r.untangle.crossings_after)
        .with(
            "repair",
            Json::object()
                .with("welded_vertices", r.repair.welded_vertices)
                .with("degenerate_triangles", r.repair.degenerate_triangles)
                .with("duplicate_triangles", r.repair.duplicate_triangles)
                .with("unused_vertices", r.repair.unused_vertices),
        )
}

/// Seconds of each STEM stage, with keys prefixed `stem_`, added to `seconds`.
pub fn add_seconds(seconds: &mut Json, r: &StemReport) {
    seconds.push("stem_split", r.split.1);
    seconds.push("stem_remesh", r.remesh.seconds);
    seconds.push("stem_attach", r.attach.1);
    seconds.push("stem_project", r.project.1);
    seconds.push("stem_optimize", r.optimize.seconds);
    seconds.push("stem_polish", r.polish.seconds);
    seconds.push(
        "stem_untangle",
        r.untangle_input.seconds + r.untangle.seconds,
    );
    seconds.push("stem", r.seconds);
}

/// Runs `enhance`.
pub fn run(args: &EnhanceArgs) -> CliResult {
    let output = args.output.as_path();
    let format = Format::from_path(output)?;
    let mut options = args.stem.options();
    options.repair = args.repair;
    let (mesh, read_seconds) = timed(|| read(&args.mesh));
    let mesh = mesh?;
    let load_options = LoadOptions {
        background: args.out.background,
        ..LoadOptions::default()
    };
    let (volume, load_seconds) = timed(|| load(&args.image, &load_options));
    let volume = volume?;
    let reporter = TerminalProgress::new();
    let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
    let progress = Progress::new(&callback);
    let (adjacency, analysis_seconds) =
        timed(|| analyze(&volume, &AnalysisOptions::default(), &progress));
    let adjacency = adjacency?;
    let image = StemImage {
        volume: &volume,
        corners: &adjacency.corners,
    };
    let enhanced = enhance(&mesh, Some(image), &options, &progress);
    reporter.finish();
    let (enhanced, report) = enhanced?;
    let write_options = WriteOptions {
        cell_properties: None,
        ascii: args.out.ascii,
    };
    let (written, write_seconds) = timed(|| write_with(&enhanced, output, format, &write_options));
    written?;
    if let Some(dir) = &args.out.report {
        let name = output
            .file_name()
            .map_or_else(|| "mesh".into(), |n| n.to_string_lossy());
        quality::write_report(&name, &enhanced, &volume, &adjacency, dir)?;
    }
    let mut seconds = Json::object()
        .with("read", read_seconds)
        .with("load", load_seconds)
        .with("analysis", analysis_seconds);
    add_seconds(&mut seconds, &report);
    seconds.push("write", write_seconds);
    let cells = report.cells.max(1);
    let summary = Json::object()
        .with("output", output.display().to_string())
        .with("input_triangles", mesh.triangles.len())
        .with("cells", report.cells)
        .with("vertices", report.vertices)
        .with("triangles", report.triangles)
        .with("triangles_per_cell", report.triangles as f64 / cells as f64)
        .with("crossing_triangle_pairs", report.crossing_triangle_pairs)
        .with("stem", report_json(&report))
        .with("seconds", seconds);
    if args.out.json {
        println!("{}", summary.to_text());
    } else {
        println!(
            "{}: {} cells, {} vertices, {} triangles ({:.0} per cell), {} intersecting triangle pairs",
            output.display(),
            report.cells,
            report.vertices,
            report.triangles,
            report.triangles as f64 / cells as f64,
            report.crossing_triangle_pairs
        );
    }
    Ok(())
}
