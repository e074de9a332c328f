//! Corrupted label files never panic and never load as a wrong image silently: a few hundred
//! seeded mutations (truncations, byte flips, overwritten runs) of small INR, INR.GZ and
//! TIFF files written by the library, each loaded through `image::load`, with the outcome
//! each mutation must have:
//! - a truncated file of any format fails (Truncated or BadFormat);
//! - plain INR: a byte flipped in the data section loads the same shape with exactly the
//!   voxel holding that byte changed; a mutated header that loads announces exactly the
//!   payload the file holds (the reader refuses missing and extra data);
//! - INR.GZ: the gzip CRC catches changed data, so a mutated file that loads is the
//!   original image (only the unchecked gzip header bytes can change without an error);
//! - TIFF: a mutated file that loads has the original shape (every page is checked against
//!   the first, and the page count against the ImageJ `images=`).

use dracostem::ErrorKind;
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::image::{LabelVolume, LoadOptions, inr, load, tiff};
use dracostem::rng::Rng;
use std::path::{Path, PathBuf};

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dracostem-corruption-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One mutation of a file.
#[derive(Debug, Clone, Copy)]
enum Mutation {
    /// Keep the first `n` bytes (fewer than the file has).
    Truncate(usize),
    /// Flip bit `bit` of byte `at`.
    Flip { at: usize, bit: u32 },
    /// Overwrite up to 16 bytes from `start` with random bytes (mostly in the first 300
    /// bytes, where the headers are).
    Overwrite { start: usize, len: usize },
}

impl Mutation {
    fn draw(len: usize, rng: &mut Rng) -> Mutation {
        let below = |rng: &mut Rng, n: usize| rng.below(n as u64) as usize;
        match below(rng, 3) {
            0 => Mutation::Truncate(below(rng, len)),
            1 => Mutation::Flip {
                at: below(rng, len),
                bit: below(rng, 8) as u32,
            },
            _ => Mutation::Overwrite {
                start: below(rng, len.min(300)),
                len: 1 + below(rng, 16),
            },
        }
    }

    fn apply(self, bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
        let mut out = bytes.to_vec();
        match self {
            Mutation::Truncate(n) => out.truncate(n),
            Mutation::Flip { at, bit } => out[at] ^= 1 << bit,
            Mutation::Overwrite { start, len } => {
                for b in out.iter_mut().skip(start).take(len) {
                    *b = rng.below(256) as u8;
                }
            }
        }
        out
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Inr,
    InrGz,
    Tiff,
}

/// How many mutations of each outcome were seen, to show each expectation was exercised.
#[derive(Debug, Default)]
struct Tally {
    truncations: usize,
    data_flips: usize,
    loaded: usize,
    refused: usize,
}

/// The INR header length of the library's writer (one 256-byte block).
const INR_HEADER: usize = 256;

fn check_outcome(
    kind: Kind,
    mutation: Mutation,
    mutated: &[u8],
    original: &[u8],
    reference: &LabelVolume,
    result: dracostem::Result<LabelVolume>,
    tally: &mut Tally,
) {
    let what = format!("{kind:?} {mutation:?}");
    if mutated == original {
        // An overwrite that wrote the same bytes, or a no-op: the image is the original.
        assert_eq!(&result.expect(&what), reference, "{what}");
        return;
    }
    if let Mutation::Truncate(_) = mutation {
        tally.truncations += 1;
        let e = result.expect_err(&what);
        assert!(
            matches!(e.kind, ErrorKind::Truncated | ErrorKind::BadFormat),
            "{what}: {:?} {}",
            e.kind,
            e.message
        );
        return;
    }
    let bps = reference.data().bytes_per_sample();
    match (kind, mutation, result) {
        (Kind::Inr, Mutation::Flip { at, .. }, result) if at >= INR_HEADER => {
            tally.data_flips += 1;
            let v = result.unwrap_or_else(|e| panic!("{what}: {}", e.message));
            assert_eq!(v.shape(), reference.shape(), "{what}");
            let changed: Vec<usize> = (0..v.len())
                .filter(|&i| v.data().get(i) != reference.data().get(i))
                .collect();
            // Label 0 merges into the background 1, so a flip to 0 of a label-1 sample
            // shows no change; any other flip changes exactly that sample.
            let sample = (at - INR_HEADER) / bps;
            assert!(
                changed == vec![sample] || changed.is_empty() && reference.data().get(sample) == 1,
                "{what}: changed {changed:?}, expected [{sample}]"
            );
        }
        (_, _, Err(e)) => {
            tally.refused += 1;
            assert!(!e.message.is_empty(), "{what}");
        }
        (Kind::Inr, _, Ok(v)) => {
            tally.loaded += 1;
            let payload = v.len() * v.data().bytes_per_sample();
            assert_eq!(payload, mutated.len() - INR_HEADER, "{what}");
        }
        (Kind::InrGz, _, Ok(v)) => {
            tally.loaded += 1;
            assert_eq!(&v, reference, "{what}: a changed gzip stream loaded");
        }
        (Kind::Tiff, _, Ok(v)) => {
            tally.loaded += 1;
            assert_eq!(v.shape(), reference.shape(), "{what}");
        }
    }
}

fn check_mutations(original: &Path, kind: Kind, rounds: usize, seed: u64) -> Tally {
    let bytes = std::fs::read(original).unwrap();
    let reference = load(original, &LoadOptions::default()).unwrap();
    let mut rng = Rng::new(seed);
    let path = original.with_extension(format!(
        "mutated.{}",
        original.extension().unwrap().to_str().unwrap()
    ));
    let mut tally = Tally::default();
    for round in 0..rounds {
        let mutation = Mutation::draw(bytes.len(), &mut rng);
        let mutated = mutation.apply(&bytes, &mut rng);
        std::fs::write(&path, &mutated).unwrap();
        let result = std::panic::catch_unwind(|| load(&path, &LoadOptions::default()))
            .unwrap_or_else(|_| panic!("{kind:?} round {round} ({mutation:?}) panicked"));
        check_outcome(
            kind, mutation, &mutated, &bytes, &reference, result, &mut tally,
        );
    }
    tally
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
        (dir.join("tissue.inr"), Kind::Inr),
        (dir.join("tissue.inr.gz"), Kind::InrGz),
        (dir.join("tissue.tif"), Kind::Tiff),
    ];
    inr::write_inr(&volume, &files[0].0).unwrap();
    inr::write_inr(&volume, &files[1].0).unwrap();
    tiff::write_tiff(&volume, &files[2].0).unwrap();
    for (seed, (file, kind)) in files.iter().enumerate() {
        let tally = check_mutations(file, *kind, 300, seed as u64 + 1);
        eprintln!("{kind:?}: {tally:?}");
        assert!(tally.truncations > 50, "{kind:?}: {tally:?}");
        assert!(tally.refused > 0, "{kind:?}: {tally:?}");
        if *kind == Kind::Inr {
            assert!(tally.data_flips > 50, "{tally:?}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
