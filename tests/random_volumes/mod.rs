//! Seeded random small label volumes of every awkward kind, shared by the pipeline's
//! property test (`pipeline_properties.rs`) and the CLI test of STEM's refusal
//! (`cli_mesh.rs`): `case(family, seed)` builds one volume, deterministically.

#![allow(dead_code)]

use dracostem::image::{LabelData, LabelVolume};
use dracostem::rng::Rng;

/// The background label of every generated volume.
pub const BACKGROUND: u32 = 1;

/// The kinds of volume generated.
pub const FAMILIES: [&str; 10] = [
    "voronoi",
    "one-voxel cells",
    "cell with a hole",
    "label in pieces",
    "border cells",
    "single cell",
    "two cells",
    "no background",
    "all background",
    "flat",
];

/// A label volume of `shape` from a function of the voxel index.
fn volume(shape: [usize; 3], label: impl Fn(usize, usize, usize) -> u32) -> LabelVolume {
    let [nx, ny, nz] = shape;
    let mut data = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                data.push(label(i, j, k) as u16);
            }
        }
    }
    LabelVolume::new(shape, [1.0; 3], BACKGROUND, LabelData::U16(data)).unwrap()
}

/// `n` random seed points in the box `shape`, with labels from 2.
fn seeds(rng: &mut Rng, shape: [usize; 3], n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|_| {
            [
                rng.uniform(0.0, shape[0] as f64),
                rng.uniform(0.0, shape[1] as f64),
                rng.uniform(0.0, shape[2] as f64),
            ]
        })
        .collect()
}

/// Index of the seed nearest to voxel (i, j, k).
fn nearest(points: &[[f64; 3]], i: usize, j: usize, k: usize) -> usize {
    let p = [i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5];
    let d = |s: &[f64; 3]| (0..3).map(|a| (s[a] - p[a]).powi(2)).sum::<f64>();
    (0..points.len())
        .min_by(|&a, &b| d(&points[a]).total_cmp(&d(&points[b])))
        .unwrap()
}

/// Whether voxel (i, j, k) is inside the ellipsoid inscribed in `shape` (shrunk by `margin`).
fn inside(shape: [usize; 3], margin: f64, i: usize, j: usize, k: usize) -> bool {
    let p = [i, j, k];
    (0..3)
        .map(|a| {
            let c = shape[a] as f64 / 2.0;
            let r = (c - margin).max(0.5);
            ((p[a] as f64 + 0.5 - c) / r).powi(2)
        })
        .sum::<f64>()
        <= 1.0
}

/// Voronoi cells of `n` seeds in a ball of the box, background around.
fn voronoi_ball(rng: &mut Rng, shape: [usize; 3], n: usize, margin: f64) -> LabelVolume {
    let points = seeds(rng, shape, n);
    volume(shape, |i, j, k| {
        if inside(shape, margin, i, j, k) {
            2 + nearest(&points, i, j, k) as u32
        } else {
            BACKGROUND
        }
    })
}

/// The volume of `family` for `seed`.
pub fn case(family: &str, seed: u64) -> LabelVolume {
    let mut rng =
        Rng::new(seed * 1000 + FAMILIES.iter().position(|f| *f == family).unwrap() as u64);
    let size = |rng: &mut Rng, lo: u64, hi: u64| (lo + rng.below(hi - lo + 1)) as usize;
    match family {
        "voronoi" => {
            let s = [
                size(&mut rng, 10, 16),
                size(&mut rng, 10, 16),
                size(&mut rng, 8, 14),
            ];
            let n = size(&mut rng, 4, 14);
            voronoi_ball(&mut rng, s, n, 1.0)
        }
        "one-voxel cells" => {
            let s = [12, 12, 10];
            let base = voronoi_ball(&mut rng, s, 5, 1.0);
            let singles: Vec<usize> = (0..4)
                .map(|_| rng.below((12 * 12 * 10) as u64) as usize)
                .collect();
            volume(s, |i, j, k| {
                let idx = i + 12 * (j + 12 * k);
                match singles.iter().position(|&v| v == idx) {
                    Some(n) if base.label(i, j, k) != BACKGROUND => 100 + n as u32,
                    _ => base.label(i, j, k),
                }
            })
        }
        "cell with a hole" => {
            // A shell cell around an inner cell (or an inner pocket of background).
            let s = [14, 14, 12];
            let pocket = if rng.below(2) == 0 { BACKGROUND } else { 9 };
            let n = size(&mut rng, 2, 5);
            let base = voronoi_ball(&mut rng, s, n, 0.5);
            volume(s, |i, j, k| {
                let d = [i as f64 - 6.5, j as f64 - 6.5, k as f64 - 5.5];
                let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                if r < 2.0 {
                    pocket
                } else if r < 4.5 {
                    8
                } else {
                    base.label(i, j, k)
                }
            })
        }
        "label in pieces" => {
            let s = [14, 12, 10];
            let n = size(&mut rng, 5, 9);
            let points = seeds(&mut rng, s, n);
            // The last two seeds share a label.
            volume(s, |i, j, k| {
                if !inside(s, 1.0, i, j, k) {
                    return BACKGROUND;
                }
                let c = nearest(&points, i, j, k).min(n - 2);
                2 + c as u32
            })
        }
        "border cells" => {
            // The tissue fills the box except one corner: cells are cut by the box faces.
            let s = [
                size(&mut rng, 8, 14),
                size(&mut rng, 8, 14),
                size(&mut rng, 6, 10),
            ];
            let n = size(&mut rng, 3, 10);
            let points = seeds(&mut rng, s, n);
            volume(s, |i, j, k| {
                if i + j + k < 4 {
                    BACKGROUND
                } else {
                    2 + nearest(&points, i, j, k) as u32
                }
            })
        }
        "single cell" => {
            let s = [
                size(&mut rng, 3, 10),
                size(&mut rng, 3, 10),
                size(&mut rng, 3, 10),
            ];
            volume(s, |i, j, k| {
                if inside(s, 0.5, i, j, k) {
                    2
                } else {
                    BACKGROUND
                }
            })
        }
        "two cells" => {
            let s = [
                size(&mut rng, 6, 12),
                size(&mut rng, 6, 12),
                size(&mut rng, 4, 10),
            ];
            voronoi_ball(&mut rng, s, 2, 0.5)
        }
        "no background" => {
            let s = [
                size(&mut rng, 6, 12),
                size(&mut rng, 6, 12),
                size(&mut rng, 6, 12),
            ];
            let n = size(&mut rng, 2, 10);
            let points = seeds(&mut rng, s, n);
            volume(s, |i, j, k| 2 + nearest(&points, i, j, k) as u32)
        }
        "all background" => {
            let s = [
                size(&mut rng, 1, 8),
                size(&mut rng, 1, 8),
                size(&mut rng, 1, 8),
            ];
            volume(s, |_, _, _| BACKGROUND)
        }
        "flat" => {
            let s = [size(&mut rng, 6, 16), size(&mut rng, 6, 16), 1];
            let n = size(&mut rng, 1, 8);
            let points = seeds(&mut rng, s, n);
            let margin = rng.below(2) == 0;
            volume(s, |i, j, k| {
                if margin && !inside([s[0], s[1], 3], 0.5, i, j, k + 1) {
                    BACKGROUND
                } else {
                    2 + nearest(&points, i, j, k) as u32
                }
            })
        }
        other => panic!("unknown family {other}"),
    }
}
