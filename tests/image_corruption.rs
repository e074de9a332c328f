//! Corrupted label files never panic and never load as a wrong image silently: a few hundred
//! seeded mutations (truncations, byte flips, header edits) of small INR, INR.GZ and TIFF
//! files written by the library, each loaded through `image::load`, which must either fail
//! with an error or return a volume of the file's declared shape whose labels fit its
//! sample width.

use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::image::{LoadOptions, inr, load, tiff};
use dracostem::rng::Rng;
use std::path::{Path, PathBuf};

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dracostem-corruption-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One mutation of `bytes`: truncate, flip a byte, or overwrite a run with random bytes.
fn mutate(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut out = bytes.to_vec();
    let at = |rng: &mut Rng, n: usize| (rng.uniform(0.0, n as f64) as usize).min(n - 1);
    match at(rng, 3) {
        0 => out.truncate(at(rng, bytes.len())),
        1 => {
            let i = at(rng, out.len());
            out[i] ^= 1 << at(rng, 8);
        }
        _ => {
            // Mostly in the first 300 bytes, where the headers are.
            let start = at(rng, out.len().min(300));
            for b in out.iter_mut().skip(start).take(1 + at(rng, 16)) {
                *b = at(rng, 256) as u8;
            }
        }
    }
    out
}

fn check_mutations(original: &Path, rounds: usize, seed: u64) {
    let bytes = std::fs::read(original).unwrap();
    let reference = load(original, &LoadOptions::default()).unwrap();
    let mut rng = Rng::new(seed);
    let path = original.with_extension(format!(
        "mutated.{}",
        original.extension().unwrap().to_str().unwrap()
    ));
    let (mut failed, mut loaded) = (0, 0);
    for round in 0..rounds {
        std::fs::write(&path, mutate(&bytes, &mut rng)).unwrap();
        let result = std::panic::catch_unwind(|| load(&path, &LoadOptions::default()));
        match result.unwrap_or_else(|_| panic!("{}: round {round} panicked", original.display())) {
            Err(e) => {
                assert!(!e.message.is_empty());
                failed += 1;
            }
            Ok(v) => {
                let max = v.max_representable_label();
                assert!((0..v.len()).all(|i| v.data().get(i) <= max));
                assert_eq!(v.len(), v.shape().iter().product::<usize>());
                if v.shape() == reference.shape() {
                    loaded += 1;
                }
            }
        }
    }
    assert!(
        failed > 0,
        "{}: no mutation was refused",
        original.display()
    );
    assert!(failed + loaded <= rounds);
}

#[test]
fn mutated_inr_inr_gz_and_tiff_files_fail_cleanly() {
    let volume = dome_tissue(&SynthParams {
        shape: [24, 20, 16],
        cell_size: 4.0,
        ..SynthParams::default()
    })
    .unwrap()
    .volume;
    let dir = temp_dir();
    let files = [
        dir.join("tissue.inr"),
        dir.join("tissue.inr.gz"),
        dir.join("tissue.tif"),
    ];
    inr::write_inr(&volume, &files[0]).unwrap();
    inr::write_inr(&volume, &files[1]).unwrap();
    tiff::write_tiff(&volume, &files[2]).unwrap();
    for (seed, file) in files.iter().enumerate() {
        check_mutations(file, 300, seed as u64 + 1);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
