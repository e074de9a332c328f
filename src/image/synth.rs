//! Synthetic tissues for tests, demos and calibration, with a seed for reproducibility.
//!
//! * [`dome_tissue`]: a power diagram (weighted Voronoi) of seeds filling a meristem-like
//!   dome — a sphere cap cut flat at `base_z` (0 = the tissue touches the z = 0 face like a
//!   cropped stack). Knobs make it as hard as real tissue for a plain Delaunay of the
//!   barycenters: weight spread (unequal cell sizes), anisotropy (cells flattened along an
//!   axis) and a smooth spatial warp (curved walls).
//! * [`sphere_tissue`]: the reference's `sphere_tissue_image` — a centre ball (label 2) in
//!   one or more shells of cells spread on spheres by repulsion, background 1.
//!
//! Labels: background 1, cells numbered consecutively from 2 in seed order; seeds that end
//! up with no voxel are dropped, so every returned seed's label exists in the volume.
//! Labelling is parallel over z-slices and deterministic; it uses [`PowerGrid`] buckets,
//! not a scan of every seed per voxel.

use rayon::prelude::*;

use super::power_grid::PowerGrid;
use super::{LabelData, LabelVolume};
use crate::rng::Rng;
use crate::{Error, ErrorKind, Result};

/// The background label of synthetic tissues.
pub const SYNTH_BACKGROUND: u32 = 1;

/// A cell seed of a synthetic tissue.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seed {
    /// The cell's label in the volume.
    pub label: u32,
    /// Seed position (µm), before the warp (the warped cell surrounds it only roughly).
    pub position: [f64; 3],
    /// Power-diagram weight (µm², in the anisotropy-scaled space).
    pub weight: f64,
}

/// A generated tissue: the label volume and the seeds of its cells.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTissue {
    /// The label image (background [`SYNTH_BACKGROUND`], cells from 2).
    pub volume: LabelVolume,
    /// One seed per cell present in the volume, in label order.
    pub seeds: Vec<Seed>,
}

/// Parameters of [`dome_tissue`]. All lengths in µm unless said otherwise.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthParams {
    /// Random seed: same parameters and seed, same tissue.
    pub seed: u64,
    /// Image size [nx, ny, nz] in voxels.
    pub shape: [usize; 3],
    /// Voxel size [vx, vy, vz].
    pub voxel_size: [f64; 3],
    /// Minimum distance between seeds (in the anisotropy-scaled space), ≈ the cell diameter.
    pub cell_size: f64,
    /// Weight spread: weights are uniform in [0, `weight_spread`·`cell_size`²). 0 gives a
    /// plain Voronoi diagram; larger values make cell sizes more unequal.
    pub weight_spread: f64,
    /// Relative cell extent along x, y, z (1 = isotropic; e.g. z 0.6 flattens cells along z).
    /// Distances are measured on (x/ax, y/ay, z/az).
    pub anisotropy: [f64; 3],
    /// Amplitude of the smooth warp of the cell partition (0 = flat walls).
    pub warp_amplitude: f64,
    /// Wavelength of the warp's sine waves.
    pub warp_wavelength: f64,
    /// Dome radius as a fraction of half the smaller of the x and y extents.
    pub dome_radius: f64,
    /// Gap between the dome top and the top face, as a fraction of the z extent.
    pub dome_top_margin: f64,
    /// Height of the flat cut at the bottom of the dome, as a fraction of the z extent;
    /// 0 makes the tissue touch the z = 0 face (cells cut open there, like a cropped stack).
    pub base_z: f64,
    /// Thickness (µm) of an L1 layer of flattened cells under the dome's spherical surface
    /// (0 = no layer). Its seeds lie on the sphere at half that depth, `cell_size` apart, and
    /// own the voxels within `l1_thickness` of the surface; the inner seeds fill the rest.
    pub l1_thickness: f64,
}

impl Default for SynthParams {
    /// A small quick tissue for unit tests: 64×64×48 voxels of 0.5 µm, about 60 cells,
    /// isotropic, no warp, a little weight spread, the dome standing 2 µm above z = 0.
    fn default() -> Self {
        SynthParams {
            seed: 1,
            shape: [64, 64, 48],
            voxel_size: [0.5; 3],
            cell_size: 5.3,
            weight_spread: 0.1,
            anisotropy: [1.0; 3],
            warp_amplitude: 0.0,
            warp_wavelength: 15.0,
            dome_radius: 0.95,
            dome_top_margin: 0.05,
            base_z: 0.1,
            l1_thickness: 0.0,
        }
    }
}

