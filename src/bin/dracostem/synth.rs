//! `dracostem synth -o OUT`: writes a generated tissue (a power diagram in a dome,
//! image::synth) as TIFF (.tif/.tiff) or INR (.inr, .inr.gz).

use crate::args::{Args, OptSpec, help_lines};
use crate::{CliError, CliResult};
use dracostem::image::inr::write_inr;
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::image::tiff::write_tiff;
use std::path::Path;

/// The options of `synth`.
pub const SPECS: &[OptSpec] = &[
    OptSpec {
        name: "o",
        takes_value: true,
        help: "output image (.tif, .tiff, .inr, .inr.gz)",
    },
    OptSpec {
        name: "seed",
        takes_value: true,
        help: "random seed (default 1)",
    },
    OptSpec {
        name: "preset",
        takes_value: true,
        help: "default (64x64x48, ~60 cells) or hard (160x160x128, ~350 cells)",
    },
    OptSpec {
        name: "shape",
        takes_value: true,
        help: "image size NX,NY,NZ in voxels",
    },
    OptSpec {
        name: "voxel-size",
        takes_value: true,
        help: "voxel size in µm (isotropic)",
    },
    OptSpec {
        name: "cell-size",
        takes_value: true,
        help: "cell diameter in µm",
    },
    OptSpec {
        name: "weight-spread",
        takes_value: true,
        help: "inequality of cell sizes (0 = Voronoi)",
    },
    OptSpec {
        name: "anisotropy",
        takes_value: true,
        help: "relative cell extent AX,AY,AZ",
    },
    OptSpec {
        name: "warp",
        takes_value: true,
        help: "amplitude of the wall warp in µm",
    },
    OptSpec {
        name: "base-z",
        takes_value: true,
        help: "height of the dome base as a fraction of z (0 touches z = 0)",
    },
];

/// The help text of `synth`.
pub fn help() -> String {
    format!(
        "usage: dracostem synth -o OUT.tif [options]\n\n\
         Writes a generated label image: cells of a power diagram inside a dome,\n\
         background 1, labels from 2.\n\n{}",
        help_lines(SPECS)
    )
}

fn triple<T: std::str::FromStr + Copy>(
    args: &Args,
    name: &str,
) -> Result<Option<[T; 3]>, CliError> {
    let Some(text) = args.value(name) else {
        return Ok(None);
    };
    let parts: Vec<T> = text
        .split(',')
        .filter_map(|p| p.trim().parse().ok())
        .collect();
    match parts.as_slice() {
        [a, b, c] => Ok(Some([*a, *b, *c])),
        _ => Err(CliError::usage(format!(
            "--{name}: expected three comma-separated numbers, got `{text}`"
        ))),
    }
}

fn params(args: &Args) -> Result<SynthParams, CliError> {
    let seed = args.parsed::<u64>("seed")?.unwrap_or(1);
    let mut p = match args.value("preset").unwrap_or("default") {
        "default" => SynthParams {
            seed,
            ..SynthParams::default()
        },
        "hard" => SynthParams::hard(seed),
        other => {
            return Err(CliError::usage(format!(
                "--preset: `{other}` is not default or hard"
            )));
        }
    };
    if let Some(shape) = triple::<usize>(args, "shape")? {
        p.shape = shape;
    }
    if let Some(v) = args.parsed::<f64>("voxel-size")? {
        p.voxel_size = [v; 3];
    }
    if let Some(v) = args.parsed::<f64>("cell-size")? {
        p.cell_size = v;
    }
    if let Some(v) = args.parsed::<f64>("weight-spread")? {
        p.weight_spread = v;
    }
    if let Some(a) = triple::<f64>(args, "anisotropy")? {
        p.anisotropy = a;
    }
    if let Some(v) = args.parsed::<f64>("warp")? {
        p.warp_amplitude = v;
    }
    if let Some(v) = args.parsed::<f64>("base-z")? {
        p.base_z = v;
    }
    Ok(p)
}

/// Runs `synth` with the arguments after the command name.
pub fn run(raw: &[String]) -> CliResult {
    let args = Args::parse(raw, SPECS)?;
    args.expect_positional(&[])?;
    let output = args
        .value("o")
        .ok_or_else(|| CliError::usage("missing -o OUT (the image to write)"))?;
    let path = Path::new(output);
    let lower = output.to_ascii_lowercase();
    let tissue = dome_tissue(&params(&args)?)?;
    if lower.ends_with(".tif") || lower.ends_with(".tiff") {
        write_tiff(&tissue.volume, path)?;
    } else if lower.ends_with(".inr") || lower.ends_with(".inr.gz") {
        write_inr(&tissue.volume, path)?;
    } else {
        return Err(CliError::usage(format!(
            "{output}: unknown image extension (expected .tif, .tiff, .inr or .inr.gz)"
        )));
    }
    let [nx, ny, nz] = tissue.volume.shape();
    println!(
        "{output}: {nx}x{ny}x{nz} voxels, {} cells",
        tissue.volume.cell_count()
    );
    Ok(())
}
