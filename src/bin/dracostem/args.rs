//! The command line, declared with clap's derive API: the subcommands, their options with
//! help texts and defaults, and the parsers of the values clap does not check by type
//! (comma-separated triples, positive lengths). A value that fails them is a usage error
//! (exit code 2) reported by clap, naming the option.

use clap::{ArgGroup, Args, Parser, Subcommand, ValueEnum};
use dracostem::draco::pipeline::Method;
use dracostem::draco::triangulate::InterfaceTriangulation;
use dracostem::image::LoadOptions;
use dracostem::stem::StemOptions;
use std::path::PathBuf;

/// The background label used when `--background` is not given.
fn default_background() -> u32 {
    LoadOptions::default().background
}

/// `dracostem`: the parsed command line.
#[derive(Debug, Parser)]
#[command(
    name = "dracostem",
    version,
    about = "DRACO-STEM meshes of plant tissue from segmented 3D cell-label images",
    after_help = "IMAGE: .inr, .inr.gz or .tif/.tiff label image (recognised by content).",
    arg_required_else_help = true
)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Analyse a label image: cells, adjacencies, junctions, corners, layers.
    ///
    /// Prints the dimensions, voxel size, cells, adjacent label pairs (6-connectivity,
    /// background included), junctions, corners (2x2x2 voxel cubes), layers L1/L2 and the
    /// time of each step.
    Info(InfoArgs),
    /// Write a generated label image (a power diagram of cells in a dome).
    ///
    /// The cells of a power diagram of seeds inside a dome, background 1, labels from 2;
    /// the preset's parameters can be changed one by one.
    Synth(SynthArgs),
    /// Mesh the cell walls of a label image (DRACO-STEM by default).
    ///
    /// DRACO-STEM is DRACO's adjacency complex, then STEM: a regular mesh attached to the
    /// image, no intersecting triangles. DRACO-Star, Voronoi-Star or the layer
    /// reconstruction with --method (with --triangulation cdt, Voronoi-CDT or DRACO-CDT).
    /// The mesh format follows from the output's extension.
    Mesh(MeshArgs),
    /// Enhance a tissue mesh with STEM against its label image.
    ///
    /// The mesh (cell-complex PLY, e.g. from `dracostem mesh --method draco` or another
    /// mesher) is remeshed to a regular mesh, its walls attached to the image boundaries,
    /// every move checked so that no new intersection appears; the crossings the input
    /// comes with are untangled, and a mesh whose walls still cross is refused unless
    /// --allow-crossings is given (--json counts them in `crossing_triangle_pairs`).
    Enhance(EnhanceArgs),
    /// Score wall meshes with the paper's quality estimators against a label image.
    ///
    /// The ten estimators of the paper plus cell volume error and cell 4-adjacency;
    /// several meshes get a column each in the table and are overlaid in the spider plot of
    /// --report.
    Quality(QualityArgs),
    /// Print a shell completion script (e.g. `dracostem completions bash > dracostem.bash`).
    Completions(CompletionsArgs),
    /// Print the version (as `--version`).
    #[command(hide = true)]
    Version,
}

/// The options of `info`.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
#[command(group(ArgGroup::new("input").required(true).args(["image", "demo"])))]
pub struct InfoArgs {
    /// The label image.
    #[arg(value_name = "IMAGE")]
    pub image: Option<PathBuf>,
    /// Analyse the built-in demo tissue instead of an IMAGE.
    #[arg(long)]
    pub demo: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Background label (a non-zero background absorbs the voxels labelled 0).
    #[arg(long, value_name = "LABEL", default_value_t = default_background())]
    pub background: u32,
    /// Write the cell barycenters ("x y z" in µm, label order) to FILE.xyz.
    #[arg(long, value_name = "FILE")]
    pub barycenters: Option<PathBuf>,
}

/// The `--preset` of `synth`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// 64x64x48 voxels, ~60 cells.
    Default,
    /// 160x160x128 voxels, ~350 cells.
    Hard,
}

