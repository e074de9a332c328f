//! STEM on the command line: the options shared by `mesh --method draco-stem` and
//! `enhance`, the JSON of a STEM report, and the `enhance MESH.ply IMAGE -o OUT` command.

use crate::args::{Args, OptSpec, help_lines};
use crate::json::{Json, JsonObject};
use crate::progress::{TerminalProgress, timed};
use crate::{CliError, CliResult, quality};
use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::image::{LoadOptions, load};
use dracostem::io::{Format, WriteOptions, read, write_with};
use dracostem::progress::Progress;
use dracostem::stem::{StemImage, StemOptions, StemReport, enhance};
use std::path::Path;

/// The STEM options of `mesh` and `enhance`.
pub const STEM_SPECS: &[OptSpec] = &[
    OptSpec {
        name: "edge-length",
        takes_value: true,
        help: "STEM target edge length in µm (default: about --triangles-per-cell triangles per cell)",
    },
    OptSpec {
        name: "triangles-per-cell",
        takes_value: true,
        help: "triangles per cell surface aimed at by the automatic edge length (default 150)",
    },
    OptSpec {
        name: "stem-iterations",
        takes_value: true,
        help: "STEM optimization iterations (default 20)",
    },
    OptSpec {
        name: "no-attach",
        takes_value: false,
        help: "STEM without the attachment to the image boundaries (the reference's forces only)",
    },
];

/// The STEM options given by `args`.
pub fn stem_options(args: &Args) -> Result<StemOptions, CliError> {
    let mut options = StemOptions::default();
    if let Some(l) = args.parsed::<f64>("edge-length")? {
        if !(l.is_finite() && l > 0.0) {
            return Err(CliError::usage(format!(
                "--edge-length: {l} is not a positive length"
            )));
        }
        options.edge_length = Some(l);
    }
    if let Some(n) = args.parsed::<f64>("triangles-per-cell")? {
        if !(n.is_finite() && n >= 1.0) {
            return Err(CliError::usage(format!(
                "--triangles-per-cell: {n} is not a number ≥ 1"
            )));
        }
        options.triangles_per_cell = n;
    }
    if let Some(n) = args.parsed::<usize>("stem-iterations")? {
        options.optimize.iterations = n;
    }
    if args.flag("no-attach") {
        options.optimize.weights.image = 0.0;
    }
    Ok(options)
}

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

/// The options of `enhance`.
pub const SPECS: &[OptSpec] = &[
    OptSpec {
        name: "o",
        takes_value: true,
        help: "output mesh file (.ply, .vtu, .msh, .obj)",
    },
    OptSpec {
        name: "background",
        takes_value: true,
        help: "background label of the image (default 1)",
    },
    OptSpec {
        name: "ascii",
        takes_value: false,
        help: "write PLY as ASCII",
    },
    OptSpec {
        name: "json",
        takes_value: false,
        help: "print counts and seconds per stage as one JSON object",
    },
    OptSpec {
        name: "report",
        takes_value: true,
        help: "write the quality report (table, JSON, SVG) to DIR",
    },
];

/// The help text of `enhance`.
pub fn help() -> String {
    let mut specs = help_lines(SPECS);
    specs.push_str(&help_lines(STEM_SPECS));
    format!(
        "usage: dracostem enhance MESH.ply IMAGE -o OUT.(ply|vtu|msh|obj) [options]\n\n\
         Enhances a tissue mesh (cell-complex PLY, e.g. from `dracostem mesh --method draco`\n\
         or another mesher) with STEM against its label image: remeshed to a regular\n\
         mesh, walls attached to the image boundaries, every move checked so that no\n\
         new intersection appears (crossings the input comes with are reduced, not always\n\
         removed: see `crossings_after_untangle` in --json).\n\n{specs}"
    )
}

/// Runs `enhance` with the arguments after the command name.
pub fn run(raw: &[String]) -> CliResult {
    let all: Vec<OptSpec> = SPECS
        .iter()
        .chain(STEM_SPECS)
        .map(|s| OptSpec {
            name: s.name,
            takes_value: s.takes_value,
            help: s.help,
        })
        .collect();
    let args = Args::parse(raw, &all)?;
    args.expect_positional(&["MESH.ply", "IMAGE"])?;
    let output = args
        .value("o")
        .ok_or_else(|| CliError::usage("missing -o OUT (the mesh file to write)"))?;
    let output = Path::new(output);
    let format = Format::from_path(output)?;
    let options = stem_options(&args)?;
    let (mesh, read_seconds) = timed(|| read(Path::new(&args.positional[0])));
    let mesh = mesh?;
    let mut load_options = LoadOptions::default();
    if let Some(bg) = args.parsed::<u32>("background")? {
        load_options.background = bg;
    }
    let (volume, load_seconds) = timed(|| load(&args.positional[1], &load_options));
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
        ascii: args.flag("ascii"),
    };
    let (written, write_seconds) = timed(|| write_with(&enhanced, output, format, &write_options));
    written?;
    if let Some(dir) = args.value("report") {
        let name = output
            .file_name()
            .map_or_else(|| "mesh".into(), |n| n.to_string_lossy());
        quality::write_report(&name, &enhanced, &volume, &adjacency, Path::new(dir))?;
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
    if args.flag("json") {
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
