//! `dracostem mesh IMAGE|--demo -o OUT`: DRACO-STEM (default), DRACO-Star, Voronoi-Star or
//! the layer reconstruction, from a label image to a wall mesh file (format from the
//! extension), with counts and the time of each step; `--report DIR` adds the quality
//! table, JSON and spider plot.

use crate::args::MeshArgs;
use crate::json::{Json, JsonObject};
use crate::progress::{TerminalProgress, timed};
use crate::stem::{add_seconds, report_json};
use crate::{CliResult, demo, quality};
use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, reconstruct};
use dracostem::image::{LoadOptions, load};
use dracostem::io::{Format, WriteOptions, write_with};
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::mesh::invariants;
use dracostem::progress::Progress;
use dracostem::stem::{StemImage, enhance};

/// Runs `mesh`.
pub fn run(args: &MeshArgs) -> CliResult {
    let (method, with_stem) = args.method.split();
    let stem_options = args.stem.options();
    let output = args.output.as_path();
    let format = Format::from_path(output)?;
    let load_options = LoadOptions {
        background: args.out.background,
        ..LoadOptions::default()
    };
    let seed = args.seed;
    let (volume, load_seconds) = match &args.image {
        None => {
            let (v, s) = timed(|| demo::demo_tissue(seed));
            (v?, s)
        }
        Some(image) => {
            let (v, s) = timed(|| load(image, &load_options));
            (v?, s)
        }
    };
    let reporter = TerminalProgress::new();
    let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
    let progress = Progress::new(&callback);
    let (adjacency, analysis_seconds) =
        timed(|| analyze(&volume, &AnalysisOptions::default(), &progress));
    let adjacency = adjacency?;
    let mut options = DracoOptions {
        method,
        triangulation: args.triangulation.interface(),
        seed,
        ..DracoOptions::default()
    };
    options.dual.untangle = !args.no_untangle;
    let input = DracoInput::new(&volume, &adjacency);
    let output_mesh = reconstruct(input, &options, &progress);
    let output_mesh = match output_mesh {
        Ok(m) => m,
        Err(e) => {
            reporter.finish();
            return Err(e.into());
        }
    };
    let stem = if with_stem {
        let image = StemImage {
            volume: &volume,
            corners: &adjacency.corners,
        };
        let enhanced = enhance(&output_mesh.mesh, Some(image), &stem_options, &progress);
        reporter.finish();
        Some(enhanced?)
    } else {
        reporter.finish();
        None
    };
    let mesh = stem.as_ref().map_or(&output_mesh.mesh, |(m, _)| m);
    invariants::check(mesh)?;
    let write_options = WriteOptions {
        cell_properties: None,
        ascii: args.out.ascii,
    };
    let ((), write_seconds) = {
        let (r, s) = timed(|| write_with(mesh, output, format, &write_options));
        (r?, s)
    };
    if let Some(dir) = &args.out.report {
        let name = output
            .file_name()
            .map_or_else(|| "mesh".into(), |n| n.to_string_lossy());
        quality::write_report(&name, mesh, &volume, &adjacency, dir)?;
    }
    let topo = mesh.topology();
    let (crossings, crossing_seconds) = timed(|| crossing_triangle_pairs(mesh));
    let t = &output_mesh.timings;
    let mut seconds = Json::object()
        .with("load", load_seconds)
        .with("analysis", analysis_seconds)
        .with("delaunay", t.delaunay.as_secs_f64())
        .with("carve", t.carve.as_secs_f64())
        .with("optimize", t.optimize.as_secs_f64())
        .with("dual", t.dual.as_secs_f64())
        .with("triangulate", t.triangulate.as_secs_f64());
    if let Some((_, report)) = &stem {
        add_seconds(&mut seconds, report);
    }
    seconds.push("write", write_seconds);
    seconds.push("intersections", crossing_seconds);
    let cells = topo.cell_labels.len();
    let mut summary = Json::object()
        .with("output", output.display().to_string())
        .with("method", args.method.name())
        .with("triangulation", args.triangulation.name())
        .with("reconstruction", output_mesh.reconstruction.name())
        .with("image_cells", adjacency.cells.len())
        .with("cells", topo.cell_labels.len())
        .with("vertices", mesh.vertices.len())
        .with("triangles", mesh.triangles.len())
        .with(
            "triangles_per_cell",
            mesh.triangles.len() as f64 / cells.max(1) as f64,
        )
        .with("walls", topo.walls.len())
        .with("junction_edges", topo.junction_edges.len())
        .with("corners", topo.corners().len())
        .with("tetrahedra", output_mesh.complex.tetrahedra.len())
        .with("crossing_triangle_pairs", crossings.len())
        .with(
            "unmeshed_cells",
            output_mesh
                .unmeshed
                .iter()
                .map(|u| {
                    Json::object()
                        .with("label", u.label)
                        .with("reason", u.reason.as_str())
                })
                .collect::<Vec<Json>>(),
        )
        .with("separate_cells", output_mesh.separate_cells.clone());
    if let Some((_, report)) = &stem {
        summary.push("stem", report_json(report));
    }
    summary.push("seconds", seconds);
    if args.out.json {
        println!("{}", summary.to_text());
    } else {
        println!(
            "{}: {} cells, {} vertices, {} triangles, {} walls ({} of {} image cells meshed)",
            output.display(),
            topo.cell_labels.len(),
            mesh.vertices.len(),
            mesh.triangles.len(),
            topo.walls.len(),
            topo.cell_labels.len(),
            adjacency.cells.len()
        );
        for u in &output_mesh.unmeshed {
            eprintln!("note: cell {} not meshed: {}", u.label, u.reason);
        }
        if !crossings.is_empty() {
            eprintln!(
                "note: {} pairs of triangles intersect (cells interpenetrate slightly where \
                 vertices were moved); the mesh is valid topologically but not embedded",
                crossings.len()
            );
        }
    }
    Ok(())
}