impl SynthParams {
    /// A harder tissue (about 350 cells at 160×160×128 voxels of 0.25 µm): cells flattened
    /// along z (0.7), unequal (weight spread 0.35), walls warped by a third of a cell over
    /// 2.5 cells, the dome touching the z = 0 face. The DRACO calibration tunes these knobs.
    pub fn hard(seed: u64) -> Self {
        SynthParams {
            seed,
            shape: [160, 160, 128],
            voxel_size: [0.25; 3],
            cell_size: 4.2,
            weight_spread: 0.35,
            anisotropy: [1.0, 1.0, 0.7],
            warp_amplitude: 1.4,
            warp_wavelength: 10.5,
            dome_radius: 0.95,
            dome_top_margin: 0.04,
            base_z: 0.0,
            l1_thickness: 0.0,
        }
    }

    /// [`SynthParams::hard`] with an L1 layer of flattened cells 0.6 cell sizes thick under
    /// the dome surface, like a shoot apical meristem's epidermis.
    pub fn meristem(seed: u64) -> Self {
        let hard = SynthParams::hard(seed);
        SynthParams {
            l1_thickness: 0.6 * hard.cell_size,
            ..hard
        }
    }

    /// A meristem-like tissue of about `cells` cells for benchmarks: the
    /// [`SynthParams::meristem`] dome (cells of 4.2 µm with an L1 layer) sampled at
    /// 0.35 µm, so that a cell is about 12 voxels across, with the image box scaled so that
    /// the dome holds about `cells` cells (±15 %; the generated count is exact in
    /// [`SynthTissue::seeds`]). 100,000 cells take about 4·10⁸ voxels (32-bit labels).
    pub fn meristem_cells(cells: usize, seed: u64) -> Self {
        /// Cells of [`SynthParams::meristem`] in its 160×160×128 box of 0.25 µm voxels.
        const REFERENCE_CELLS: f64 = 350.0;
        const VOXEL: f64 = 0.35;
        let base = SynthParams::meristem(seed);
        let scale = (cells.max(1) as f64 / REFERENCE_CELLS).cbrt() * base.voxel_size[0] / VOXEL;
        SynthParams {
            shape: base
                .shape
                .map(|n| ((n as f64 * scale).round() as usize).max(8)),
            voxel_size: [VOXEL; 3],
            ..base
        }
    }

    fn validate(&self) -> Result<()> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if self.shape.contains(&0) {
            return Err(Error::invalid(format!(
                "synthetic tissue shape {:?} has a zero",
                self.shape
            )));
        }
        super::voxel_count(self.shape)?;
        let checks = [
            (self.voxel_size.iter().all(|&v| positive(v)), "voxel_size"),
            (positive(self.cell_size), "cell_size"),
            (
                self.weight_spread.is_finite() && self.weight_spread >= 0.0,
                "weight_spread",
            ),
            (self.anisotropy.iter().all(|&v| positive(v)), "anisotropy"),
            (
                self.warp_amplitude.is_finite() && self.warp_amplitude >= 0.0,
                "warp_amplitude",
            ),
            (positive(self.warp_wavelength), "warp_wavelength"),
            (positive(self.dome_radius), "dome_radius"),
            (
                (0.0..1.0).contains(&self.dome_top_margin),
                "dome_top_margin",
            ),
            ((0.0..1.0).contains(&self.base_z), "base_z"),
            (
                self.l1_thickness.is_finite() && self.l1_thickness >= 0.0,
                "l1_thickness",
            ),
        ];
        for (ok, name) in checks {
            if !ok {
                return Err(Error::invalid(format!(
                    "synthetic tissue parameter {name} is out of range: {self:?}"
                )));
            }
        }
        Ok(())
    }
}

/// The dome in µm: a ball cut by the plane z = `base`.
#[derive(Debug, Clone, Copy)]
struct Dome {
    center: [f64; 3],
    radius: f64,
    base: f64,
}

impl Dome {
    fn of(p: &SynthParams) -> Self {
        let ext: [f64; 3] = std::array::from_fn(|a| (p.shape[a] - 1) as f64 * p.voxel_size[a]);
        let radius = p.dome_radius * 0.5 * ext[0].min(ext[1]);
        let top = ext[2] * (1.0 - p.dome_top_margin);
        Dome {
            center: [ext[0] / 2.0, ext[1] / 2.0, top - radius],
            radius,
            base: ext[2] * p.base_z,
        }
    }

    fn contains(&self, x: [f64; 3]) -> bool {
        let d: f64 = (0..3).map(|a| (x[a] - self.center[a]).powi(2)).sum();
        x[2] >= self.base && d <= self.radius * self.radius
    }

