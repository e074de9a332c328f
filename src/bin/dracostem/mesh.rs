//! `dracostem mesh IMAGE|--demo -o OUT`: DRACO-STEM (default), DRACO-Star, Voronoi-Star or
//! the layer reconstruction, from a label image to a wall mesh file (format from the
//! extension), with counts and the time of each step; `--report DIR` adds the quality
//! table, JSON and spider plot.

use crate::args::{Args, OptSpec, help_lines};
use crate::json::{Json, JsonObject};
use crate::progress::{TerminalProgress, timed};
use crate::stem::{STEM_SPECS, add_seconds, report_json, stem_options};
use crate::{CliError, CliResult, demo, quality};
use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, Method, reconstruct};
use dracostem::draco::triangulate::InterfaceTriangulation;
use dracostem::image::{LoadOptions, load};
use dracostem::io::{Format, WriteOptions, write_with};
use dracostem::mesh::intersections::crossing_triangle_pairs;
use dracostem::mesh::invariants;
use dracostem::progress::Progress;
use dracostem::stem::{StemImage, enhance};
use std::path::Path;

/// The options of `mesh`.
pub const SPECS: &[OptSpec] = &[
    OptSpec {
        name: "o",
        takes_value: true,
        help: "output mesh file (.ply, .vtu, .msh, .obj)",
    },
    OptSpec {
        name: "demo",
        takes_value: false,
        help: "mesh the built-in demo tissue instead of an IMAGE",
    },
    OptSpec {
        name: "method",
        takes_value: true,
        help: "draco-stem (default), draco (DRACO-Star), voronoi (Voronoi-Star), layers (L1-L2 layer reconstruction); any of them with -stem enhanced by STEM",
    },
    OptSpec {
        name: "triangulation",
        takes_value: true,
        help: "wall polygons: star (centre vertex, default) or cdt (constrained Delaunay)",
    },
    OptSpec {
        name: "seed",
        takes_value: true,
        help: "seed of the randomized steps (default 0)",
    },
    OptSpec {
        name: "no-untangle",
        takes_value: false,
        help: "keep the reference's dual vertex placement (walls of neighbouring cells may cross)",
    },
    OptSpec {
        name: "background",
        takes_value: true,
        help: "background label (default 1)",
    },
    OptSpec {
        name: "ascii",
        takes_value: false,
        help: "write PLY as ASCII",
    },
    OptSpec {
        name: "json",
        takes_value: false,
        help: "print counts and seconds per step as one JSON object",
    },
    OptSpec {
        name: "report",
        takes_value: true,
        help: "write the quality report (table, JSON, SVG) to DIR",
    },
];

/// The help text of `mesh`.
pub fn help() -> String {
    format!(
        "usage: dracostem mesh IMAGE|--demo -o OUT.ply [options]\n\n\
         Meshes the cell walls of a label image: DRACO-STEM by default (DRACO's adjacency\n\
         complex, then STEM: a regular mesh attached to the image, no intersecting\n\
         triangles); DRACO-Star, Voronoi-Star or the layer reconstruction with --method\n\
         (with --triangulation cdt, Voronoi-CDT or DRACO-CDT).\n\n{}{}",
        help_lines(SPECS),
        help_lines(STEM_SPECS)
    )
}

/// The reconstruction method and whether STEM follows it (`--method NAME[-stem]`).
fn method(args: &Args) -> Result<(Method, bool), CliError> {
    let given = args.value("method").unwrap_or("draco-stem");
    let (base, stem) = match given.strip_suffix("-stem") {
        Some(base) => (base, true),
        None => (given, false),
    };
    let method = match base {
        "voronoi" => Method::Voronoi,
        "draco" => Method::Draco,
        "layers" => Method::Layers,
        _ => {
            return Err(CliError::usage(format!(
                "--method: `{given}` is not draco-stem, draco, voronoi or layers (or one of them with -stem)"
            )));
        }
    };
    Ok((method, stem))
}

/// The method's name in the JSON output.
fn method_name(method: Method, stem: bool) -> String {
    let base = match method {
        Method::Voronoi => "voronoi",
        Method::Draco => "draco",
        Method::Layers => "layers",
    };
    if stem {
        format!("{base}-stem")
    } else {
        base.to_string()
    }
}

fn triangulation(args: &Args) -> Result<InterfaceTriangulation, CliError> {
    match args.value("triangulation").unwrap_or("star") {
        "star" => Ok(InterfaceTriangulation::Star),
        "cdt" => Ok(InterfaceTriangulation::Delaunay),
        other => Err(CliError::usage(format!(
            "--triangulation: `{other}` is not star or cdt"
        ))),
    }
}

/// Runs `mesh` with the arguments after the command name.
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
    let (method, with_stem) = method(&args)?;
    let stem_options = stem_options(&args)?;
    let output = args
        .value("o")
        .ok_or_else(|| CliError::usage("missing -o OUT (the mesh file to write)"))?;
    let output = Path::new(output);
    let format = Format::from_path(output)?;
    let mut load_options = LoadOptions::default();
    if let Some(bg) = args.parsed::<u32>("background")? {
        load_options.background = bg;
    }
    let seed = args.parsed::<u64>("seed")?.unwrap_or(0);
    let (volume, load_seconds) = if args.flag("demo") {
        args.expect_positional(&[])?;
        let (v, s) = timed(|| demo::demo_tissue(seed));
        (v?, s)
    } else {
        args.expect_positional(&["IMAGE"])?;
        let (v, s) = timed(|| load(&args.positional[0], &load_options));
        (v?, s)
    };
    let reporter = TerminalProgress::new();
    let callback = |step: &str, fraction: f64| reporter.report(step, fraction);
    let progress = Progress::new(&callback);
    let (adjacency, analysis_seconds) =
        timed(|| analyze(&volume, &AnalysisOptions::default(), &progress));
    let adjacency = adjacency?;
    let mut options = DracoOptions {
        method,
        triangulation: triangulation(&args)?,
        seed,
        ..DracoOptions::default()
    };
    options.dual.untangle = !args.flag("no-untangle");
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
        ascii: args.flag("ascii"),
    };
    let ((), write_seconds) = {
        let (r, s) = timed(|| write_with(mesh, output, format, &write_options));
        (r?, s)
    };
    if let Some(dir) = args.value("report") {
        let name = output
            .file_name()
            .map_or_else(|| "mesh".into(), |n| n.to_string_lossy());
        quality::write_report(&name, mesh, &volume, &adjacency, Path::new(dir))?;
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
        .with("method", method_name(options.method, with_stem))
        .with(
            "triangulation",
            if options.triangulation == InterfaceTriangulation::Delaunay {
                "cdt"
            } else {
                "star"
            },
        )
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
    if args.flag("json") {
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