/// The options of `synth`.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct SynthArgs {
    /// Output image (.tif, .tiff, .inr, .inr.gz).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// Random seed.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Parameter set the other options change.
    #[arg(long, value_enum, value_name = "PRESET", default_value_t = Preset::Default)]
    pub preset: Preset,
    /// Image size NX,NY,NZ in voxels.
    #[arg(long, value_name = "NX,NY,NZ", value_parser = triple::<usize>)]
    pub shape: Option<[usize; 3]>,
    /// Voxel size in µm (isotropic).
    #[arg(long, value_name = "UM", allow_negative_numbers = true)]
    pub voxel_size: Option<f64>,
    /// Cell diameter in µm.
    #[arg(long, value_name = "UM", allow_negative_numbers = true)]
    pub cell_size: Option<f64>,
    /// Inequality of cell sizes (0 = Voronoi).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub weight_spread: Option<f64>,
    /// Relative cell extent AX,AY,AZ.
    #[arg(long, value_name = "AX,AY,AZ", value_parser = triple::<f64>, allow_hyphen_values = true)]
    pub anisotropy: Option<[f64; 3]>,
    /// Amplitude of the wall warp in µm.
    #[arg(long, value_name = "UM", allow_negative_numbers = true)]
    pub warp: Option<f64>,
    /// Height of the dome base as a fraction of z (0 touches z = 0).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub base_z: Option<f64>,
}

/// The `--method` of `mesh`: a reconstruction, optionally enhanced by STEM (`-stem`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MeshMethod {
    /// DRACO-Star enhanced by STEM.
    DracoStem,
    /// DRACO-Star: the adjacency-optimized complex.
    Draco,
    /// Voronoi-Star: the carved Delaunay complex.
    Voronoi,
    /// Voronoi-Star enhanced by STEM.
    VoronoiStem,
    /// The L1-L2 layer reconstruction.
    Layers,
    /// The layer reconstruction enhanced by STEM.
    LayersStem,
}

impl MeshMethod {
    /// The reconstruction and whether STEM follows it.
    pub fn split(self) -> (Method, bool) {
        match self {
            MeshMethod::DracoStem => (Method::Draco, true),
            MeshMethod::Draco => (Method::Draco, false),
            MeshMethod::Voronoi => (Method::Voronoi, false),
            MeshMethod::VoronoiStem => (Method::Voronoi, true),
            MeshMethod::Layers => (Method::Layers, false),
            MeshMethod::LayersStem => (Method::Layers, true),
        }
    }

    /// The name on the command line (and in the JSON output).
    pub fn name(self) -> &'static str {
        match self {
            MeshMethod::DracoStem => "draco-stem",
            MeshMethod::Draco => "draco",
            MeshMethod::Voronoi => "voronoi",
            MeshMethod::VoronoiStem => "voronoi-stem",
            MeshMethod::Layers => "layers",
            MeshMethod::LayersStem => "layers-stem",
        }
    }
}

/// The `--triangulation` of `mesh`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Triangulation {
    /// A centre vertex per wall polygon.
    Star,
    /// Constrained Delaunay triangulation of the wall polygons.
    Cdt,
}

impl Triangulation {
    /// The library's triangulation.
    pub fn interface(self) -> InterfaceTriangulation {
        match self {
            Triangulation::Star => InterfaceTriangulation::Star,
            Triangulation::Cdt => InterfaceTriangulation::Delaunay,
        }
    }

    /// The name on the command line (and in the JSON output).
    pub fn name(self) -> &'static str {
        match self {
            Triangulation::Star => "star",
            Triangulation::Cdt => "cdt",
        }
    }
}

/// The options of `mesh`.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
#[command(group(ArgGroup::new("input").required(true).args(["image", "demo"])))]
pub struct MeshArgs {
    /// The label image.
    #[arg(value_name = "IMAGE")]
    pub image: Option<PathBuf>,
    /// Output mesh file (.ply, .vtu, .msh, .obj).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// Mesh the built-in demo tissue instead of an IMAGE.
    #[arg(long)]
    pub demo: bool,
    /// Reconstruction (a -stem suffix: enhanced by STEM).
    #[arg(long, value_enum, value_name = "METHOD", default_value_t = MeshMethod::DracoStem)]
    pub method: MeshMethod,
    /// Triangulation of the wall polygons.
    #[arg(long, value_enum, value_name = "KIND", default_value_t = Triangulation::Star)]
    pub triangulation: Triangulation,
    /// Seed of the randomized steps (and of the demo tissue with --demo).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
    /// Keep the reference's dual vertex placement (walls of neighbouring cells may cross).
    #[arg(long)]
    pub no_untangle: bool,
    /// The image's background and what is written besides the mesh.
    #[command(flatten)]
    pub out: OutputArgs,
    /// The STEM options.
    #[command(flatten)]
    pub stem: StemArgs,
}