    /// Bounding box of the dome.
    fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let lo = [
            self.center[0] - self.radius,
            self.center[1] - self.radius,
            self.base.max(self.center[2] - self.radius),
        ];
        let hi = [
            self.center[0] + self.radius,
            self.center[1] + self.radius,
            self.center[2] + self.radius,
        ];
        (lo, hi)
    }
}

/// A smooth displacement field: per component, a sum of three sine waves of random
/// directions and phases with wavelength λ, scaled so each component has RMS `amplitude`/√3·…
#[derive(Debug, Clone)]
struct Warp {
    amplitude: f64,
    waves: [[([f64; 3], f64); 3]; 3],
}

impl Warp {
    fn new(rng: &mut Rng, amplitude: f64, wavelength: f64) -> Self {
        let k = std::f64::consts::TAU / wavelength;
        let waves = std::array::from_fn(|_| {
            std::array::from_fn(|_| {
                let dir = random_unit_vector(rng);
                (
                    [dir[0] * k, dir[1] * k, dir[2] * k],
                    rng.uniform(0.0, std::f64::consts::TAU),
                )
            })
        });
        Warp { amplitude, waves }
    }

    /// The warped positions of the `n` voxel centres (i·dx, y, z), i = 0..n, computed with
    /// the angle-addition recurrence along the row instead of one sine per voxel and wave.
    fn row(&self, dx: f64, y: f64, z: f64, n: usize) -> Vec<[f64; 3]> {
        let mut out: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 * dx, y, z]).collect();
        if self.amplitude == 0.0 {
            return out;
        }
        let scale = self.amplitude / 3.0f64.sqrt();
        for (c, waves) in self.waves.iter().enumerate() {
            for (k, phase) in waves {
                let (mut s, mut co) = (k[1] * y + k[2] * z + phase).sin_cos();
                let (sd, cd) = (k[0] * dx).sin_cos();
                for p in out.iter_mut() {
                    p[c] += scale * s;
                    (s, co) = (s * cd + co * sd, co * cd - s * sd);
                }
            }
        }
        out
    }
}

fn random_unit_vector(rng: &mut Rng) -> [f64; 3] {
    loop {
        let v = [rng.normal(), rng.normal(), rng.normal()];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if n > 1e-9 {
            return [v[0] / n, v[1] / n, v[2] / n];
        }
    }
}

/// Generates a dome tissue (see the module doc and [`SynthParams`]).
pub fn dome_tissue(params: &SynthParams) -> Result<SynthTissue> {
    params.validate()?;
    let dome = Dome::of(params);
    if dome.radius <= 0.0 || dome.center[2] + dome.radius <= dome.base {
        return Err(Error::invalid(format!(
            "synthetic dome is empty: {params:?}"
        )));
    }
    let t = params.l1_thickness;
    let inner = Dome {
        radius: dome.radius - t,
        ..dome
    };
    if inner.radius <= 0.0 || inner.center[2] + inner.radius <= inner.base {
        return Err(Error::invalid(format!(
            "synthetic dome: the L1 layer of {t} µm leaves no inner tissue: {params:?}"
        )));
    }
    let mut rng = Rng::new(params.seed);
    let scale = params.anisotropy;
    let to_metric = |x: [f64; 3]| [x[0] / scale[0], x[1] / scale[1], x[2] / scale[2]];
    let mut positions = sample_seeds(&mut rng, &inner, params.cell_size, &to_metric)?;
    let n_inner = positions.len();
    if t > 0.0 {
        positions.extend(sample_shell_seeds(&mut rng, &dome, t, params.cell_size));
    }
    let weights: Vec<f64> = positions
        .iter()
        .map(|_| rng.next_f64() * params.weight_spread * params.cell_size * params.cell_size)
        .collect();
    let warp = Warp::new(&mut rng, params.warp_amplitude, params.warp_wavelength);
    let (lo, hi) = dome.bounds();
    let margin = 2.0 * params.warp_amplitude;
    let lo = lo.map(|v| v - margin);
    let hi = hi.map(|v| v + margin);
    let sites: Vec<[f64; 3]> = positions[..n_inner].iter().map(|&x| to_metric(x)).collect();
    let grid = PowerGrid::new(
        &sites,
        &weights[..n_inner],
        to_metric(lo),
        to_metric(hi),
        0.5 * params.cell_size,
    );
    let l1_grid = (positions.len() > n_inner).then(|| {
        PowerGrid::new(
            &positions[n_inner..],
            &weights[n_inner..],
            lo,
            hi,
            0.5 * params.cell_size,
        )
    });
    let [vx, vy, vz] = params.voxel_size;
    let owner = label_rows(params.shape, |j, k, row| {
        let (y, z) = (j as f64 * vy, k as f64 * vz);
        let warped = warp.row(vx, y, z, row.len());
        for (i, (out, w)) in row.iter_mut().zip(&warped).enumerate() {
            let x = [i as f64 * vx, y, z];
            if !dome.contains(x) {
                continue;
            }
            *out = match &l1_grid {
                Some(l1) if !inner.contains(x) => n_inner as u32 + l1.nearest(*w),
                _ => grid.nearest(to_metric(*w)),
            };
        }
    });
    assemble(params.shape, params.voxel_size, owner, &positions, &weights)
}

