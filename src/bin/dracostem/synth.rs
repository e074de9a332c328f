//! `dracostem synth -o OUT`: writes a generated tissue (a power diagram in a dome,
//! image::synth) as TIFF (.tif/.tiff) or INR (.inr, .inr.gz).

use crate::args::{Preset, SynthArgs};
use crate::{CliError, CliResult};
use dracostem::image::inr::write_inr;
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::image::tiff::write_tiff;

fn params(args: &SynthArgs) -> SynthParams {
    let mut p = match args.preset {
        Preset::Default => SynthParams {
            seed: args.seed,
            ..SynthParams::default()
        },
        Preset::Hard => SynthParams::hard(args.seed),
    };
    if let Some(shape) = args.shape {
        p.shape = shape;
    }
    if let Some(v) = args.voxel_size {
        p.voxel_size = [v; 3];
    }
    if let Some(v) = args.cell_size {
        p.cell_size = v;
    }
    if let Some(v) = args.weight_spread {
        p.weight_spread = v;
    }
    if let Some(a) = args.anisotropy {
        p.anisotropy = a;
    }
    if let Some(v) = args.warp {
        p.warp_amplitude = v;
    }
    if let Some(v) = args.base_z {
        p.base_z = v;
    }
    p
}

/// Runs `synth`.
pub fn run(args: &SynthArgs) -> CliResult {
    let path = args.output.as_path();
    let lower = path.to_string_lossy().to_ascii_lowercase();
    let is_tiff = lower.ends_with(".tif") || lower.ends_with(".tiff");
    let is_inr = lower.ends_with(".inr") || lower.ends_with(".inr.gz");
    if !(is_tiff || is_inr) {
        return Err(CliError::usage(format!(
            "{}: unknown image extension (expected .tif, .tiff, .inr or .inr.gz)",
            path.display()
        )));
    }
    let tissue = dome_tissue(&params(args))?;
    if is_tiff {
        write_tiff(&tissue.volume, path)?;
    } else {
        write_inr(&tissue.volume, path)?;
    }
    let [nx, ny, nz] = tissue.volume.shape();
    println!(
        "{}: {nx}x{ny}x{nz} voxels, {} cells",
        path.display(),
        tissue.volume.cell_count()
    );
    Ok(())
}
