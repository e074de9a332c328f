//! `dracostem quality MESH [MESH...] IMAGE`: the paper's quality estimators of one or more
//! PLY meshes against one label image, as a table with a column per mesh or as JSON (one
//! object for one mesh, an array of named objects for several); `--report DIR` writes the
//! table, the JSON and the SVG spider plot with every mesh overlaid.

use crate::args::QualityArgs;
use crate::progress::TerminalProgress;
use crate::{CliError, CliResult};
use dracostem::analysis::{AnalysisOptions, ImageAdjacency, analyze};
use dracostem::image::{LabelVolume, LoadOptions, load};
use dracostem::io::ply::read_ply;
use dracostem::mesh::TissueMesh;
use dracostem::progress::Progress;
use dracostem::quality::report;
use dracostem::quality::{ImageReference, Quality, QualityOptions, compute_with_reference};
use std::path::{Path, PathBuf};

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
/// into `dir` (created if needed), the mesh called `name`.
pub fn write_report(
    name: &str,
    mesh: &TissueMesh,
    volume: &LabelVolume,
    adjacency: &ImageAdjacency,
    dir: &Path,
) -> CliResult {
    let quality = compute(mesh, volume, adjacency)?;
    save_report(&[(name, &quality)], dir)
}

/// The JSON of the scores: one object for one mesh, else an array.
fn json_text(named: &[(&str, &Quality)]) -> String {
    match named {
        [(name, quality)] => report::json_named(name, quality),
        _ => report::json_list(named),
    }
}

fn save_report(named: &[(&str, &Quality)], dir: &Path) -> CliResult {
    let io = |e: std::io::Error| CliError {
        message: format!("{}: {e}", dir.display()),
        code: 1,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    std::fs::write(dir.join("quality.txt"), report::table(named)).map_err(io)?;
    std::fs::write(dir.join("quality.json"), json_text(named) + "\n").map_err(io)?;
    std::fs::write(dir.join("quality.svg"), report::spider_svg(named)).map_err(io)?;
    Ok(())
}

/// Short names of the meshes: their file names, or the paths as given when two file
/// names are the same.
fn mesh_names(paths: &[PathBuf]) -> Vec<String> {
    let file_name = |p: &PathBuf| {
        p.file_name().map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    let short: Vec<String> = paths.iter().map(file_name).collect();
    let unique = short
        .iter()
        .enumerate()
        .all(|(i, n)| !short[..i].contains(n));
    if unique {
        short
    } else {
        paths.iter().map(|p| p.display().to_string()).collect()
    }
}

/// Loads and analyses the image (progress on a terminal).
fn reference(path: &Path, background: u32) -> Result<(LabelVolume, ImageAdjacency), CliError> {
    let load_options = LoadOptions {
        background,
        ..LoadOptions::default()
    };
    let volume = load(path, &load_options)?;
    let reporter = TerminalProgress::new();
    let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
    let adjacency = analyze(
        &volume,
        &AnalysisOptions::default(),
        &Progress::new(&callback),
    );
    reporter.finish();
    Ok((volume, adjacency?))
}

/// Runs `quality`.
pub fn run(args: &QualityArgs) -> CliResult {
    let (image, mesh_paths) = (&args.image, &args.meshes);
    let meshes = mesh_paths
        .iter()
        .map(|p| read_ply(p))
        .collect::<Result<Vec<_>, _>>()?;
    let (volume, adjacency) = reference(image, args.background)?;
    let mut qualities = Vec::with_capacity(meshes.len());
    for (mesh, path) in meshes.iter().zip(mesh_paths) {
        let q = compute(mesh, &volume, &adjacency).map_err(|e| CliError {
            message: format!("mesh {}: {}", path.display(), e.message),
            code: e.code,
        })?;
        qualities.push(q);
    }
    let names = mesh_names(mesh_paths);
    let named: Vec<(&str, &Quality)> = names.iter().map(String::as_str).zip(&qualities).collect();
    if let Some(dir) = &args.report {
        save_report(&named, dir)?;
    }
    if args.json {
        println!("{}", json_text(&named));
    } else {
        println!(
            "image {}: {} cells; {} mesh(es)\n",
            image.display(),
            adjacency.cells.len(),
            named.len()
        );
        print!("{}", report::table(&named));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_file_names_unless_they_clash() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let p = |v: &[&str]| v.iter().map(PathBuf::from).collect::<Vec<_>>();
        assert_eq!(
            mesh_names(&p(&["a/voronoi.ply", "b/draco.ply"])),
            s(&["voronoi.ply", "draco.ply"])
        );
        assert_eq!(
            mesh_names(&p(&["a/m.ply", "b/m.ply"])),
            s(&["a/m.ply", "b/m.ply"])
        );
    }
}