/// Dart throwing on the sphere at depth `thickness`/2 under the dome surface (above its
/// base), `spacing` apart, until many consecutive throws fail.
fn sample_shell_seeds(rng: &mut Rng, dome: &Dome, thickness: f64, spacing: f64) -> Vec<[f64; 3]> {
    let radius = dome.radius - 0.5 * thickness;
    let mut seeds: Vec<[f64; 3]> = Vec::new();
    let mut failures = 0;
    let mut throws = 0u64;
    while failures < 3000 && throws < MAX_THROWS {
        throws += 1;
        let d = random_unit_vector(rng);
        let x: [f64; 3] = std::array::from_fn(|a| dome.center[a] + radius * d[a]);
        if x[2] < dome.base {
            continue;
        }
        let free = seeds
            .iter()
            .all(|s| (0..3).map(|a| (s[a] - x[a]).powi(2)).sum::<f64>() >= spacing * spacing);
        if free {
            seeds.push(x);
            failures = 0;
        } else {
            failures += 1;
        }
    }
    seeds
}

/// Upper bound on dart throws, whatever the dome shape.
const MAX_THROWS: u64 = 20_000_000;

/// Dart throwing inside the dome with a minimum distance of `spacing` measured after
/// `to_metric`, until many consecutive throws fail.
fn sample_seeds(
    rng: &mut Rng,
    dome: &Dome,
    spacing: f64,
    to_metric: &impl Fn([f64; 3]) -> [f64; 3],
) -> Result<Vec<[f64; 3]>> {
    let (lo, hi) = dome.bounds();
    let mlo = to_metric(lo);
    let mhi = to_metric(hi);
    let dims: [usize; 3] =
        std::array::from_fn(|a| (((mhi[a] - mlo[a]) / spacing).ceil() as usize).max(1));
    let buckets = dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
    let Some(buckets) = buckets.filter(|&b| b <= 1 << 24) else {
        return Err(Error::invalid(format!(
            "synthetic tissue: cell size {spacing} µm is too small for the dome (too many cells)"
        )));
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); buckets];
    let bucket = |m: [f64; 3]| -> [usize; 3] {
        std::array::from_fn(|a| (((m[a] - mlo[a]) / spacing) as usize).min(dims[a] - 1))
    };
    let mut seeds: Vec<[f64; 3]> = Vec::new();
    let mut metric: Vec<[f64; 3]> = Vec::new();
    let max_failures = 3000;
    let mut failures = 0;
    let mut throws = 0u64;
    while failures < max_failures && throws < MAX_THROWS {
        throws += 1;
        let x: [f64; 3] = std::array::from_fn(|a| rng.uniform(lo[a], hi[a]));
        if !dome.contains(x) {
            continue;
        }
        let m = to_metric(x);
        let b = bucket(m);
        let mut free = true;
        'search: for z in b[2].saturating_sub(1)..=(b[2] + 1).min(dims[2] - 1) {
            for y in b[1].saturating_sub(1)..=(b[1] + 1).min(dims[1] - 1) {
                for xb in b[0].saturating_sub(1)..=(b[0] + 1).min(dims[0] - 1) {
                    for &i in &grid[xb + dims[0] * (y + dims[1] * z)] {
                        let o = metric[i as usize];
                        let d2: f64 = (0..3).map(|a| (o[a] - m[a]).powi(2)).sum();
                        if d2 < spacing * spacing {
                            free = false;
                            break 'search;
                        }
                    }
                }
            }
        }
        if free {
            grid[b[0] + dims[0] * (b[1] + dims[1] * b[2])].push(seeds.len() as u32);
            seeds.push(x);
            metric.push(m);
            failures = 0;
        } else {
            failures += 1;
        }
    }
    if seeds.is_empty() {
        return Err(Error::new(
            ErrorKind::NoCells,
            "synthetic tissue: no seed fits in the dome",
        ));
    }
    Ok(seeds)
}

