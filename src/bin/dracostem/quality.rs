//! `dracostem quality MESH IMAGE`: the paper's quality estimators of a PLY mesh against a
//! label image, as a table or one JSON object; `--report DIR` writes the table, JSON and
//! SVG spider plot.

use crate::args::{Args, OptSpec, help_lines};
use crate::{CliError, CliResult};
use dracostem::analysis::{AnalysisOptions, ImageAdjacency, analyze};
use dracostem::image::{LabelVolume, LoadOptions, load};
use dracostem::io::ply::read_ply;
use dracostem::mesh::TissueMesh;
use dracostem::progress::Progress;
use dracostem::quality::report;
use dracostem::quality::{ImageReference, Quality, QualityOptions, compute_with_reference};
use std::path::Path;

const SPECS: &[OptSpec] = &[
    OptSpec {
        name: "json",
        takes_value: false,
        help: "print one JSON object instead of the table",
    },
    OptSpec {
        name: "background",
        takes_value: true,
        help: "background label (default 1)",
    },
    OptSpec {
        name: "report",
        takes_value: true,
        help: "write quality.txt, quality.json, quality.svg to DIR",
    },
];

/// The help text of `quality`.
pub fn help() -> String {
    format!(
        "usage: dracostem quality MESH.ply IMAGE [options]\n\n\
         Scores a wall mesh with the paper's estimators against the label image.\n\n{}",
        help_lines(SPECS)
    )
}

fn compute(
    mesh: &TissueMesh,
    volume: &LabelVolume,
    adjacency: &ImageAdjacency,
) -> Result<Quality, CliError> {
    let reference = ImageReference {
        cells: &adjacency.cells,
        corners: &adjacency.corners,
    };
    Ok(compute_with_reference(
        mesh,
        volume,
        reference,
        &QualityOptions::default(),
    )?)
}

/// Computes the quality of `mesh` and writes quality.txt, quality.json and quality.svg
/// into `dir` (created if needed).
pub fn write_report(
    mesh: &TissueMesh,
    volume: &LabelVolume,
    adjacency: &ImageAdjacency,
    dir: &Path,
) -> CliResult {
    let quality = compute(mesh, volume, adjacency)?;
    save_report(&quality, dir)
}

fn save_report(quality: &Quality, dir: &Path) -> CliResult {
    let io = |e: std::io::Error| CliError {
        message: format!("{}: {e}", dir.display()),
        code: 1,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let named = [("mesh", quality)];
    std::fs::write(dir.join("quality.txt"), report::table(&named)).map_err(io)?;
    std::fs::write(dir.join("quality.json"), report::json(quality)).map_err(io)?;
    std::fs::write(dir.join("quality.svg"), report::spider_svg(&named)).map_err(io)?;
    Ok(())
}

/// Runs `quality` with the arguments after the command name.
pub fn run(raw: &[String]) -> CliResult {
    let args = Args::parse(raw, SPECS)?;
    args.expect_positional(&["MESH", "IMAGE"])?;
    let mut load_options = LoadOptions::default();
    if let Some(bg) = args.parsed::<u32>("background")? {
        load_options.background = bg;
    }
    let mesh = read_ply(Path::new(&args.positional[0]))?;
    let volume = load(&args.positional[1], &load_options)?;
    let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none())?;
    let quality = compute(&mesh, &volume, &adjacency)?;
    if let Some(dir) = args.value("report") {
        save_report(&quality, Path::new(dir))?;
    }
    if args.flag("json") {
        println!("{}", report::json(&quality));
    } else {
        print!(
            "{}",
            report::table(&[(args.positional[0].as_str(), &quality)])
        );
    }
    Ok(())
}
