//! The built-in demo tissue: a generated dome of about 60 cells (image::synth defaults).

use dracostem::Result;
use dracostem::image::LabelVolume;
use dracostem::image::synth::{SynthParams, dome_tissue};

/// The demo tissue for `seed` (64×64×48 voxels of 0.5 µm, background 1).
pub fn demo_tissue(seed: u64) -> Result<LabelVolume> {
    let params = SynthParams {
        seed: seed.max(1),
        ..SynthParams::default()
    };
    Ok(dome_tissue(&params)?.volume)
}