/// For every voxel, the seed index owning it (`u32::MAX` for background): `fill_row(j, k,
/// row)` fills the x-row (j, k), pre-set to `u32::MAX`; rows run in parallel over z slices.
fn label_rows(shape: [usize; 3], fill_row: impl Fn(usize, usize, &mut [u32]) + Sync) -> Vec<u32> {
    let [nx, ny, nz] = shape;
    let mut owner = vec![u32::MAX; nx * ny * nz];
    owner
        .par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, slice)| {
            for (j, row) in slice.chunks_mut(nx).enumerate() {
                fill_row(j, k, row);
            }
        });
    owner
}

/// Relabels the seed owners consecutively from 2 (dropping seeds without voxels) and builds
/// the volume (16-bit labels when they fit, else 32-bit, relabelled in place).
fn assemble(
    shape: [usize; 3],
    voxel_size: [f64; 3],
    mut owner: Vec<u32>,
    positions: &[[f64; 3]],
    weights: &[f64],
) -> Result<SynthTissue> {
    let mut used = vec![false; positions.len()];
    owner
        .iter()
        .filter(|&&o| o != u32::MAX)
        .for_each(|&o| used[o as usize] = true);
    let mut label_of = vec![SYNTH_BACKGROUND; positions.len()];
    let mut seeds = Vec::new();
    for (i, _) in used.iter().enumerate().filter(|(_, u)| **u) {
        let label = seeds.len() as u32 + 2;
        label_of[i] = label;
        seeds.push(Seed {
            label,
            position: positions[i],
            weight: weights[i],
        });
    }
    if seeds.is_empty() {
        return Err(Error::new(
            ErrorKind::NoCells,
            "synthetic tissue has no cell voxel",
        ));
    }
    let map = |o: u32| {
        if o == u32::MAX {
            SYNTH_BACKGROUND
        } else {
            label_of[o as usize]
        }
    };
    let data = if seeds.len() + 2 <= u16::MAX as usize {
        LabelData::U16(owner.par_iter().map(|&o| map(o) as u16).collect())
    } else {
        owner.par_iter_mut().for_each(|o| *o = map(*o));
        LabelData::U32(owner)
    };
    let volume = LabelVolume::new(shape, voxel_size, SYNTH_BACKGROUND, data)?;
    Ok(SynthTissue { volume, seeds })
}

/// Parameters of [`sphere_tissue`], after the reference's `sphere_tissue_image`.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereParams {
    /// Random seed.
    pub seed: u64,
    /// Image side in voxels (the image is `size`³).
    pub size: usize,
    /// Cells in the first shell; shell l holds `n_points`·(l+1)² cells.
    pub n_points: usize,
    /// Number of shells of cells around the centre ball.
    pub n_layers: usize,
    /// Isotropic voxel size (µm); the reference uses 60 / `size`.
    pub voxel_size: f64,
}

impl Default for SphereParams {
    /// The reference defaults: 100³ voxels of 0.6 µm, 12 cells in one shell.
    fn default() -> Self {
        SphereParams {
            seed: 1,
            size: 100,
            n_points: 12,
            n_layers: 1,
            voxel_size: 0.6,
        }
    }
}

/// The reference's layered sphere: centre ball label 2 (radius size/(4(n+1)) voxels), shells
/// of cells up to radius (n+1)·size/(2(n+2)), background 1 outside. The shell-l points lie on
/// a sphere between those radii, spread by repulsion; each voxel takes its nearest point.
/// Labels are 2 for the ball then consecutive in shell order.
pub fn sphere_tissue(params: &SphereParams) -> Result<SynthTissue> {
    let SphereParams {
        seed,
        size,
        n_points,
        n_layers,
        voxel_size,
    } = *params;
    if size < 4 || n_points == 0 || n_layers == 0 || !(voxel_size.is_finite() && voxel_size > 0.0) {
        return Err(Error::invalid(format!(
            "invalid sphere tissue parameters {params:?}"
        )));
    }
    let n = n_layers as f64;
    let s = size as f64;
    let center = [s / 2.0 * voxel_size; 3];
    let inner = s / (4.0 * (n + 1.0)) * voxel_size;
    let outer = (n + 1.0) * s / (2.0 * (n + 2.0)) * voxel_size;
    let mut rng = Rng::new(seed);
    let mut points = vec![center];
    for l in 0..n_layers {
        let radius = inner + (l as f64 + 0.5) * (outer - inner) / n;
        for d in spread_on_sphere(&mut rng, n_points * (l + 1) * (l + 1)) {
            points.push(std::array::from_fn(|a| center[a] + radius * d[a]));
        }
    }
    // The centre point is not a site: the ball is defined by its radius.
    let grid = PowerGrid::new(
        &points[1..],
        &vec![0.0; points.len() - 1],
        [0.0; 3],
        [s * voxel_size; 3],
        (outer - inner) / n,
    );
    let owner = label_rows([size; 3], |j, k, row| {
        for (i, out) in row.iter_mut().enumerate() {
            let x = [i, j, k].map(|c| c as f64 * voxel_size);
            let r2: f64 = (0..3).map(|a| (x[a] - center[a]).powi(2)).sum();
            if r2 <= inner * inner {
                *out = 0;
            } else if r2 <= outer * outer {
                *out = grid.nearest(x) + 1;
            }
        }
    });
    let weights = vec![0.0; points.len()];
    assemble([size; 3], [voxel_size; 3], owner, &points, &weights)
}