/// The STEM options of `mesh` and `enhance`.
#[derive(Debug, Args)]
pub struct StemArgs {
    /// STEM target edge length in µm (default: about --triangles-per-cell triangles per
    /// cell).
    #[arg(long, value_name = "L", value_parser = positive_length, allow_negative_numbers = true)]
    pub edge_length: Option<f64>,
    /// Triangles per cell surface aimed at by the automatic edge length.
    #[arg(
        long,
        value_name = "N",
        value_parser = at_least_one,
        allow_negative_numbers = true,
        default_value_t = StemOptions::default().triangles_per_cell
    )]
    pub triangles_per_cell: f64,
    /// STEM optimization iterations.
    #[arg(long, value_name = "N", default_value_t = StemOptions::default().optimize.iterations)]
    pub stem_iterations: usize,
    /// STEM without the attachment to the image boundaries (the reference's forces only).
    #[arg(long)]
    pub no_attach: bool,
    /// Write the STEM mesh even when walls still cross after the untangling (the JSON's
    /// crossing_triangle_pairs counts them); by default such a mesh is refused.
    #[arg(long)]
    pub allow_crossings: bool,
}

impl StemArgs {
    /// The library's STEM options.
    pub fn options(&self) -> StemOptions {
        let mut options = StemOptions {
            edge_length: self.edge_length,
            triangles_per_cell: self.triangles_per_cell,
            ..StemOptions::default()
        };
        options.optimize.iterations = self.stem_iterations;
        if self.no_attach {
            options.optimize.weights.image = 0.0;
        }
        options.require_embedded = !self.allow_crossings;
        options
    }
}

/// The options `mesh` and `enhance` share: the image's background label and what is
/// written besides the mesh.
#[derive(Debug, Args)]
pub struct OutputArgs {
    /// Background label of the image.
    #[arg(long, value_name = "LABEL", default_value_t = default_background())]
    pub background: u32,
    /// Write PLY as ASCII.
    #[arg(long)]
    pub ascii: bool,
    /// Print counts and seconds per step (per STEM stage for enhance) as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write the quality report (table, JSON, SVG) to DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// The options of `enhance`.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct EnhanceArgs {
    /// The tissue mesh to enhance (cell-complex PLY).
    #[arg(value_name = "MESH.ply")]
    pub mesh: PathBuf,
    /// Its label image.
    #[arg(value_name = "IMAGE")]
    pub image: PathBuf,
    /// Output mesh file (.ply, .vtu, .msh, .obj).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// The image's background and what is written besides the mesh.
    #[command(flatten)]
    pub out: OutputArgs,
    /// Repair the mesh first: weld coincident vertices and keep each wall once (for meshes
    /// exported cell by cell); the JSON's `repair` counts what changed.
    #[arg(long)]
    pub repair: bool,
    /// The STEM options.
    #[command(flatten)]
    pub stem: StemArgs,
}

/// The options of `quality`.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct QualityArgs {
    /// The meshes to score (cell-complex PLY).
    #[arg(value_name = "MESH.ply", required = true, num_args = 1..)]
    pub meshes: Vec<PathBuf>,
    /// The label image they are scored against.
    #[arg(value_name = "IMAGE")]
    pub image: PathBuf,
    /// Print JSON (an object; an array of objects with "mesh" for several).
    #[arg(long)]
    pub json: bool,
    /// Background label of the image.
    #[arg(long, value_name = "LABEL", default_value_t = default_background())]
    pub background: u32,
    /// Write quality.txt, quality.json, quality.svg to DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// The options of `completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum, value_name = "SHELL")]
    pub shell: clap_complete::Shell,
}

/// Three comma-separated values (`64,64,48`).
fn triple<T: std::str::FromStr + Copy>(text: &str) -> Result<[T; 3], String> {
    let parts: Vec<T> = text
        .split(',')
        .map(|p| p.trim().parse().ok())
        .collect::<Option<_>>()
        .ok_or_else(|| format!("expected three comma-separated numbers, got `{text}`"))?;
    match parts.as_slice() {
        [a, b, c] => Ok([*a, *b, *c]),
        _ => Err(format!(
            "expected three comma-separated numbers, got {} in `{text}`",
            parts.len()
        )),
    }
}

/// A finite length > 0.
fn positive_length(text: &str) -> Result<f64, String> {
    let l: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if l.is_finite() && l > 0.0 {
        Ok(l)
    } else {
        Err(format!("{l} is not a positive length"))
    }
}