/// `count` unit vectors spread by 200 iterations of Coulomb repulsion with re-projection.
fn spread_on_sphere(rng: &mut Rng, count: usize) -> Vec<[f64; 3]> {
    let mut p: Vec<[f64; 3]> = (0..count).map(|_| random_unit_vector(rng)).collect();
    let spacing = (4.0 * std::f64::consts::PI / count as f64).sqrt();
    let iterations = 200;
    for it in 0..iterations {
        let forces: Vec<[f64; 3]> = (0..count)
            .map(|i| {
                let mut f = [0.0; 3];
                for j in (0..count).filter(|&j| j != i) {
                    let d: [f64; 3] = std::array::from_fn(|a| p[i][a] - p[j][a]);
                    let r2 = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).max(1e-12);
                    let inv = 1.0 / (r2 * r2.sqrt());
                    (0..3).for_each(|a| f[a] += d[a] * inv);
                }
                // Tangential part only.
                let radial = f[0] * p[i][0] + f[1] * p[i][1] + f[2] * p[i][2];
                std::array::from_fn(|a| f[a] - radial * p[i][a])
            })
            .collect();
        let max_f = forces
            .iter()
            .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
            .fold(0.0, f64::max);
        if max_f < 1e-12 {
            break;
        }
        let step = spacing * (0.1 - 0.09 * it as f64 / iterations as f64) / max_f;
        for (q, f) in p.iter_mut().zip(&forces) {
            let moved: [f64; 3] = std::array::from_fn(|a| q[a] + step * f[a]);
            let norm = (moved[0] * moved[0] + moved[1] * moved[1] + moved[2] * moved[2]).sqrt();
            *q = std::array::from_fn(|a| moved[a] / norm);
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::{BTreeMap, BTreeSet};

    /// Per label: voxel count and the extents (max − min index + 1) along each axis.
    fn label_boxes(v: &LabelVolume) -> BTreeMap<u32, (usize, [usize; 3], [usize; 3])> {
        let [nx, ny, nz] = v.shape();
        let mut boxes = BTreeMap::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let e = boxes
                        .entry(v.label(i, j, k))
                        .or_insert((0, [i, j, k], [i, j, k]));
                    e.0 += 1;
                    for (a, c) in [i, j, k].into_iter().enumerate() {
                        e.1[a] = e.1[a].min(c);
                        e.2[a] = e.2[a].max(c);
                    }
                }
            }
        }
        boxes
    }

    fn neighbours_of(v: &LabelVolume, label: u32) -> BTreeSet<u32> {
        let [nx, ny, nz] = v.shape();
        let mut out = BTreeSet::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let here = v.label(i, j, k);
                    for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        let (a, b, c) = (i + di, j + dj, k + dk);
                        if a < nx && b < ny && c < nz {
                            let there = v.label(a, b, c);
                            if here == label && there != label {
                                out.insert(there);
                            } else if there == label && here != label {
                                out.insert(here);
                            }
                        }
                    }
                }
            }
        }
        out
    }

    #[test]
    fn default_dome_is_deterministic_and_has_about_sixty_cells() {
        let p = SynthParams::default();
        let a = dome_tissue(&p).unwrap();
        let b = dome_tissue(&p).unwrap();
        assert_eq!(a, b);
        let c = dome_tissue(&SynthParams {
            seed: 2,
            ..p.clone()
        })
        .unwrap();
        assert_ne!(a.volume, c.volume);
        let n = a.volume.cell_count();
        assert!((40..=90).contains(&n), "{n} cells");
        assert_eq!(n, a.seeds.len());
        let labels = a.volume.distinct_labels();
        assert_eq!(labels, (1..=n as u32 + 1).collect::<Vec<_>>());
        for (s, label) in a.seeds.iter().zip(2..) {
            assert_eq!(s.label, label);
        }
    }

    #[test]
    fn background_is_exactly_outside_the_dome() {
        let p = SynthParams {
            warp_amplitude: 1.0,
            ..SynthParams::default()
        };
        let t = dome_tissue(&p).unwrap();
        let dome = Dome::of(&p);
        let [nx, ny, nz] = p.shape;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let inside = dome.contains(t.volume.position(i, j, k));
                    assert_eq!(
                        t.volume.label(i, j, k) != SYNTH_BACKGROUND,
                        inside,
                        "{i} {j} {k}"
                    );
                }
            }
        }
        // base_z = 0.1: the bottom slice is background; base_z = 0: cells touch z = 0.
        assert!((0..nx * ny).all(|i| t.volume.data().get(i) == SYNTH_BACKGROUND));
        let touching = dome_tissue(&SynthParams {
            base_z: 0.0,
            ..SynthParams::default()
        })
        .unwrap();
        assert!((0..nx * ny).any(|i| touching.volume.data().get(i) != SYNTH_BACKGROUND));
    }

    #[test]
    fn unwarped_unweighted_cells_are_voronoi_cells_of_their_seeds() {
        let p = SynthParams {
            weight_spread: 0.0,
            ..SynthParams::default()
        };
        let t = dome_tissue(&p).unwrap();
        let [nx, ny, nz] = p.shape;
        let mut checked = 0;
        for k in (0..nz).step_by(3) {
            for j in (0..ny).step_by(3) {
                for i in (0..nx).step_by(3) {
                    let l = t.volume.label(i, j, k);
                    if l == SYNTH_BACKGROUND {
                        continue;
                    }
                    let x = t.volume.position(i, j, k);
                    let d2 =
                        |s: &Seed| -> f64 { (0..3).map(|a| (x[a] - s.position[a]).powi(2)).sum() };
                    let own = d2(&t.seeds[l as usize - 2]);
                    assert!(t.seeds.iter().all(|s| d2(s) >= own - 1e-9));
                    checked += 1;
                }
            }
        }
        assert!(checked > 1000);
    }

    #[test]
    fn anisotropy_flattens_cells_along_z() {
        let mean_ratio = |p: &SynthParams| {
            let t = dome_tissue(p).unwrap();
            let boxes = label_boxes(&t.volume);
            let ratios: Vec<f64> = boxes
                .iter()
                .filter(|(l, _)| **l != SYNTH_BACKGROUND)
                .map(|(_, (_, lo, hi))| (hi[2] - lo[2] + 1) as f64 / (hi[0] - lo[0] + 1) as f64)
                .collect();
            ratios.iter().sum::<f64>() / ratios.len() as f64
        };
        let iso = mean_ratio(&SynthParams::default());
        let flat = mean_ratio(&SynthParams {
            anisotropy: [1.0, 1.0, 0.5],
            ..SynthParams::default()
        });
        assert!(
            flat < 0.75 * iso,
            "z/x extent ratio {flat} vs isotropic {iso}"
        );
    }

    #[test]
    fn weight_spread_makes_cell_volumes_less_uniform() {
        let cv = |p: &SynthParams| {
            let t = dome_tissue(p).unwrap();
            let sizes: Vec<f64> = label_boxes(&t.volume)
                .iter()
                .filter(|(l, _)| **l != SYNTH_BACKGROUND)
                .map(|(_, b)| b.0 as f64)
                .collect();
            let mean = sizes.iter().sum::<f64>() / sizes.len() as f64;
            let var = sizes.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / sizes.len() as f64;
            var.sqrt() / mean
        };
        let even = cv(&SynthParams {
            weight_spread: 0.0,
            ..SynthParams::default()
        });
        let uneven = cv(&SynthParams {
            weight_spread: 1.0,
            ..SynthParams::default()
        });
        assert!(uneven > even * 1.2, "cv {uneven} vs {even}");
    }

    #[test]
    fn warp_rows_match_the_direct_sine_sums() {
        let warp = Warp::new(&mut Rng::new(9), 1.3, 7.0);
        let (dx, y, z) = (0.25, 3.1, 4.7);
        let row = warp.row(dx, y, z, 400);
        for (i, got) in row.iter().enumerate() {
            let x = [i as f64 * dx, y, z];
            for c in 0..3 {
                let s: f64 = warp.waves[c]
                    .iter()
                    .map(|(k, ph)| (k[0] * x[0] + k[1] * x[1] + k[2] * x[2] + ph).sin())
                    .sum();
                let want = x[c] + 1.3 / 3.0f64.sqrt() * s;
                assert!(
                    (got[c] - want).abs() < 1e-9,
                    "{i} {c}: {} vs {want}",
                    got[c]
                );
            }
        }
        let max_shift = row
            .iter()
            .enumerate()
            .map(|(i, p)| (p[0] - i as f64 * dx).abs())
            .fold(0.0, f64::max);
        assert!(
            max_shift > 0.3 && max_shift <= 1.3 * 3.0f64.sqrt() + 1e-9,
            "{max_shift}"
        );
    }

    #[test]
    fn hard_preset_is_large_anisotropic_and_touches_the_bottom() {
        let t = dome_tissue(&SynthParams::hard(3)).unwrap();
        let n = t.volume.cell_count();
        assert!((280..=450).contains(&n), "{n} cells");
        let [nx, ny, _] = t.volume.shape();
        assert!((0..nx * ny).any(|i| t.volume.data().get(i) != SYNTH_BACKGROUND));
    }

    #[test]
    fn l1_layer_cells_fill_the_surface_shell_and_are_thin() {
        let p = SynthParams {
            l1_thickness: 2.0,
            ..SynthParams::default()
        };
        let t = dome_tissue(&p).unwrap();
        let plain = dome_tissue(&SynthParams::default()).unwrap();
        assert!(
            t.seeds.len() > plain.seeds.len() + 10,
            "{} vs {}",
            t.seeds.len(),
            plain.seeds.len()
        );
        let dome = Dome::of(&p);
        let r_inner = dome.radius - 2.0;
        let [nx, ny, nz] = p.shape;
        let (mut shell, mut core) = (BTreeSet::new(), BTreeSet::new());
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let x = t.volume.position(i, j, k);
                    let l = t.volume.label(i, j, k);
                    if !dome.contains(x) {
                        continue;
                    }
                    let r: f64 = (0..3)
                        .map(|a| (x[a] - dome.center[a]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    if r > r_inner {
                        shell.insert(l)
                    } else {
                        core.insert(l)
                    };
                }
            }
        }
        assert!(
            shell.is_disjoint(&core),
            "L1 cells do not cross the L1/L2 boundary"
        );
        assert!(shell.len() > 10);
        // Every L1 seed lies at mid-depth of the shell.
        for s in t.seeds.iter().filter(|s| shell.contains(&s.label)) {
            let r: f64 = (0..3)
                .map(|a| (s.position[a] - dome.center[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((r - (dome.radius - 1.0)).abs() < 1e-9);
        }
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        for p in [
            SynthParams {
                cell_size: 0.0,
                ..SynthParams::default()
            },
            SynthParams {
                l1_thickness: 100.0,
                ..SynthParams::default()
            },
            SynthParams {
                l1_thickness: f64::NAN,
                ..SynthParams::default()
            },
            SynthParams {
                shape: [0, 4, 4],
                ..SynthParams::default()
            },
            SynthParams {
                anisotropy: [1.0, -1.0, 1.0],
                ..SynthParams::default()
            },
            SynthParams {
                base_z: 1.5,
                ..SynthParams::default()
            },
            SynthParams {
                cell_size: 1e-4,
                ..SynthParams::default()
            },
        ] {
            assert_eq!(
                dome_tissue(&p).unwrap_err().kind,
                ErrorKind::InvalidArgument,
                "{p:?}"
            );
        }
    }

    #[test]
    fn sphere_has_a_centre_ball_touching_all_twelve_cells() {
        let t = sphere_tissue(&SphereParams::default()).unwrap();
        assert_eq!(t.volume.shape(), [100; 3]);
        assert_eq!(t.volume.distinct_labels(), (1..=14).collect::<Vec<_>>());
        assert_eq!(t.seeds.len(), 13);
        let around = neighbours_of(&t.volume, 2);
        assert_eq!(
            around,
            (3..=14).collect::<BTreeSet<_>>(),
            "the ball touches every cell, not the background"
        );
        let again = sphere_tissue(&SphereParams::default()).unwrap();
        assert_eq!(t, again);
        let two = sphere_tissue(&SphereParams {
            n_layers: 2,
            ..SphereParams::default()
        })
        .unwrap();
        assert_eq!(two.volume.cell_count(), 1 + 12 + 48);
    }
}