/// A finite number ≥ 1.
fn at_least_one(text: &str) -> Result<f64, String> {
    let n: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if n.is_finite() && n >= 1.0 {
        Ok(n)
    } else {
        Err(format!("{n} is not a number ≥ 1"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn parse(args: &[&str]) -> Result<Command, clap::Error> {
        Cli::try_parse_from(std::iter::once("dracostem").chain(args.iter().copied()))
            .map(|c| c.command)
    }

    #[test]
    fn the_command_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn values_inline_repeated_and_negative() {
        let Command::Synth(s) = parse(&[
            "synth",
            "--seed=7",
            "-o",
            "x.tif",
            "--seed",
            "9",
            "--base-z",
            "-0.25",
            "--shape",
            "8, 9,10",
            "--anisotropy",
            "-1,2,3",
        ])
        .unwrap() else {
            panic!("not synth")
        };
        assert_eq!(s.seed, 9, "the last of repeated options wins");
        assert_eq!(s.output, PathBuf::from("x.tif"));
        assert_eq!(s.base_z, Some(-0.25));
        assert_eq!(s.shape, Some([8, 9, 10]));
        assert_eq!(s.anisotropy, Some([-1.0, 2.0, 3.0]));
        assert_eq!(s.preset, Preset::Default);
    }

    #[test]
    fn defaults_are_the_library_ones() {
        let Command::Mesh(m) = parse(&["mesh", "--demo", "-o", "x.ply"]).unwrap() else {
            panic!("not mesh")
        };
        assert_eq!(m.method.split(), (Method::Draco, true));
        assert_eq!(m.method.name(), "draco-stem");
        assert_eq!(m.triangulation.interface(), InterfaceTriangulation::Star);
        assert_eq!(m.seed, 0);
        assert_eq!(m.out.background, LoadOptions::default().background);
        let (got, default) = (m.stem.options(), StemOptions::default());
        assert_eq!(got.edge_length, default.edge_length);
        assert_eq!(got.triangles_per_cell, default.triangles_per_cell);
        assert_eq!(got.optimize.iterations, default.optimize.iterations);
        assert_eq!(got.optimize.weights.image, default.optimize.weights.image);
    }

    #[test]
    fn method_names_are_the_value_names() {
        for m in MeshMethod::value_variants() {
            assert_eq!(m.to_possible_value().unwrap().get_name(), m.name());
            let (method, stem) = m.split();
            assert_eq!(stem, m.name().ends_with("-stem"), "{}", m.name());
            let base = m.name().trim_end_matches("-stem");
            let expected = match base {
                "draco" => Method::Draco,
                "voronoi" => Method::Voronoi,
                "layers" => Method::Layers,
                other => panic!("unexpected base {other}"),
            };
            assert_eq!(method, expected);
        }
        for t in Triangulation::value_variants() {
            assert_eq!(t.to_possible_value().unwrap().get_name(), t.name());
        }
    }

    #[test]
    fn quality_takes_the_last_positional_as_the_image() {
        let Command::Quality(q) =
            parse(&["quality", "a.ply", "b.ply", "img.tif", "--json"]).unwrap()
        else {
            panic!("not quality")
        };
        assert_eq!(q.meshes, [PathBuf::from("a.ply"), PathBuf::from("b.ply")]);
        assert_eq!(q.image, PathBuf::from("img.tif"));
        assert!(q.json);
        assert!(parse(&["quality", "img.tif"]).is_err());
    }

    #[test]
    fn bad_values_are_usage_errors() {
        for args in [
            &["synth", "-o", "x.tif", "--shape", "1,2"][..],
            &["synth", "-o", "x.tif", "--shape", "1,x,2,3"][..],
            &["mesh", "--demo", "-o", "x.ply", "--edge-length", "-1"][..],
            &["mesh", "--demo", "-o", "x.ply", "--edge-length", "inf"][..],
            &[
                "mesh",
                "--demo",
                "-o",
                "x.ply",
                "--triangles-per-cell",
                "0.5",
            ][..],
            &["mesh", "--demo", "-o", "x.ply", "--method", "magic"][..],
            &["mesh", "img.tif", "--demo", "-o", "x.ply"][..],
            &["mesh", "--demo"][..],
            &["info"][..],
            &["info", "a.inr", "--json=1"][..],
        ] {
            let e = parse(args).expect_err(&format!("{args:?}"));
            assert!(e.use_stderr(), "{args:?}");
            assert_eq!(e.exit_code(), 2, "{args:?}");
        }
    }
}
