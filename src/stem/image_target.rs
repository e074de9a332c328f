//! Image attachment targets: the label boundaries of a [`LabelVolume`] as point sets indexed
//! for nearest-point queries ([`ImageBoundary`]). STEM's image-attachment force pulls a wall
//! vertex toward the image boundary between the same two labels
//! ([`ImageBoundary::wall_target`]), a junction-line vertex toward the image's 3-label
//! junction line ([`ImageBoundary::junction_target`]) and an outer-wall vertex onto the
//! tissue surface ([`ImageBoundary::surface_target`]). This module owns the sample sets,
//! their spatial index and the smoothing of the targets; it knows nothing of meshes.
//!
//! # Samples
//! Positions are in µm, voxel (i, j, k) centred at (i·vx, j·vy, k·vz); internally every
//! sample sits on the half-voxel lattice (integer coordinates h, position h·v/2):
//! * wall samples: the centre of every face between two 6-adjacent voxels with different
//!   labels — x-face (2i+1, 2j, 2k), y-face (2i, 2j+1, 2k), z-face (2i, 2j, 2k+1) — in the
//!   group of the (sorted) label pair, the background being an ordinary label;
//! * junction samples: the centre (2i+1, 2j+1, 2k+1) of every 2×2×2 voxel cube holding 3 or
//!   more distinct labels, in the group of each 3-subset of the cube's labels (as in
//!   [`crate::analysis`]);
//! * surface samples: every wall sample whose pair contains the background, again in one
//!   extra group (so a surface query does not visit every outer wall).
//!
//! # Storage
//! Space is cut into cubic bins of `bin_voxels` (B = 2, 4 or 8; default 4) voxels per axis,
//! i.e. 2B half-voxel units. A group (one pair, triple or the surface) is a contiguous run
//! of non-empty bins sorted by bin key (bz, by, bx packed into a u64, z most significant),
//! each bin a contiguous run of samples, a sample being its offset inside its bin: 4 bits
//! per axis in one u16. So a sample costs 2 bytes and a non-empty bin 16 (key + start);
//! groups are found by binary search in sorted key tables. On p194-t2 (3 M faces) the whole
//! index takes about 12 MB.
//!
//! # Build
//! One pass over z-slabs in parallel (slab boundaries on bin boundaries, so every sample of
//! a slab falls in that slab's bins); rows of 16 samples that are uniform in the four rows
//! a face or cube can touch are skipped at once, the rest are examined voxel by voxel.
//! Each slab sorts its samples per group (the order is the total order of (bin key,
//! offset), unique per sample), and the slabs are concatenated in slab order. The result
//! is therefore the same at any thread count and any slab partition.
//!
//! # Queries
//! The nearest sample of a group: groups of at most 24 bins are scanned bin by bin with
//! the bin-box distance as a lower bound; larger groups are searched shell by shell
//! (Chebyshev rings of bins around the query's bin, clamped to the group's bin bounding
//! box, rows found by binary search) until the ring's lower bound exceeds the best
//! distance. `max_distance` bounds the search, so a far query costs little.
//!
//! # Smoothing
//! The nearest sample lies on the voxel staircase and jumps from sample to sample as the
//! query moves. The target is instead computed from the samples of the same group within
//! the smoothing radius R (default 2 voxels of the largest voxel side) of the nearest
//! sample s, with weights (1 − d²/R²)² (d = distance to s, so the weights fall smoothly
//! to 0 at R): [`Smoothing::Fit`] (default) fits a weighted least-squares plane (walls,
//! surface) or line (junctions) through them and returns the query's orthogonal projection
//! onto it, clamped to within R of the weighted centroid; when the neighbourhood is not
//! planar enough (second-smallest eigenvalue of the weighted covariance less than twice the
//! smallest) a wall falls back to the line fit, and when it is not elongated enough
//! either (largest eigenvalue less than twice the middle one) to the centroid.
//! [`Smoothing::Mean`] returns the weighted centroid; [`Smoothing::Nearest`] the raw
//! sample. The fit is the default because it is both more accurate and continuous in the
//! query: on an oblique plane and on a sphere (the `examples/boundary_bench.rs` synthetic
//! figures) its targets lie about 4× closer to the true surface than the centroid's
//! (which keeps part of the staircase and snaps the target tangentially near s), and
//! moving the query along the wall moves the target with it instead of in voxel steps.
//! The fit costs about as much as the neighbourhood gather (an analytic 3×3 eigen solve).
//!
//! # Threads
//! [`ImageBoundary`] is plain data (`Send + Sync`, no interior mutability): queries take
//! `&self` and can run from any number of threads; each query is a pure function of the
//! index and its arguments.

use std::ops::{BitOr, BitXor};
use std::time::Instant;

use rayon::prelude::*;

use crate::analysis::hash::LabelMap;
use crate::image::{LabelData, LabelVolume};

/// How a target is derived from the samples near the nearest one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Smoothing {
    /// The nearest sample itself (on the voxel staircase).
    Nearest,
    /// The weighted centroid of the samples within the smoothing radius of the nearest one.
    Mean,
    /// The query projected onto the weighted least-squares plane (walls, surface) or line
    /// (junctions) of those samples, clamped to the radius around their centroid.
    #[default]
    Fit,
}

/// Default smoothing radius, in voxels of the largest voxel side.
pub const DEFAULT_SMOOTHING_VOXELS: f64 = 2.5;

/// Default bin side, in voxels.
pub const DEFAULT_BIN_VOXELS: usize = 4;

/// Default number of fits of [`Smoothing::Fit`].
pub const DEFAULT_FIT_ITERATIONS: usize = 1;

/// Options of [`ImageBoundary::build`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryOptions {
    /// Smoothing radius in µm; `None` means [`DEFAULT_SMOOTHING_VOXELS`] times the largest
    /// voxel side. A radius that is not finite and positive disables smoothing (the
    /// targets are the nearest samples).
    pub smoothing_radius: Option<f64>,
    /// How targets are smoothed.
    pub smoothing: Smoothing,
    /// Bin side in voxels: 2, 4 or 8 (other values are rounded up to the next of these,
    /// at most 8). Affects speed and memory only, not the targets.
    pub bin_voxels: usize,
    /// [`Smoothing::Fit`] only: number of fits (at least 1). The first neighbourhood is
    /// centred on the nearest sample, each further one on the previous target (a moving
    /// least-squares projection).
    pub fit_iterations: usize,
    /// Treat the space outside the image box as background (default): a cell cut by the
    /// image border then has a wall with the background on the box face (its cut
    /// surface, as in CGAL's labelled-image domain), and junction lines where two cells
    /// meet there, so that STEM attaches a cut cell's closing surface to the box face
    /// instead of leaving it without a target. `false` indexes only the faces inside the
    /// box.
    pub outside_is_background: bool,
}

impl Default for BoundaryOptions {
    fn default() -> Self {
        BoundaryOptions {
            smoothing_radius: None,
            smoothing: Smoothing::Fit,
            bin_voxels: DEFAULT_BIN_VOXELS,
            fit_iterations: DEFAULT_FIT_ITERATIONS,
            outside_is_background: true,
        }
    }
}

/// Figures of an [`ImageBoundary`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoundaryStats {
    /// Voxel faces between different labels (= wall samples).
    pub faces: u64,
    /// Faces between a cell and the background (= surface samples, also wall samples).
    pub surface_faces: u64,
    /// Junction samples: (cube, label triple) incidences.
    pub junction_samples: u64,
    /// Label pairs with a wall.
    pub pairs: usize,
    /// Label triples with a junction.
    pub triples: usize,
    /// Non-empty bins over all groups.
    pub bins: usize,
    /// Wall-clock seconds of [`ImageBoundary::build`].
    pub build_seconds: f64,
    /// Heap bytes owned by the index.
    pub bytes: usize,
}

/// Bits of one in-bin offset per axis (bins are at most 16 half-voxels wide).
const OFFSET_AXIS_BITS: u32 = 4;
/// Bits of a packed in-bin offset.
const OFFSET_BITS: u32 = 3 * OFFSET_AXIS_BITS;
/// Groups with at most this many bins are searched by a scan of their bins.
const LINEAR_BINS: usize = 24;
/// A plane (line) fit is used when the next eigenvalue is at least this many times larger.
const FIT_RATIO: f64 = 2.0;
/// A plane-fit target is at most this fraction of the smoothing radius from the weighted
/// centroid along the plane (bounds the error of a tilted fit for a far query).
const TANGENTIAL_LIMIT: f64 = 0.5;
/// A plane fit also needs the second eigenvalue at least this fraction of the largest (a
/// thin strip of samples is fitted by a line).
const MIN_SPREAD: f64 = 0.01;
/// Cube positions tested at once by the uniform fast path (needs `CHUNK + 1` samples).
const CHUNK: usize = 15;

/// The bin lattice: bin side 2^shift half-voxels, key bits per axis, bins per axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct BinGrid {
    shift: u32,
    bits: [u32; 3],
    counts: [u64; 3],
}

fn low_mask(bits: u32) -> u64 {
    if bits == 0 {
        0
    } else {
        u64::MAX >> (64 - bits)
    }
}

impl BinGrid {
    /// The grid of `shape` with bins of `bin_voxels` (rounded to 2, 4 or 8) voxels; `None`
    /// when the packed sample keys would not fit 64 bits (no image that fits in memory).
    fn new(shape: [usize; 3], bin_voxels: usize) -> Option<BinGrid> {
        let b = bin_voxels.clamp(2, 8).next_power_of_two() as u64;
        let counts = shape.map(|n| (n as u64).div_ceil(b).max(1));
        let bits = counts.map(|c| 64 - (c - 1).leading_zeros());
        if bits.iter().sum::<u32>() + OFFSET_BITS > 64 {
            return None;
        }
        Some(BinGrid {
            shift: (2 * b).trailing_zeros(),
            bits,
            counts,
        })
    }

    /// An empty grid (one bin) for an index without samples.
    fn empty() -> BinGrid {
        BinGrid {
            shift: 3,
            bits: [0; 3],
            counts: [1; 3],
        }
    }

    fn bin_voxels(&self) -> usize {
        1 << (self.shift - 1)
    }

    fn key(&self, b: [u64; 3]) -> u64 {
        b[0] | b[1] << self.bits[0] | b[2] << (self.bits[0] + self.bits[1])
    }

    fn coords(&self, key: u64) -> [u64; 3] {
        [
            key & low_mask(self.bits[0]),
            (key >> self.bits[0]) & low_mask(self.bits[1]),
            key >> (self.bits[0] + self.bits[1]),
        ]
    }

    /// Packed (bin key, in-bin offset) of the half-voxel position `h`.
    #[inline(always)]
    fn pos(&self, h: [u64; 3]) -> u64 {
        let m = (1u64 << self.shift) - 1;
        let key = self.key([h[0] >> self.shift, h[1] >> self.shift, h[2] >> self.shift]);
        key << OFFSET_BITS
            | (h[0] & m)
            | (h[1] & m) << OFFSET_AXIS_BITS
            | (h[2] & m) << (2 * OFFSET_AXIS_BITS)
    }
}

/// One group's bins: `start..end` in the bin table, and their bounding box in bin
/// coordinates (inclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Group {
    start: usize,
    end: usize,
    /// Start of the group's dense table in [`ImageBoundary::cells`], or [`NO_CELLS`]
    /// (bins are then found by binary search): for each bin position of the bounding box
    /// (x fastest), 0 when empty, else 1 + the bin's index from `start`.
    cells: usize,
    lo: [u64; 3],
    hi: [u64; 3],
}

impl Default for Group {
    fn default() -> Self {
        Group {
            start: 0,
            end: 0,
            cells: NO_CELLS,
            lo: [0; 3],
            hi: [0; 3],
        }
    }
}

/// [`Group::cells`] of a group without a dense table.
const NO_CELLS: usize = usize::MAX;
/// A group gets a dense table when its bounding box has at most this many positions per
/// bin, plus [`DENSE_EXTRA`].
const DENSE_FACTOR: u64 = 12;
/// See [`DENSE_FACTOR`].
const DENSE_EXTRA: u64 = 64;

/// A non-empty bin: its key and the index of its first sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Bin {
    key: u64,
    start: u64,
}

/// Capacity of the candidate-bin list of a nearest-sample search.
const CANDIDATES: usize = 32;

/// Bins to scan (index), with their lower-bound squared distance.
struct Candidates {
    items: [(f64, usize); CANDIDATES],
    len: usize,
}

impl Default for Candidates {
    fn default() -> Self {
        Candidates {
            items: [(0.0, 0); CANDIDATES],
            len: 0,
        }
    }
}

/// What a target is fitted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A wall or the tissue surface: plane fit.
    Surface,
    /// A junction line: line fit.
    Line,
}

/// The image's label boundaries as point sets, indexed for nearest-point queries.
///
/// Built once per label volume by [`ImageBoundary::build`]; queries take `&self` and are
/// safe and deterministic from any number of threads. See the module documentation for the
/// samples, the storage and the smoothing.
#[derive(Debug, Clone)]
pub struct ImageBoundary {
    grid: BinGrid,
    /// Half the voxel size, µm.
    half: [f64; 3],
    /// `offsets[a][o]` = o · half[a].
    offsets: [[f64; 16]; 3],
    /// `half` in f32.
    half32: [f32; 3],
    /// Smallest bin side, µm.
    bin_width_min: f64,
    radius: f64,
    smoothing: Smoothing,
    fit_iterations: usize,
    background: u32,
    /// Added to a query position (µm) to get index coordinates: one voxel when the index
    /// was built on the image padded with a layer of background, else 0.
    shift: [f64; 3],
    /// The bins, group after group, sorted by key within a group, then a sentinel whose
    /// start is the number of samples.
    bins: Vec<Bin>,
    /// Dense bin tables of the groups that have one (see [`Group::cells`]).
    cells: Vec<u32>,
    /// Packed in-bin offsets of the samples, bin after bin.
    samples: Vec<u16>,
    pair_keys: Vec<u64>,
    pair_groups: Vec<Group>,
    triple_keys: Vec<[u32; 3]>,
    triple_groups: Vec<Group>,
    surface: Group,
    faces: u64,
    surface_faces: u64,
    junction_samples: u64,
    build_seconds: f64,
}

impl PartialEq for ImageBoundary {
    /// Same index and settings (the build time is ignored).
    fn eq(&self, other: &Self) -> bool {
        self.grid == other.grid
            && self.half == other.half
            && self.radius == other.radius
            && self.smoothing == other.smoothing
            && self.fit_iterations == other.fit_iterations
            && self.background == other.background
            && self.shift == other.shift
            && self.bins == other.bins
            && self.cells == other.cells
            && self.samples == other.samples
            && self.pair_keys == other.pair_keys
            && self.pair_groups == other.pair_groups
            && self.triple_keys == other.triple_keys
            && self.triple_groups == other.triple_groups
            && self.surface == other.surface
            && self.faces == other.faces
            && self.surface_faces == other.surface_faces
            && self.junction_samples == other.junction_samples
    }
}

fn pair_key(a: u32, b: u32) -> u64 {
    (a.min(b) as u64) << 32 | a.max(b) as u64
}

fn sorted_triple(t: [u32; 3]) -> [u32; 3] {
    let mut t = t;
    t.sort_unstable();
    t
}

impl ImageBoundary {
    /// Builds the index from the label volume (parallel over z-slabs, deterministic: the
    /// same index at any rayon thread count). `options.smoothing_radius` in µm.
    pub fn build(volume: &LabelVolume, options: &BoundaryOptions) -> ImageBoundary {
        let start = Instant::now();
        let mut boundary = match volume.data() {
            LabelData::U8(v) => build_padded(v, volume, options),
            LabelData::U16(v) => build_padded(v, volume, options),
            LabelData::U32(v) => build_padded(v, volume, options),
        };
        boundary.build_seconds = start.elapsed().as_secs_f64();
        boundary
    }

    /// Target point for a vertex at `x` on the wall between labels a and b (either may be
    /// the background label; order-insensitive): the nearest point of the image boundary of
    /// that pair, smoothed; None if the two labels are not 6-adjacent in the image or the
    /// nearest boundary point is farther than `max_distance` µm (also for a non-finite `x`
    /// or a negative / NaN `max_distance`; an infinite one searches the whole wall).
    pub fn wall_target(&self, pair: [u32; 2], x: [f64; 3], max_distance: f64) -> Option<[f64; 3]> {
        let g = self.pair_group(pair)?;
        self.target(g, x, max_distance, Kind::Surface)
    }

    /// Same for a junction-line vertex of labels a, b, c (background allowed): nearest
    /// point of the image's 3-label junction line of that triple (the centres of the 2×2×2
    /// voxel cubes that contain all three labels), smoothed (line fit).
    pub fn junction_target(
        &self,
        triple: [u32; 3],
        x: [f64; 3],
        max_distance: f64,
    ) -> Option<[f64; 3]> {
        let g = self.triple_group(triple)?;
        self.target(g, x, max_distance, Kind::Line)
    }

    /// Nearest point of the tissue surface (the boundary between any cell and the
    /// background), smoothed — used to project outer-wall vertices onto the tissue surface.
    /// None when the image has no background voxel next to a cell, or beyond `max_distance`.
    pub fn surface_target(&self, x: [f64; 3], max_distance: f64) -> Option<[f64; 3]> {
        self.target(&self.surface, x, max_distance, Kind::Surface)
    }

    /// Whether the image has a boundary between these two labels (order-insensitive).
    pub fn has_wall(&self, pair: [u32; 2]) -> bool {
        self.pair_group(pair).is_some()
    }

    /// Whether the image has 2×2×2 cubes holding these three labels (order-insensitive).
    pub fn has_junction(&self, triple: [u32; 3]) -> bool {
        self.triple_group(triple).is_some()
    }

    /// Figures: number of boundary faces, of junction samples, build seconds, bytes used.
    pub fn stats(&self) -> BoundaryStats {
        fn bytes<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        BoundaryStats {
            faces: self.faces,
            surface_faces: self.surface_faces,
            junction_samples: self.junction_samples,
            pairs: self.pair_keys.len(),
            triples: self.triple_keys.len(),
            bins: self.bins.len() - 1,
            build_seconds: self.build_seconds,
            bytes: bytes(&self.bins)
                + bytes(&self.cells)
                + bytes(&self.samples)
                + bytes(&self.pair_keys)
                + bytes(&self.pair_groups)
                + bytes(&self.triple_keys)
                + bytes(&self.triple_groups),
        }
    }

    /// The smoothing radius in use, µm (0: no smoothing).
    pub fn smoothing_radius(&self) -> f64 {
        self.radius
    }

    /// The smoothing mode in use.
    pub fn smoothing(&self) -> Smoothing {
        self.smoothing
    }

    /// The background label of the image the index was built from.
    pub fn background(&self) -> u32 {
        self.background
    }

    /// The label pairs with a wall, sorted.
    pub fn pairs(&self) -> impl ExactSizeIterator<Item = [u32; 2]> + '_ {
        self.pair_keys.iter().map(|&k| [(k >> 32) as u32, k as u32])
    }

    /// The label triples with a junction, sorted.
    pub fn triples(&self) -> &[[u32; 3]] {
        &self.triple_keys
    }

    /// Every wall sample (face centre, µm) of the pair, in index order; empty if none.
    pub fn wall_samples(&self, pair: [u32; 2]) -> Vec<[f64; 3]> {
        self.pair_group(pair)
            .map(|g| self.group_samples(g))
            .unwrap_or_default()
    }

    /// Every junction sample (cube centre, µm) of the triple, in index order; empty if none.
    pub fn junction_samples(&self, triple: [u32; 3]) -> Vec<[f64; 3]> {
        self.triple_group(triple)
            .map(|g| self.group_samples(g))
            .unwrap_or_default()
    }

    /// Every tissue-surface sample (µm), in index order.
    pub fn surface_samples(&self) -> Vec<[f64; 3]> {
        self.group_samples(&self.surface)
    }

    fn pair_group(&self, pair: [u32; 2]) -> Option<&Group> {
        if pair[0] == pair[1] {
            return None;
        }
        let i = self
            .pair_keys
            .binary_search(&pair_key(pair[0], pair[1]))
            .ok()?;
        self.pair_groups.get(i)
    }

    fn triple_group(&self, triple: [u32; 3]) -> Option<&Group> {
        let t = sorted_triple(triple);
        if t[0] == t[1] || t[1] == t[2] {
            return None;
        }
        let i = self.triple_keys.binary_search(&t).ok()?;
        self.triple_groups.get(i)
    }

    fn empty(volume: &LabelVolume, options: &BoundaryOptions) -> ImageBoundary {
        let vs = volume.voxel_size();
        let half = vs.map(|v| v / 2.0);
        let largest = vs.iter().copied().fold(0.0, f64::max);
        let radius = options
            .smoothing_radius
            .unwrap_or(DEFAULT_SMOOTHING_VOXELS * largest);
        let radius = if radius.is_finite() && radius > 0.0 {
            radius
        } else {
            0.0
        };
        ImageBoundary {
            grid: BinGrid::empty(),
            half,
            offsets: half.map(|h| std::array::from_fn(|o| o as f64 * h)),
            half32: half.map(|h| h as f32),
            bin_width_min: 0.0,
            radius,
            smoothing: options.smoothing,
            fit_iterations: options.fit_iterations.max(1),
            background: volume.background(),
            shift: [0.0; 3],
            bins: vec![Bin::default()],
            cells: Vec::new(),
            samples: Vec::new(),
            pair_keys: Vec::new(),
            pair_groups: Vec::new(),
            triple_keys: Vec::new(),
            triple_groups: Vec::new(),
            surface: Group::default(),
            faces: 0,
            surface_faces: 0,
            junction_samples: 0,
            build_seconds: 0.0,
        }
    }

    // ---- queries ----

    fn target(&self, g: &Group, x: [f64; 3], max_distance: f64, kind: Kind) -> Option<[f64; 3]> {
        let usable_distance = max_distance >= 0.0;
        if !x.iter().all(|v| v.is_finite()) || !usable_distance {
            return None;
        }
        let x = std::array::from_fn(|a| x[a] + self.shift[a]);
        let t = self.target_shifted(g, x, max_distance, kind)?;
        Some(std::array::from_fn(|a| t[a] - self.shift[a]))
    }

    /// [`ImageBoundary::target`] in index coordinates.
    fn target_shifted(
        &self,
        g: &Group,
        x: [f64; 3],
        max_distance: f64,
        kind: Kind,
    ) -> Option<[f64; 3]> {
        let (sh, s) = self.nearest(g, x, max_distance * max_distance)?;
        if self.smoothing == Smoothing::Nearest || self.radius <= 0.0 {
            return Some(s);
        }
        let m = self.moments(g, sh.map(|v| v as f64));
        if self.smoothing == Smoothing::Mean {
            return Some(m.centroid(s));
        }
        let mut t = self.resolve(g, s, m.fit(s, x, self.radius, kind));
        for _ in 1..self.fit_iterations {
            let m = self.moments(g, std::array::from_fn(|a| t[a] / self.half[a]));
            if m.count < 1.0 {
                break;
            }
            t = self.resolve(g, t, m.fit(t, x, self.radius, kind));
        }
        Some(t)
    }

    /// The target point of a fit around `s`: a line fit's parameter is clamped to the
    /// extent of the samples it was fitted to (so a target never runs past a line's end).
    fn resolve(&self, g: &Group, s: [f64; 3], fitted: Fitted) -> [f64; 3] {
        match fitted {
            Fitted::Point(t) => t,
            Fitted::Line { c, u, h } => {
                let [lo, hi] = self.extent_along(g, s, c, u);
                let h = if lo <= hi { h.max(lo).min(hi) } else { 0.0 };
                [c[0] + h * u[0], c[1] + h * u[1], c[2] + h * u[2]]
            }
        }
    }

    /// Position (µm) of half-voxel coordinates `h`.
    #[inline(always)]
    fn position(&self, h: [u64; 3]) -> [f64; 3] {
        [
            h[0] as f64 * self.half[0],
            h[1] as f64 * self.half[1],
            h[2] as f64 * self.half[2],
        ]
    }

    /// Bin origin along `axis` (µm).
    #[inline(always)]
    fn origin(&self, axis: usize, b: u64) -> f64 {
        (b << self.grid.shift) as f64 * self.half[axis]
    }

    /// Squared distance from `x` to the sample extent of bin `b` along `axis`.
    #[inline(always)]
    fn axis_d2(&self, axis: usize, b: u64, x: f64) -> f64 {
        let lo = self.origin(axis, b);
        let hi = lo + self.offsets[axis][(1 << self.grid.shift) - 1];
        let d = (lo - x).max(x - hi).max(0.0);
        d * d
    }

    fn box_d2(&self, b: [u64; 3], x: [f64; 3]) -> f64 {
        self.axis_d2(0, b[0], x[0]) + self.axis_d2(1, b[1], x[1]) + self.axis_d2(2, b[2], x[2])
    }

    /// The bin of coordinate `x` along `axis`, clamped to `lo..=hi`.
    fn bin_of(&self, axis: usize, x: f64, lo: u64, hi: u64) -> u64 {
        // Truncation is the floor for the positive values kept.
        let t = (x / self.half[axis] + 0.5) / (1u64 << self.grid.shift) as f64;
        let b = if t > 0.0 { t as u64 } else { 0 };
        b.max(lo).min(hi)
    }

    /// Calls `f(sample position)` for every sample of bin `t` at bin coordinates `b`.
    fn for_samples(&self, t: usize, b: [u64; 3], mut f: impl FnMut([f64; 3])) {
        let base = b.map(|v| v << self.grid.shift);
        let (s0, s1) = (self.bins[t].start as usize, self.bins[t + 1].start as usize);
        for &s in &self.samples[s0..s1] {
            f(self.position(sample_half(base, s)));
        }
    }

    /// Offers the nearest sample of bin `t` (coordinates `b`) to `x` (`xh` in half-voxel
    /// units): chosen on f32 lanes, then measured exactly.
    #[inline]
    fn scan_bin(&self, t: usize, b: [u64; 3], x: [f64; 3], xh: [f64; 3], best: &mut Best) {
        let base = b.map(|v| v << self.grid.shift);
        let rel: [f32; 3] = std::array::from_fn(|a| (xh[a] - base[a] as f64) as f32);
        let h = self.half32;
        let (s0, s1) = (self.bins[t].start as usize, self.bins[t + 1].start as usize);
        let samples = &self.samples[s0..s1];
        // Blocks of squared distances (a vectorizable loop), then their first minimum.
        let mut best_d = f32::INFINITY;
        let mut best_i = usize::MAX;
        for (k, block) in samples.chunks(SCAN_BLOCK).enumerate() {
            let mut d = [f32::INFINITY; SCAN_BLOCK];
            for (dl, &s) in d.iter_mut().zip(block) {
                let s = s as i32;
                let qx = ((s & 15) as f32 - rel[0]) * h[0];
                let qy = (((s >> 4) & 15) as f32 - rel[1]) * h[1];
                let qz = (((s >> 8) & 15) as f32 - rel[2]) * h[2];
                *dl = qx * qx + qy * qy + qz * qz;
            }
            for (i, &v) in d.iter().enumerate() {
                if v < best_d {
                    best_d = v;
                    best_i = k * SCAN_BLOCK + i;
                }
            }
        }
        if let Some(&sl) = samples.get(best_i) {
            let hq = sample_half(base, sl);
            let p = self.position(hq);
            best.offer(dist2(p, x), hq, p);
        }
    }

    /// Calls `f(bin index, bx)` for the bins of `g` in row (by, bz) (inside the group's
    /// bounding box) with bx in `x0..=x1` (also inside).
    #[inline]
    fn for_row(
        &self,
        g: &Group,
        by: u64,
        bz: u64,
        x0: u64,
        x1: u64,
        mut f: impl FnMut(usize, u64),
    ) {
        if g.cells != NO_CELLS {
            let nx = g.hi[0] - g.lo[0] + 1;
            let ny = g.hi[1] - g.lo[1] + 1;
            let row = g.cells + (((bz - g.lo[2]) * ny + (by - g.lo[1])) * nx) as usize;
            let cells = &self.cells[row + (x0 - g.lo[0]) as usize..=row + (x1 - g.lo[0]) as usize];
            for (bx, &c) in (x0..).zip(cells) {
                if c != 0 {
                    f(g.start + c as usize - 1, bx);
                }
            }
            return;
        }
        let k0 = self.grid.key([x0, by, bz]);
        let k1 = self.grid.key([x1, by, bz]);
        let bins = &self.bins[g.start..g.end];
        let mut t = g.start + bins.partition_point(|b| b.key < k0);
        let mask = low_mask(self.grid.bits[0]);
        while t < g.end {
            let key = self.bins[t].key;
            if key > k1 {
                break;
            }
            f(t, key & mask);
            t += 1;
        }
    }

    /// The nearest sample of `g` within `sqrt(max_d2)` of `x`: half-voxel coordinates and
    /// position.
    fn nearest(&self, g: &Group, x: [f64; 3], max_d2: f64) -> Option<([u64; 3], [f64; 3])> {
        let n = g.end - g.start;
        if n == 0 {
            return None;
        }
        let mut best = Best {
            d2: max_d2,
            h: [0; 3],
            pos: x,
            found: false,
        };
        let xh: [f64; 3] = std::array::from_fn(|a| x[a] / self.half[a]);
        let mut cand = Candidates::default();
        if n <= LINEAR_BINS {
            for t in g.start..g.end {
                let b = self.grid.coords(self.bins[t].key);
                self.offer_bin(&mut cand, t, self.box_d2(b, x), x, xh, &mut best);
            }
            self.scan_candidates(&mut cand, x, xh, &mut best);
        } else {
            let c: [u64; 3] = std::array::from_fn(|a| self.bin_of(a, x[a], g.lo[a], g.hi[a]));
            let rmax = (0..3)
                .map(|a| (c[a] - g.lo[a]).max(g.hi[a] - c[a]))
                .max()
                .unwrap_or(0);
            // The 3×3×3 block first (its bins by increasing distance), then the shells.
            self.collect_shell(g, c, 0, x, xh, &mut cand, &mut best);
            self.collect_shell(g, c, 1, x, xh, &mut cand, &mut best);
            self.scan_candidates(&mut cand, x, xh, &mut best);
            for r in 2..=rmax {
                let lb = (r - 1) as f64 * self.bin_width_min;
                if lb * lb > best.d2 {
                    break;
                }
                self.collect_shell(g, c, r, x, xh, &mut cand, &mut best);
                self.scan_candidates(&mut cand, x, xh, &mut best);
            }
        }
        best.found.then_some((best.h, best.pos))
    }

    /// Adds bin `t` with lower bound `lb` to the candidates when it may hold a better
    /// sample (scans it at once when the candidate list is full).
    #[inline]
    fn offer_bin(
        &self,
        cand: &mut Candidates,
        t: usize,
        lb: f64,
        x: [f64; 3],
        xh: [f64; 3],
        best: &mut Best,
    ) {
        if lb > best.d2 {
            return;
        }
        if cand.len < CANDIDATES {
            cand.items[cand.len] = (lb, t);
            cand.len += 1;
        } else {
            self.scan_bin(t, self.grid.coords(self.bins[t].key), x, xh, best);
        }
    }

    /// Scans the candidate bins by increasing lower bound until the bound exceeds the best
    /// distance, and empties the list.
    fn scan_candidates(&self, cand: &mut Candidates, x: [f64; 3], xh: [f64; 3], best: &mut Best) {
        let items = &mut cand.items[..cand.len];
        // Insertion sort (a few entries); ties keep the visiting order.
        for i in 1..items.len() {
            let mut j = i;
            while j > 0 && items[j - 1].0 > items[j].0 {
                items.swap(j - 1, j);
                j -= 1;
            }
        }
        for &(lb, t) in items.iter() {
            if lb > best.d2 {
                break;
            }
            self.scan_bin(t, self.grid.coords(self.bins[t].key), x, xh, best);
        }
        cand.len = 0;
    }

    /// Offers the bins of `g` at Chebyshev distance `r` from bin `c`.
    #[allow(clippy::too_many_arguments)]
    fn collect_shell(
        &self,
        g: &Group,
        c: [u64; 3],
        r: u64,
        x: [f64; 3],
        xh: [f64; 3],
        cand: &mut Candidates,
        best: &mut Best,
    ) {
        let lo: [u64; 3] = std::array::from_fn(|a| c[a].saturating_sub(r).max(g.lo[a]));
        let hi: [u64; 3] = std::array::from_fn(|a| c[a].saturating_add(r).min(g.hi[a]));
        for bz in lo[2]..=hi[2] {
            let dz = self.axis_d2(2, bz, x[2]);
            if dz > best.d2 {
                continue;
            }
            for by in lo[1]..=hi[1] {
                let dyz = dz + self.axis_d2(1, by, x[1]);
                if dyz > best.d2 {
                    continue;
                }
                let mut visit = |x0: u64, x1: u64| {
                    self.for_row(g, by, bz, x0, x1, |t, bx| {
                        let lb = dyz + self.axis_d2(0, bx, x[0]);
                        self.offer_bin(cand, t, lb, x, xh, best);
                    });
                };
                if bz.abs_diff(c[2]) == r || by.abs_diff(c[1]) == r {
                    visit(lo[0], hi[0]);
                } else {
                    if c[0] >= r && c[0] - r >= g.lo[0] {
                        visit(c[0] - r, c[0] - r);
                    }
                    if c[0].saturating_add(r) <= g.hi[0] {
                        visit(c[0] + r, c[0] + r);
                    }
                }
            }
        }
    }

    /// Calls `f(bin index, bin coordinates)` for the bins of `g` that may hold a sample
    /// within `r` of `s` (µm).
    fn for_bins_near(&self, g: &Group, s: [f64; 3], r: f64, mut f: impl FnMut(usize, [u64; 3])) {
        let r2 = r * r;
        let lo: [u64; 3] = std::array::from_fn(|a| self.bin_of(a, s[a] - r, g.lo[a], g.hi[a]));
        let hi: [u64; 3] = std::array::from_fn(|a| self.bin_of(a, s[a] + r, g.lo[a], g.hi[a]));
        for bz in lo[2]..=hi[2] {
            let dz = self.axis_d2(2, bz, s[2]);
            if dz >= r2 {
                continue;
            }
            for by in lo[1]..=hi[1] {
                let dyz = dz + self.axis_d2(1, by, s[1]);
                if dyz >= r2 {
                    continue;
                }
                self.for_row(g, by, bz, lo[0], hi[0], |t, bx| {
                    if dyz + self.axis_d2(0, bx, s[0]) < r2 {
                        f(t, [bx, by, bz]);
                    }
                });
            }
        }
    }

    /// Weighted moments of the samples of `g` within the smoothing radius of the centre
    /// `ch` (half-voxel units; offsets relative to it).
    fn moments(&self, g: &Group, ch: [f64; 3]) -> Moments {
        let r = self.radius;
        let s: [f64; 3] = std::array::from_fn(|a| ch[a] * self.half[a]);
        let inv_r2 = (1.0 / (r * r)) as f32;
        let h = self.half32;
        // The bins first, then one accumulation loop whose sums stay in registers.
        let mut bins = [(0usize, [0u64; 3]); MOMENT_BINS];
        let mut n = 0;
        let mut acc = MomentLanes::default();
        let flush = |bins: &[(usize, [u64; 3])], acc: &mut MomentLanes| {
            let mut local = *acc;
            for &(t, b) in bins {
                let base = b.map(|v| v << self.grid.shift);
                // Exact for an integer centre (a sample): same-plane offsets are exactly 0.
                let rel: [f32; 3] = std::array::from_fn(|a| (ch[a] - base[a] as f64) as f32);
                let (s0, s1) = (self.bins[t].start as usize, self.bins[t + 1].start as usize);
                let samples = &self.samples[s0..s1];
                let mut chunks = samples.chunks_exact(MOMENT_LANES);
                for chunk in &mut chunks {
                    let chunk: &[u16; MOMENT_LANES] =
                        chunk.try_into().unwrap_or(&[0; MOMENT_LANES]);
                    local.add(&chunk.map(|s| s as i32), rel, h, inv_r2, MOMENT_LANES);
                }
                let rest = chunks.remainder();
                if !rest.is_empty() {
                    let mut chunk = [0i32; MOMENT_LANES];
                    for (c, &s) in chunk.iter_mut().zip(rest) {
                        *c = s as i32;
                    }
                    local.add(&chunk, rel, h, inv_r2, rest.len());
                }
            }
            *acc = local;
        };
        self.for_bins_near(g, s, r, |t, b| {
            if n == MOMENT_BINS {
                flush(&bins, &mut acc);
                n = 0;
            }
            bins[n] = (t, b);
            n += 1;
        });
        flush(&bins[..n], &mut acc);
        acc.sum()
    }

    /// Range of (p − c)·u over the samples p of `g` within the smoothing radius of `s`.
    fn extent_along(&self, g: &Group, s: [f64; 3], c: [f64; 3], u: [f64; 3]) -> [f64; 2] {
        let r = self.radius;
        let mut range = [f64::INFINITY, f64::NEG_INFINITY];
        self.for_bins_near(g, s, r, |t, b| {
            self.for_samples(t, b, |p| {
                if dist2(p, s) < r * r {
                    let h = dot(sub3(p, c), u);
                    range = [range[0].min(h), range[1].max(h)];
                }
            });
        });
        range
    }

    fn group_samples(&self, g: &Group) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for t in g.start..g.end {
            let b = self.grid.coords(self.bins[t].key);
            self.for_samples(t, b, |p| {
                out.push(std::array::from_fn(|a| p[a] - self.shift[a]))
            });
        }
        out
    }
}

fn dist2(p: [f64; 3], x: [f64; 3]) -> f64 {
    let d = [p[0] - x[0], p[1] - x[1], p[2] - x[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Half-voxel coordinates of the sample `s` of a bin whose origin is `base`.
#[inline(always)]
fn sample_half(base: [u64; 3], s: u16) -> [u64; 3] {
    let s = s as u64;
    [
        base[0] + (s & 15),
        base[1] + ((s >> 4) & 15),
        base[2] + ((s >> 8) & 15),
    ]
}

/// The best sample so far: the first one within `d2` is taken, later ones when strictly
/// nearer (so ties go to the first visited, a deterministic order).
struct Best {
    d2: f64,
    h: [u64; 3],
    pos: [f64; 3],
    found: bool,
}

impl Best {
    #[inline(always)]
    fn offer(&mut self, d2: f64, h: [u64; 3], p: [f64; 3]) {
        if d2 < self.d2 || (!self.found && d2 <= self.d2) {
            self.d2 = d2;
            self.h = h;
            self.pos = p;
            self.found = true;
        }
    }
}

/// Samples per block of the nearest-sample scan of a bin.
const SCAN_BLOCK: usize = 16;
/// Lanes of the moment accumulation.
const MOMENT_LANES: usize = 4;
/// Bins gathered before one accumulation pass of the moments.
const MOMENT_BINS: usize = 32;

/// Per-lane weighted sums (f32, vectorizable) of the moment accumulation.
#[derive(Default, Clone, Copy)]
struct MomentLanes {
    w: [f32; MOMENT_LANES],
    n: [f32; MOMENT_LANES],
    m: [[f32; MOMENT_LANES]; 3],
    c: [[f32; MOMENT_LANES]; 6],
}

impl MomentLanes {
    /// Adds the first `valid` of the packed in-bin offsets `s` (relative to the centre at
    /// `rel` half-voxels from the bin origin; `h` = half voxel size).
    #[inline(always)]
    fn add(
        &mut self,
        s: &[i32; MOMENT_LANES],
        rel: [f32; 3],
        h: [f32; 3],
        inv_r2: f32,
        valid: usize,
    ) {
        for (l, &sl) in s.iter().enumerate() {
            let qx = ((sl & 15) as f32 - rel[0]) * h[0];
            let qy = (((sl >> 4) & 15) as f32 - rel[1]) * h[1];
            let qz = (((sl >> 8) & 15) as f32 - rel[2]) * h[2];
            let u = 1.0 - (qx * qx + qy * qy + qz * qz) * inv_r2;
            let wl = if u > 0.0 && l < valid { u } else { 0.0 };
            self.w[l] += wl;
            self.n[l] += if wl > 0.0 { 1.0 } else { 0.0 };
            let (x, y, z) = (wl * qx, wl * qy, wl * qz);
            self.m[0][l] += x;
            self.m[1][l] += y;
            self.m[2][l] += z;
            self.c[0][l] += x * qx;
            self.c[1][l] += y * qy;
            self.c[2][l] += z * qz;
            self.c[3][l] += x * qy;
            self.c[4][l] += x * qz;
            self.c[5][l] += y * qz;
        }
    }

    /// The lanes summed in f64.
    fn sum(&self) -> Moments {
        let s = |v: &[f32; MOMENT_LANES]| v.iter().map(|&x| x as f64).sum::<f64>();
        Moments {
            w: s(&self.w),
            count: s(&self.n),
            m: std::array::from_fn(|a| s(&self.m[a])),
            c: std::array::from_fn(|a| s(&self.c[a])),
        }
    }
}

/// Weighted sums of sample offsets q = p − centre: Σw, Σw·q, Σw·q·qᵀ (xx, yy, zz, xy, xz,
/// yz), and the number of samples with a positive weight.
#[derive(Debug, Default, Clone, Copy)]
struct Moments {
    w: f64,
    count: f64,
    m: [f64; 3],
    c: [f64; 6],
}

impl Moments {
    /// Weighted mean offset (zero when empty).
    fn mean(&self) -> [f64; 3] {
        if self.w > 0.0 {
            self.m.map(|v| v / self.w)
        } else {
            [0.0; 3]
        }
    }

    fn centroid(&self, s: [f64; 3]) -> [f64; 3] {
        let m = self.mean();
        [s[0] + m[0], s[1] + m[1], s[2] + m[2]]
    }

    /// The query `x` projected on the fitted plane / line (see the module documentation).
    fn fit(&self, s: [f64; 3], x: [f64; 3], radius: f64, kind: Kind) -> Fitted {
        let c = self.centroid(s);
        if self.count < 2.0 || self.w <= 0.0 {
            return Fitted::Point(c);
        }
        let m = self.mean();
        let w = self.w;
        let cov = [
            self.c[0] / w - m[0] * m[0],
            self.c[1] / w - m[1] * m[1],
            self.c[2] / w - m[2] * m[2],
            self.c[3] / w - m[0] * m[1],
            self.c[4] / w - m[0] * m[2],
            self.c[5] / w - m[1] * m[2],
        ];
        let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
        if kind == Kind::Surface && self.count >= 3.0 {
            if let Some((n, ev)) = smallest_eigen(cov) {
                if ev[1] > FIT_RATIO * ev[0].max(0.0) && ev[1] > MIN_SPREAD * ev[2] {
                    let h = dot(d, n);
                    let t = [d[0] - h * n[0], d[1] - h * n[1], d[2] - h * n[2]];
                    let len = dot(t, t).sqrt();
                    let lim = TANGENTIAL_LIMIT * radius;
                    let k = if len > lim { lim / len } else { 1.0 };
                    return Fitted::Point([c[0] + k * t[0], c[1] + k * t[1], c[2] + k * t[2]]);
                }
            }
        }
        if let Some((u, ev)) = largest_eigen(cov) {
            if ev[2] > FIT_RATIO * ev[1].max(0.0) {
                return Fitted::Line { c, u, h: dot(d, u) };
            }
        }
        Fitted::Point(c)
    }
}

/// The result of a fit: a point, or a point c + h·u of a line whose parameter h still
/// has to be clamped to the samples' extent.
enum Fitted {
    Point([f64; 3]),
    Line { c: [f64; 3], u: [f64; 3], h: f64 },
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The symmetric matrix (xx, yy, zz, xy, xz, yz) times `v`.
fn sym3_mul(a: [f64; 6], v: [f64; 3]) -> [f64; 3] {
    let [xx, yy, zz, xy, xz, yz] = a;
    [
        xx * v[0] + xy * v[1] + xz * v[2],
        xy * v[0] + yy * v[1] + yz * v[2],
        xz * v[0] + yz * v[1] + zz * v[2],
    ]
}

/// `v` scaled to unit length, `None` when zero or not finite.
fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(v, v);
    (n > 0.0 && n.is_finite()).then(|| {
        let l = n.sqrt();
        v.map(|x| x / l)
    })
}

/// The eigenvalues, ascending, of the symmetric matrix `a` given one of its eigenvalues
/// `lambda` (the other two from the trace and the second invariant).
fn other_eigenvalues(a: [f64; 6], lambda: f64) -> [f64; 2] {
    let [xx, yy, zz, xy, xz, yz] = a;
    let trace = xx + yy + zz;
    let i2 = xx * yy + xx * zz + yy * zz - xy * xy - xz * xz - yz * yz;
    let s = trace - lambda;
    let p = i2 - lambda * s;
    let root = (s * s - 4.0 * p).max(0.0).sqrt();
    [(s - root) / 2.0, (s + root) / 2.0]
}

/// The column of the symmetric matrix `a` of largest norm.
fn largest_column(a: [f64; 6]) -> [f64; 3] {
    let [xx, yy, zz, xy, xz, yz] = a;
    let cols = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]];
    let mut best = cols[0];
    for c in &cols[1..] {
        if dot(*c, *c) > dot(best, best) {
            best = *c;
        }
    }
    best
}

/// Unit eigenvector of the smallest eigenvalue of the symmetric 3×3 matrix `a` (xx, yy,
/// zz, xy, xz, yz) and the eigenvalues ascending: power iteration on the adjugate (whose
/// dominant eigenvector it is, with ratio λ0/λ1), started from its largest column. Accurate
/// when λ0 is well separated from λ1, which the plane fit requires anyway.
fn smallest_eigen(a: [f64; 6]) -> Option<([f64; 3], [f64; 3])> {
    let [xx, yy, zz, xy, xz, yz] = a;
    let rows = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]];
    let c0 = cross(rows[1], rows[2]);
    let c1 = cross(rows[2], rows[0]);
    let c2 = cross(rows[0], rows[1]);
    let adj = [c0[0], c1[1], c2[2], c0[1], c0[2], c1[2]];
    let mut n = unit(largest_column(adj))?;
    for _ in 0..3 {
        n = unit(sym3_mul(adj, n))?;
    }
    let l0 = dot(n, sym3_mul(a, n));
    let [l1, l2] = other_eigenvalues(a, l0);
    Some((n, [l0, l1, l2]))
}

/// Unit eigenvector of the largest eigenvalue of `a` and the eigenvalues ascending: power
/// iteration (ratio λ1/λ2) started from the largest column. Accurate when λ2 is well
/// separated from λ1, which the line fit requires anyway.
fn largest_eigen(a: [f64; 6]) -> Option<([f64; 3], [f64; 3])> {
    let mut u = unit(largest_column(a))?;
    for _ in 0..5 {
        u = unit(sym3_mul(a, u))?;
    }
    let l2 = dot(u, sym3_mul(a, u));
    let [l0, l1] = other_eigenvalues(a, l2);
    Some((u, [l0, l1, l2]))
}

// ---- build ----

/// A label sample type the build pass is generic over.
trait Label:
    Copy + Eq + Default + Send + Sync + BitXor<Output = Self> + BitOr<Output = Self> + 'static
{
    fn get(self) -> u32;
    /// The sample of label `v` (which fits the type: it is a label of the volume).
    fn of(v: u32) -> Self;
}

impl Label for u8 {
    fn get(self) -> u32 {
        self as u32
    }
    fn of(v: u32) -> Self {
        v as u8
    }
}

impl Label for u16 {
    fn get(self) -> u32 {
        self as u32
    }
    fn of(v: u32) -> Self {
        v as u16
    }
}

impl Label for u32 {
    fn get(self) -> u32 {
        self
    }
    fn of(v: u32) -> Self {
        v
    }
}

/// Whether every sample of `samples` equals `value` (branch-free, vectorizable).
#[inline(always)]
fn all_equal<T: Label>(samples: &[T], value: T) -> bool {
    samples
        .iter()
        .fold(T::default(), |acc, &x| acc | (x ^ value))
        == T::default()
}

/// The index maps of the build, with the crate's integer-key hasher.
type KeyMap<K> = LabelMap<K, usize>;

/// One group's samples in one slab: bins sorted by key, their sample counts, offsets.
#[derive(Debug, Default)]
struct Part {
    keys: Vec<u64>,
    counts: Vec<u32>,
    samples: Vec<u16>,
}

impl Part {
    /// Sorts the packed sample positions and splits them into bins.
    fn from_positions(mut positions: Vec<u64>) -> Part {
        if positions.len() > 1 << 16 {
            positions.par_sort_unstable();
        } else {
            positions.sort_unstable();
        }
        let mut part = Part {
            samples: Vec::with_capacity(positions.len()),
            ..Part::default()
        };
        for &p in &positions {
            let key = p >> OFFSET_BITS;
            if part.keys.last() != Some(&key) {
                part.keys.push(key);
                part.counts.push(0);
            }
            if let Some(c) = part.counts.last_mut() {
                *c += 1;
            }
            part.samples.push((p & low_mask(OFFSET_BITS)) as u16);
        }
        part
    }
}

/// What one slab contributes: groups sorted by key.
#[derive(Debug, Default)]
struct SlabParts {
    pairs: Vec<(u64, Part)>,
    triples: Vec<(u128, Part)>,
    surface: Part,
    faces: u64,
    surface_faces: u64,
    junction_samples: u64,
}

/// The per-slab accumulator: packed positions per group.
struct SlabScan<'g> {
    grid: &'g BinGrid,
    background: u32,
    pair_index: KeyMap<u64>,
    pairs: Vec<(u64, Vec<u64>)>,
    pair_cache: [(u64, usize); 3],
    triple_index: KeyMap<u128>,
    triples: Vec<(u128, Vec<u64>)>,
    triple_cache: (u128, usize),
    surface: Vec<u64>,
}

impl SlabScan<'_> {
    /// One voxel face between labels `u != v` normal to `axis`, centred at half-voxel `h`.
    #[inline(always)]
    fn face(&mut self, axis: usize, u: u32, v: u32, h: [u64; 3]) {
        let key = pair_key(u, v);
        let pos = self.grid.pos(h);
        let idx = if self.pair_cache[axis].0 == key {
            self.pair_cache[axis].1
        } else {
            let next = self.pairs.len();
            let idx = *self.pair_index.entry(key).or_insert(next);
            if idx == next {
                self.pairs.push((key, Vec::new()));
            }
            self.pair_cache[axis] = (key, idx);
            idx
        };
        self.pairs[idx].1.push(pos);
        if u == self.background || v == self.background {
            self.surface.push(pos);
        }
    }

    /// A cube based at voxel (i, j, k) whose labels are not all equal.
    #[inline]
    fn cube(&mut self, mut labels: [u32; 8], i: usize, j: usize, k: usize) {
        if two_labels(&labels) {
            return;
        }
        labels.sort_unstable();
        let mut distinct = [0u32; 8];
        let mut n = 0;
        for (idx, &l) in labels.iter().enumerate() {
            if idx == 0 || l != labels[idx - 1] {
                distinct[n] = l;
                n += 1;
            }
        }
        let pos = self
            .grid
            .pos([2 * i as u64 + 1, 2 * j as u64 + 1, 2 * k as u64 + 1]);
        for a in 0..n {
            for b in a + 1..n {
                for c in b + 1..n {
                    let key = (distinct[a] as u128) << 64
                        | (distinct[b] as u128) << 32
                        | distinct[c] as u128;
                    let idx = if self.triple_cache.0 == key {
                        self.triple_cache.1
                    } else {
                        let next = self.triples.len();
                        let idx = *self.triple_index.entry(key).or_insert(next);
                        if idx == next {
                            self.triples.push((key, Vec::new()));
                        }
                        self.triple_cache = (key, idx);
                        idx
                    };
                    self.triples[idx].1.push(pos);
                }
            }
        }
    }

    /// One row (j, k) with the rows above it in y (`b`), z (`c`) and both (`d`), if any.
    fn row<T: Label>(
        &mut self,
        a: &[T],
        b: Option<&[T]>,
        c: Option<&[T]>,
        d: Option<&[T]>,
        j: usize,
        k: usize,
    ) {
        let (Some(b), Some(c), Some(d)) = (b, c, d) else {
            // The last row of a plane or the last plane: no fast path (few rows).
            for p in 0..a.len() {
                self.voxel(a, b, c, d, p, j, k);
            }
            return;
        };
        let nx = a.len();
        let mut i = 0;
        while i + CHUNK < nx {
            let window = |r: &[T]| -> [T; CHUNK + 1] {
                r.get(i..i + CHUNK + 1)
                    .and_then(|w| w.try_into().ok())
                    .unwrap_or([T::default(); CHUNK + 1])
            };
            let (wa, wb, wc, wd) = (window(a), window(b), window(c), window(d));
            let v = wa[0];
            if !(all_equal(&wa, v) && all_equal(&wb, v) && all_equal(&wc, v) && all_equal(&wd, v)) {
                for p in 0..CHUNK {
                    let n = [
                        wa[p + 1],
                        wb[p],
                        wb[p + 1],
                        wc[p],
                        wc[p + 1],
                        wd[p],
                        wd[p + 1],
                    ];
                    self.interior_voxel(wa[p], n, i + p, j, k);
                }
            }
            i += CHUNK;
        }
        for p in i..nx.saturating_sub(1) {
            let n = [a[p + 1], b[p], b[p + 1], c[p], c[p + 1], d[p], d[p + 1]];
            self.interior_voxel(a[p], n, p, j, k);
        }
        if nx > 0 {
            self.voxel(a, Some(b), Some(c), Some(d), nx - 1, j, k);
        }
    }

    /// Voxel `v` at (p, j, k) with p + 1 < nx and the rows above in y and z, its cube's
    /// other labels `n` = (+x, +y, +xy, +z, +xz, +yz, +xyz): faces and cube, skipped at
    /// once when the cube is uniform.
    #[inline(always)]
    fn interior_voxel<T: Label>(&mut self, v: T, n: [T; 7], p: usize, j: usize, k: usize) {
        let [ax, by, bx, cz, cx, dd, dx] = n;
        let mixed = (ax ^ v) | (by ^ v) | (bx ^ v) | (cz ^ v) | (cx ^ v) | (dd ^ v) | (dx ^ v);
        if mixed == T::default() {
            return;
        }
        let (hi, hj, hk) = (2 * p as u64, 2 * j as u64, 2 * k as u64);
        if ax != v {
            self.face(0, v.get(), ax.get(), [hi + 1, hj, hk]);
        }
        if by != v {
            self.face(1, v.get(), by.get(), [hi, hj + 1, hk]);
        }
        if cz != v {
            self.face(2, v.get(), cz.get(), [hi, hj, hk + 1]);
        }
        self.cube([v, ax, by, bx, cz, cx, dd, dx].map(Label::get), p, j, k);
    }

    /// The faces toward +x, +y, +z of voxel (p, j, k) and the cube based there.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn voxel<T: Label>(
        &mut self,
        a: &[T],
        b: Option<&[T]>,
        c: Option<&[T]>,
        d: Option<&[T]>,
        p: usize,
        j: usize,
        k: usize,
    ) {
        let v = a[p];
        let ax = a.get(p + 1).copied().unwrap_or(v);
        let by = b.map_or(v, |r| r[p]);
        let cz = c.map_or(v, |r| r[p]);
        let (hi, hj, hk) = (2 * p as u64, 2 * j as u64, 2 * k as u64);
        if ax != v {
            self.face(0, v.get(), ax.get(), [hi + 1, hj, hk]);
        }
        if by != v {
            self.face(1, v.get(), by.get(), [hi, hj + 1, hk]);
        }
        if cz != v {
            self.face(2, v.get(), cz.get(), [hi, hj, hk + 1]);
        }
        if let (true, Some(b), Some(c), Some(d)) = (p + 1 < a.len(), b, c, d) {
            let (bx, cx, dd, dx) = (b[p + 1], c[p + 1], d[p], d[p + 1]);
            let mixed = (ax ^ v) | (by ^ v) | (bx ^ v) | (cz ^ v) | (cx ^ v) | (dd ^ v) | (dx ^ v);
            if mixed != T::default() {
                self.cube([v, ax, by, bx, cz, cx, dd, dx].map(Label::get), p, j, k);
            }
        }
    }

    fn finish(self) -> SlabParts {
        let faces = self.pairs.iter().map(|(_, v)| v.len() as u64).sum();
        let junction_samples = self.triples.iter().map(|(_, v)| v.len() as u64).sum();
        let surface_faces = self.surface.len() as u64;
        let mut pairs: Vec<(u64, Part)> = self
            .pairs
            .into_iter()
            .map(|(k, v)| (k, Part::from_positions(v)))
            .collect();
        pairs.sort_unstable_by_key(|p| p.0);
        let mut triples: Vec<(u128, Part)> = self
            .triples
            .into_iter()
            .map(|(k, v)| (k, Part::from_positions(v)))
            .collect();
        triples.sort_unstable_by_key(|p| p.0);
        SlabParts {
            pairs,
            triples,
            surface: Part::from_positions(self.surface),
            faces,
            surface_faces,
            junction_samples,
        }
    }
}

/// Whether the 8 labels (not all equal) take exactly 2 values.
#[inline]
fn two_labels(cube: &[u32; 8]) -> bool {
    let v = cube[0];
    let mut w = v;
    for &x in &cube[1..] {
        if x != v {
            if w == v {
                w = x;
            } else if x != w {
                return false;
            }
        }
    }
    true
}

/// Scans planes `z0..z1` (faces and cubes based there) of `data`.
fn scan_slab<T: Label>(
    data: &[T],
    shape: [usize; 3],
    background: u32,
    grid: &BinGrid,
    z0: usize,
    z1: usize,
) -> SlabParts {
    let [nx, ny, nz] = shape;
    let mut scan = SlabScan {
        grid,
        background,
        pair_index: KeyMap::default(),
        pairs: Vec::new(),
        pair_cache: [(0, 0); 3],
        triple_index: KeyMap::default(),
        triples: Vec::new(),
        triple_cache: (0, 0),
        surface: Vec::new(),
    };
    let row = |j: usize, k: usize| &data[nx * (j + ny * k)..nx * (j + ny * k + 1)];
    for k in z0..z1 {
        for j in 0..ny {
            let b = (j + 1 < ny).then(|| row(j + 1, k));
            let c = (k + 1 < nz).then(|| row(j, k + 1));
            let d = (j + 1 < ny && k + 1 < nz).then(|| row(j + 1, k + 1));
            scan.row(row(j, k), b, c, d, j, k);
        }
    }
    scan.finish()
}

/// Builds the index of `data`, padded with a layer of background first when
/// [`BoundaryOptions::outside_is_background`] asks for it and a cell touches the border.
fn build_padded<T: Label>(
    data: &[T],
    volume: &LabelVolume,
    options: &BoundaryOptions,
) -> ImageBoundary {
    let shape = volume.shape();
    let background = T::of(volume.background());
    if !options.outside_is_background || !touches_border(data, shape, background) {
        return build_samples(data, shape, volume, options);
    }
    let padded = pad(data, shape, background);
    let mut out = build_samples(&padded, shape.map(|n| n + 2), volume, options);
    out.shift = volume.voxel_size();
    out
}

/// Whether a voxel on a face of the box is not `background` (false for a malformed
/// `data`, which the build then treats as empty).
fn touches_border<T: Label>(data: &[T], [nx, ny, nz]: [usize; 3], background: T) -> bool {
    if nx * ny * nz != data.len() || data.is_empty() {
        return false;
    }
    let at = |i: usize, j: usize, k: usize| data[i + nx * (j + ny * k)] != background;
    let plane = nx * ny;
    data[..plane].iter().any(|&v| v != background)
        || data[plane * (nz - 1)..].iter().any(|&v| v != background)
        || (0..nz).any(|k| {
            (0..nx).any(|i| at(i, 0, k) || at(i, ny - 1, k))
                || (0..ny).any(|j| at(0, j, k) || at(nx - 1, j, k))
        })
}

/// `data` inside one layer of `background` on every side (shape + 2 per axis).
fn pad<T: Label>(data: &[T], [nx, ny, nz]: [usize; 3], background: T) -> Vec<T> {
    let (px, py) = (nx + 2, ny + 2);
    let mut out = vec![background; px * py * (nz + 2)];
    for k in 0..nz {
        for j in 0..ny {
            let src = nx * (j + ny * k);
            let dst = 1 + px * (j + 1 + py * (k + 1));
            out[dst..dst + nx].copy_from_slice(&data[src..src + nx]);
        }
    }
    out
}

/// Builds the index of `data` of `shape` (the voxel size and background of `volume`).
fn build_samples<T: Label>(
    data: &[T],
    shape: [usize; 3],
    volume: &LabelVolume,
    options: &BoundaryOptions,
) -> ImageBoundary {
    let mut out = ImageBoundary::empty(volume, options);
    let count = shape.iter().try_fold(1usize, |acc, &n| acc.checked_mul(n));
    if data.is_empty() || count != Some(data.len()) {
        return out;
    }
    let Some(grid) = BinGrid::new(shape, options.bin_voxels) else {
        return out;
    };
    let b = grid.bin_voxels();
    let vs = volume.voxel_size();
    out.grid = grid;
    out.bin_width_min = vs.iter().copied().fold(f64::INFINITY, f64::min) * b as f64;

    // Slabs of whole z-bins, about 4 per thread; the result does not depend on them.
    let z_bins = shape[2].div_ceil(b);
    let wanted = (rayon::current_num_threads() * 4).max(1);
    let per_slab = z_bins.div_ceil(wanted).max(1);
    let slabs: Vec<(usize, usize)> = (0..z_bins)
        .step_by(per_slab)
        .map(|zb| (zb * b, ((zb + per_slab) * b).min(shape[2])))
        .collect();
    let background = volume.background();
    let parts: Vec<SlabParts> = slabs
        .par_iter()
        .map(|&(z0, z1)| scan_slab(data, shape, background, &grid, z0, z1))
        .collect();
    assemble(&mut out, parts);
    out
}

/// Concatenates the slab parts, group by group, slab after slab.
fn assemble(out: &mut ImageBoundary, parts: Vec<SlabParts>) {
    let mut total_bins = 0;
    let mut total_samples = 0;
    for p in &parts {
        out.faces += p.faces;
        out.surface_faces += p.surface_faces;
        out.junction_samples += p.junction_samples;
        let groups = p
            .pairs
            .iter()
            .map(|(_, g)| g)
            .chain(p.triples.iter().map(|(_, g)| g))
            .chain([&p.surface]);
        for g in groups {
            total_bins += g.keys.len();
            total_samples += g.samples.len();
        }
    }
    out.bins = Vec::with_capacity(total_bins + 1);
    out.samples = Vec::with_capacity(total_samples);

    let mut pairs: Vec<(u64, Part)> = Vec::new();
    let mut triples: Vec<(u128, Part)> = Vec::new();
    let mut surfaces: Vec<Part> = Vec::new();
    for p in parts {
        pairs.extend(p.pairs);
        triples.extend(p.triples);
        surfaces.push(p.surface);
    }
    // Stable sorts: within a key, the parts stay in slab order.
    pairs.sort_by_key(|p| p.0);
    triples.sort_by_key(|p| p.0);

    let (keys, groups) = append_groups(out, pairs);
    out.pair_keys = keys;
    out.pair_groups = groups;
    let (keys, groups) = append_groups(out, triples);
    out.triple_keys = keys
        .into_iter()
        .map(|k| [(k >> 64) as u32, (k >> 32) as u32, k as u32])
        .collect();
    out.triple_groups = groups;
    out.surface = append_group(out, surfaces);
    out.bins.push(Bin {
        key: u64::MAX,
        start: out.samples.len() as u64,
    });
    out.cells.shrink_to_fit();
}

/// Appends the groups of `parts` (sorted by key, slab order within a key).
fn append_groups<K: Copy + Eq>(
    out: &mut ImageBoundary,
    parts: Vec<(K, Part)>,
) -> (Vec<K>, Vec<Group>) {
    let mut keys = Vec::new();
    let mut groups = Vec::new();
    let mut iter = parts.into_iter().peekable();
    while let Some((key, part)) = iter.next() {
        let mut same = vec![part];
        while let Some((_, p)) = iter.next_if(|(k, _)| *k == key) {
            same.push(p);
        }
        keys.push(key);
        groups.push(append_group(out, same));
    }
    keys.shrink_to_fit();
    groups.shrink_to_fit();
    (keys, groups)
}

/// Appends one group made of `parts` (in slab order, so their bins are in key order),
/// with a dense bin table when it is not much larger than the bins.
fn append_group(out: &mut ImageBoundary, parts: Vec<Part>) -> Group {
    let start = out.bins.len();
    let mut lo = [u64::MAX; 3];
    let mut hi = [0u64; 3];
    for part in parts {
        let mut next = out.samples.len() as u64;
        for (&key, &count) in part.keys.iter().zip(&part.counts) {
            let b = out.grid.coords(key);
            for a in 0..3 {
                lo[a] = lo[a].min(b[a]);
                hi[a] = hi[a].max(b[a]);
            }
            out.bins.push(Bin { key, start: next });
            next += count as u64;
        }
        out.samples.extend_from_slice(&part.samples);
    }
    let end = out.bins.len();
    if start == end {
        return Group {
            start,
            end,
            ..Group::default()
        };
    }
    let mut group = Group {
        start,
        end,
        cells: NO_CELLS,
        lo,
        hi,
    };
    let dims: [u64; 3] = std::array::from_fn(|a| hi[a] - lo[a] + 1);
    let positions = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
    let bins = (end - start) as u64;
    if positions <= DENSE_FACTOR * bins + DENSE_EXTRA && bins < u32::MAX as u64 {
        group.cells = out.cells.len();
        out.cells.resize(out.cells.len() + positions as usize, 0);
        for t in start..end {
            let b = out.grid.coords(out.bins[t].key);
            let i = ((b[2] - lo[2]) * dims[1] + (b[1] - lo[1])) * dims[0] + (b[0] - lo[0]);
            out.cells[group.cells + i as usize] = (t - start + 1) as u32;
        }
    }
    group
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::synth::{SynthParams, dome_tissue};
    use crate::rng::Rng;

    /// A volume of `shape` whose voxel (i, j, k) has label `f(i, j, k)`, stored with
    /// `bytes` bytes per sample (1, 2 or 4).
    fn volume_of(
        shape: [usize; 3],
        vs: [f64; 3],
        bg: u32,
        bytes: usize,
        f: impl Fn(usize, usize, usize) -> u32,
    ) -> LabelVolume {
        let mut labels = Vec::with_capacity(shape.iter().product());
        for k in 0..shape[2] {
            for j in 0..shape[1] {
                for i in 0..shape[0] {
                    labels.push(f(i, j, k));
                }
            }
        }
        let data = match bytes {
            1 => LabelData::U8(labels.iter().map(|&l| l as u8).collect()),
            2 => LabelData::U16(labels.iter().map(|&l| l as u16).collect()),
            _ => LabelData::U32(labels),
        };
        LabelVolume::new(shape, vs, bg, data).unwrap()
    }

    fn options(smoothing: Smoothing, bin_voxels: usize) -> BoundaryOptions {
        BoundaryOptions {
            smoothing,
            bin_voxels,
            outside_is_background: false,
            ..BoundaryOptions::default()
        }
    }

    /// The default options, indexing only the faces inside the box.
    fn inside_only() -> BoundaryOptions {
        BoundaryOptions {
            outside_is_background: false,
            ..BoundaryOptions::default()
        }
    }

    #[test]
    fn the_outside_of_the_box_is_background_for_cut_cells() {
        // Two cells fill the box (x < 6 -> 2, else 3), no background voxel at all.
        let vs = [0.5, 0.4, 0.3];
        let volume = volume_of([12, 10, 9], vs, 1, 2, |i, _, _| 2 + (i >= 6) as u32);
        let inside = ImageBoundary::build(&volume, &options(Smoothing::Fit, 4));
        assert!(!inside.has_wall([2, 1]) && inside.surface_target([0.0; 3], 100.0).is_none());
        let ib = ImageBoundary::build(&volume, &BoundaryOptions::default());
        assert!(ib.has_wall([2, 1]) && ib.has_wall([3, 1]) && ib.has_wall([2, 3]));
        assert!(ib.has_junction([1, 2, 3]));
        // Cell 2's cut surface on the x = 0 face of the box lies half a voxel out.
        let t = ib.wall_target([2, 1], [0.4, 2.0, 1.2], 10.0).unwrap();
        assert!((t[0] + 0.25).abs() < 1e-9, "{t:?}");
        assert!(
            (t[1] - 2.0).abs() < 1e-9 && (t[2] - 1.2).abs() < 1e-9,
            "{t:?}"
        );
        // The y = max face (y = 9.5 voxels = 3.8 µm) of cell 3.
        let t = ib.surface_target([4.0, 3.5, 1.2], 10.0).unwrap();
        assert!((t[1] - 3.8).abs() < 1e-9, "{t:?}");
        // The junction of both cells with the outside on the z = 0 face: x = 2.75, z = -0.15.
        let t = ib
            .junction_target([1, 2, 3], [2.7, 2.0, 0.1], 10.0)
            .unwrap();
        assert!(
            (t[0] - 2.75).abs() < 1e-9 && (t[2] + 0.15).abs() < 1e-9,
            "{t:?}"
        );
        // The inner wall is where it was, every sample reported in image coordinates.
        let sorted = |mut w: Vec<[f64; 3]>| {
            w.sort_by(|a, b| a.partial_cmp(b).unwrap());
            w
        };
        let (wall, before) = (
            sorted(ib.wall_samples([2, 3])),
            sorted(inside.wall_samples([2, 3])),
        );
        assert_eq!(wall.len(), before.len());
        assert!(
            wall.iter()
                .zip(&before)
                .all(|(p, q)| norm(sub(*p, *q)) < 1e-9)
        );
        assert!(wall.iter().all(|p| (p[0] - 2.75).abs() < 1e-9));
        // A one-voxel cell is closed by its six faces with the outside.
        let one = volume_of([1, 1, 1], [1.0; 3], 1, 1, |_, _, _| 5);
        assert_eq!(
            ImageBoundary::build(&one, &BoundaryOptions::default())
                .stats()
                .faces,
            6
        );
    }

    const MODES: [Smoothing; 3] = [Smoothing::Nearest, Smoothing::Mean, Smoothing::Fit];

    fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }

    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }

    #[test]
    fn wall_target_lies_on_the_plane_between_two_boxes() {
        // x < 6 -> 2, else 3: the faces lie on x = 5.5 voxels = 2.75 µm.
        let vs = [0.5, 0.4, 0.3];
        let c = 2.75;
        for bytes in [1, 2, 4] {
            let volume = volume_of([12, 10, 9], vs, 1, bytes, |i, _, _| 2 + (i >= 6) as u32);
            for mode in MODES {
                let ib = ImageBoundary::build(&volume, &options(mode, 4));
                assert!(ib.has_wall([3, 2]) && ib.has_wall([2, 3]));
                let r = ib.smoothing_radius();
                assert!(
                    (r - 1.25).abs() < 1e-12,
                    "default radius 2.5 voxels of 0.5 µm"
                );
                let mut rng = Rng::new(7);
                for _ in 0..300 {
                    let x = [
                        rng.uniform(-1.0, 6.5),
                        rng.uniform(0.0, 3.6),
                        rng.uniform(0.0, 2.4),
                    ];
                    let t = ib.wall_target([3, 2], x, 10.0).unwrap();
                    assert!((t[0] - c).abs() < 1e-9, "{mode:?} {x:?} -> {t:?}");
                    let tangential = norm([0.0, t[1] - x[1], t[2] - x[2]]);
                    match mode {
                        // The query's projection, exactly.
                        Smoothing::Fit => assert!(tangential < 1e-9, "{x:?} -> {t:?}"),
                        Smoothing::Mean => assert!(tangential <= r, "{x:?} -> {t:?}"),
                        Smoothing::Nearest => assert!(tangential <= 0.26, "{x:?} -> {t:?}"),
                    }
                }
                // max_distance bounds the distance to the nearest face centre.
                let x = [0.5, 1.2, 0.9];
                assert!(ib.wall_target([2, 3], x, 2.2).is_none());
                assert!(ib.wall_target([2, 3], x, 2.25).is_some());
                assert!(ib.wall_target([2, 3], x, f64::INFINITY).is_some());
            }
        }
    }

    #[test]
    fn none_for_absent_non_adjacent_and_invalid_queries() {
        // Stripes 2 | 3 | 4 along x, no background voxel.
        let volume = volume_of([9, 5, 4], [1.0; 3], 1, 2, |i, _, _| 2 + (i / 3) as u32);
        let ib = ImageBoundary::build(&volume, &inside_only());
        let x = [4.0, 2.0, 1.0];
        assert!(ib.wall_target([2, 3], x, 5.0).is_some());
        assert!(ib.wall_target([4, 3], x, 5.0).is_some());
        assert!(!ib.has_wall([2, 4]) && ib.wall_target([2, 4], x, 100.0).is_none());
        assert!(ib.wall_target([2, 99], x, 100.0).is_none());
        assert!(ib.wall_target([2, 2], x, 100.0).is_none());
        assert!(
            ib.wall_target([2, 3], [f64::NAN, 0.0, 0.0], 100.0)
                .is_none()
        );
        assert!(
            ib.wall_target([2, 3], [f64::INFINITY, 0.0, 0.0], 100.0)
                .is_none()
        );
        assert!(ib.wall_target([2, 3], x, -1.0).is_none());
        assert!(ib.wall_target([2, 3], x, f64::NAN).is_none());
        // A point outside the image, no distance limit: still answered.
        assert!(
            ib.wall_target([2, 3], [-50.0, 70.0, -3.0], f64::INFINITY)
                .is_some()
        );
        assert!(!ib.has_junction([2, 3, 4]));
        assert!(ib.junction_target([2, 3, 4], x, 100.0).is_none());
        assert!(ib.junction_target([2, 2, 3], x, 100.0).is_none());
        assert!(ib.surface_target(x, 100.0).is_none(), "no background voxel");
        assert_eq!(ib.pairs().collect::<Vec<_>>(), vec![[2, 3], [3, 4]]);
        let s = ib.stats();
        assert_eq!((s.faces, s.surface_faces, s.junction_samples), (40, 0, 0));
        assert_eq!((s.pairs, s.triples), (2, 0));
    }

    #[test]
    fn surface_target_of_a_sphere_is_within_half_a_voxel_of_its_radius() {
        let v = 0.25;
        let centre = [4.93, 5.02, 5.11];
        let radius = 3.5;
        let volume = volume_of([40, 40, 40], [v; 3], 1, 2, |i, j, k| {
            let p = [i as f64 * v, j as f64 * v, k as f64 * v];
            if norm(sub(p, centre)) <= radius { 2 } else { 1 }
        });
        let mut rms = Vec::new();
        for mode in MODES {
            let ib = ImageBoundary::build(&volume, &options(mode, 4));
            let mut rng = Rng::new(3);
            let mut sum2 = 0.0;
            let n = 2000;
            for _ in 0..n {
                let d = [rng.normal(), rng.normal(), rng.normal()];
                let l = norm(d);
                let rho = radius + rng.uniform(-0.75, 0.75);
                let x: [f64; 3] = std::array::from_fn(|a| centre[a] + d[a] / l * rho);
                let t = ib.surface_target(x, 2.0).unwrap();
                assert_eq!(ib.wall_target([2, 1], x, 2.0), Some(t));
                let err = norm(sub(t, centre)) - radius;
                assert!(
                    err.abs() <= 0.5 * v,
                    "{mode:?}: {x:?} -> {t:?}, error {err}"
                );
                sum2 += err * err;
            }
            rms.push((sum2 / n as f64).sqrt());
        }
        // The smoothed targets are much closer to the sphere than the staircase.
        assert!(
            rms[1] < 0.5 * rms[0] && rms[2] < 0.5 * rms[0],
            "rms {rms:?}"
        );
        assert!(rms[2] < 0.15 * v, "rms {rms:?}");
    }

    #[test]
    fn smoothed_targets_are_close_to_an_oblique_plane() {
        let v = 0.3;
        let n = {
            let n = [0.8, 0.5, 0.33];
            let l = norm(n);
            n.map(|x| x / l)
        };
        let c = 4.1;
        let volume = volume_of([40, 36, 32], [v; 3], 1, 2, |i, j, k| {
            let p = [i as f64 * v, j as f64 * v, k as f64 * v];
            if dot(p, n) < c { 2 } else { 3 }
        });
        let mut rms = Vec::new();
        for mode in MODES {
            let ib = ImageBoundary::build(&volume, &options(mode, 4));
            let mut rng = Rng::new(5);
            let mut sum2 = 0.0;
            let count = 2000;
            for _ in 0..count {
                // Points within 1 µm of the plane, inside the image away from its faces.
                let mut x = [
                    rng.uniform(2.0, 10.0),
                    rng.uniform(2.0, 8.5),
                    rng.uniform(2.0, 7.5),
                ];
                let h = dot(x, n) - c - rng.uniform(-1.0, 1.0);
                x = std::array::from_fn(|a| x[a] - h * n[a]);
                if x.iter().any(|&v| !(1.0..=8.0).contains(&v)) {
                    continue; // near the image faces the wall is cut off
                }
                let t = ib.wall_target([2, 3], x, 2.0).unwrap();
                let err = dot(t, n) - c;
                assert!(err.abs() <= 0.5 * v, "{mode:?}: {x:?} -> {t:?}");
                sum2 += err * err;
            }
            rms.push((sum2 / count as f64).sqrt());
        }
        assert!(
            rms[1] < 0.5 * rms[0] && rms[2] < 0.5 * rms[0],
            "rms {rms:?}"
        );
        assert!(rms[2] < 0.1 * v, "rms {rms:?}");
    }

    #[test]
    fn junction_target_lies_on_the_line_of_three_boxes() {
        // x < 5: 2 (y < 4) or 3; x >= 5: 4; background above z = 6 voxels.
        let vs = [0.3, 0.4, 0.5];
        let label = |i: usize, j: usize, k: usize| {
            if k >= 7 {
                1
            } else if i >= 5 {
                4
            } else if j < 4 {
                2
            } else {
                3
            }
        };
        let (lx, ly) = (4.5 * 0.3, 3.5 * 0.4);
        for bytes in [1, 4] {
            let volume = volume_of([10, 9, 9], vs, 1, bytes, label);
            for mode in MODES {
                let ib = ImageBoundary::build(&volume, &options(mode, 2));
                let r = ib.smoothing_radius();
                assert!(ib.has_junction([4, 2, 3]));
                // Cubes based on planes 0..=6 (plane 6 also holds the background above).
                assert_eq!(ib.junction_samples([2, 3, 4]).len(), 7);
                let mut rng = Rng::new(11);
                for _ in 0..200 {
                    let x = [
                        rng.uniform(0.5, 2.0),
                        rng.uniform(0.8, 2.0),
                        rng.uniform(-0.5, 3.5),
                    ];
                    let t = ib.junction_target([3, 4, 2], x, 3.0).unwrap();
                    assert!(
                        (t[0] - lx).abs() < 1e-9 && (t[1] - ly).abs() < 1e-9,
                        "{t:?}"
                    );
                    // The cube centres run from z = 0.25 to 3.25 µm.
                    assert!(t[2] >= 0.25 - 1e-9 && t[2] <= 3.25 + 1e-9, "{t:?}");
                    if mode == Smoothing::Fit && x[2] > 0.25 + r && x[2] < 3.25 - r {
                        assert!((t[2] - x[2]).abs() < 1e-6, "{x:?} -> {t:?}");
                    }
                    if mode != Smoothing::Nearest {
                        assert!((t[2] - x[2].clamp(0.25, 3.25)).abs() <= r + 1e-9);
                    }
                }
                // With the background: the cubes based on plane 6 that hold 1, 2 and 3.
                let t = ib.junction_target([3, 1, 2], [0.2, 1.0, 3.0], 2.0).unwrap();
                assert!(
                    (t[1] - ly).abs() < 1e-9 && (t[2] - 3.25).abs() < 1e-9,
                    "{t:?}"
                );
                assert!(
                    ib.junction_target([3, 1, 2], [0.2, 1.0, 3.0], 0.1)
                        .is_none()
                );
                let s = ib.surface_target([1.0, 1.0, 4.0], 1.0).unwrap();
                assert!((s[2] - 3.25).abs() < 1e-9, "{s:?}");
            }
        }
    }

    /// Random Voronoi labels (seed 0 = background 1) in a 3-byte-safe label range.
    fn voronoi(shape: [usize; 3], vs: [f64; 3], seeds: usize, seed: u64) -> LabelVolume {
        let mut rng = Rng::new(seed);
        let points: Vec<[f64; 3]> = (0..seeds)
            .map(|_| std::array::from_fn(|a| rng.uniform(0.0, shape[a] as f64 * vs[a])))
            .collect();
        volume_of(shape, vs, 1, 4, |i, j, k| {
            let p = [i as f64 * vs[0], j as f64 * vs[1], k as f64 * vs[2]];
            let nearest = (0..seeds)
                .min_by(|&a, &b| dist2(points[a], p).total_cmp(&dist2(points[b], p)))
                .unwrap_or(0);
            if nearest == 0 {
                1
            } else {
                1000 + nearest as u32 * 7919
            }
        })
    }

    /// Every face centre per sorted pair and cube centre per sorted triple, by brute force.
    #[allow(clippy::type_complexity)]
    fn brute_force(
        volume: &LabelVolume,
    ) -> (
        std::collections::BTreeMap<[u32; 2], Vec<[f64; 3]>>,
        std::collections::BTreeMap<[u32; 3], Vec<[f64; 3]>>,
    ) {
        let [nx, ny, nz] = volume.shape();
        let vs = volume.voxel_size();
        let mut walls = std::collections::BTreeMap::new();
        let mut junctions = std::collections::BTreeMap::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let l = volume.label(i, j, k);
                    for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        let (a, b, c) = (i + di, j + dj, k + dk);
                        if a < nx && b < ny && c < nz && volume.label(a, b, c) != l {
                            let m = volume.label(a, b, c);
                            let p = [
                                (i + a) as f64 * vs[0] / 2.0,
                                (j + b) as f64 * vs[1] / 2.0,
                                (k + c) as f64 * vs[2] / 2.0,
                            ];
                            walls
                                .entry([l.min(m), l.max(m)])
                                .or_insert_with(Vec::new)
                                .push(p);
                        }
                    }
                    if i + 1 < nx && j + 1 < ny && k + 1 < nz {
                        let mut ls: Vec<u32> = (0..8)
                            .map(|c| volume.label(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2)))
                            .collect();
                        ls.sort_unstable();
                        ls.dedup();
                        let p = [
                            (i as f64 + 0.5) * vs[0],
                            (j as f64 + 0.5) * vs[1],
                            (k as f64 + 0.5) * vs[2],
                        ];
                        for a in 0..ls.len() {
                            for b in a + 1..ls.len() {
                                for c in b + 1..ls.len() {
                                    junctions
                                        .entry([ls[a], ls[b], ls[c]])
                                        .or_insert_with(Vec::new)
                                        .push(p);
                                }
                            }
                        }
                    }
                }
            }
        }
        (walls, junctions)
    }

    fn brute_nearest(samples: &[[f64; 3]], x: [f64; 3]) -> f64 {
        samples
            .iter()
            .map(|&p| dist2(p, x))
            .fold(f64::INFINITY, f64::min)
            .sqrt()
    }

    #[test]
    fn nearest_samples_match_brute_force() {
        let vs = [0.3, 0.25, 0.4];
        let volume = voronoi([41, 37, 23], vs, 9, 21);
        let (walls, junctions) = brute_force(&volume);
        let surface: Vec<[f64; 3]> = walls
            .iter()
            .filter(|(k, _)| k[0] == 1)
            .flat_map(|(_, v)| v.iter().copied())
            .collect();
        assert!(walls.len() > 10 && junctions.len() > 5 && !surface.is_empty());
        let extent = [41.0 * vs[0], 37.0 * vs[1], 23.0 * vs[2]];
        for bin in [2, 4, 8] {
            let ib = ImageBoundary::build(&volume, &options(Smoothing::Nearest, bin));
            assert_eq!(
                ib.pairs().collect::<Vec<_>>(),
                walls.keys().copied().collect::<Vec<_>>()
            );
            assert_eq!(ib.triples(), junctions.keys().copied().collect::<Vec<_>>());
            let s = ib.stats();
            assert_eq!(s.faces, walls.values().map(|v| v.len() as u64).sum::<u64>());
            assert_eq!(
                s.junction_samples,
                junctions.values().map(|v| v.len() as u64).sum::<u64>()
            );
            assert_eq!(s.surface_faces, surface.len() as u64);
            for (pair, samples) in &walls {
                let mut got = ib.wall_samples(*pair);
                let mut want = samples.clone();
                got.sort_by(|a, b| a.partial_cmp(b).unwrap());
                want.sort_by(|a, b| a.partial_cmp(b).unwrap());
                assert_eq!(got.len(), want.len());
                for (g, w) in got.iter().zip(&want) {
                    assert!(norm(sub(*g, *w)) < 1e-9);
                }
            }
            let mut rng = Rng::new(99);
            let pairs: Vec<&[u32; 2]> = walls.keys().collect();
            let triples: Vec<&[u32; 3]> = junctions.keys().collect();
            for q in 0..1500 {
                let x: [f64; 3] = std::array::from_fn(|a| rng.uniform(-1.0, extent[a] + 1.0));
                let max_d = [0.3, 1.0, 3.0, f64::INFINITY][q % 4];
                let check = |got: Option<[f64; 3]>, samples: &[[f64; 3]]| {
                    let want = brute_nearest(samples, x);
                    match got {
                        Some(t) => {
                            let d = norm(sub(t, x));
                            assert!((d - want).abs() < 1e-9 && d <= max_d + 1e-12);
                            assert!(samples.iter().any(|p| norm(sub(*p, t)) < 1e-9));
                        }
                        None => assert!(want > max_d, "missed {want} <= {max_d}"),
                    }
                };
                let pair = *pairs[rng.below(pairs.len() as u64) as usize];
                check(ib.wall_target(pair, x, max_d), &walls[&pair]);
                let triple = *triples[rng.below(triples.len() as u64) as usize];
                check(ib.junction_target(triple, x, max_d), &junctions[&triple]);
                check(ib.surface_target(x, max_d), &surface);
            }
        }
    }

    #[test]
    fn targets_do_not_depend_on_the_bin_size() {
        let volume = voronoi([30, 28, 26], [0.3; 3], 7, 4);
        let indexes: Vec<ImageBoundary> = [2, 4, 8]
            .iter()
            .map(|&b| ImageBoundary::build(&volume, &options(Smoothing::Fit, b)))
            .collect();
        let pairs: Vec<[u32; 2]> = indexes[0].pairs().collect();
        let mut rng = Rng::new(1);
        for _ in 0..1000 {
            let x: [f64; 3] = std::array::from_fn(|_| rng.uniform(0.0, 9.0));
            let pair = pairs[rng.below(pairs.len() as u64) as usize];
            let t: Vec<Option<[f64; 3]>> = indexes
                .iter()
                .map(|ib| ib.wall_target(pair, x, 2.0))
                .collect();
            for other in &t[1..] {
                match (t[0], *other) {
                    // f32 sums in another order: equal to ~1e-7 µm.
                    (Some(a), Some(b)) => assert!(norm(sub(a, b)) < 1e-6, "{a:?} {b:?}"),
                    (a, b) => assert_eq!(a, b),
                }
            }
        }
    }

    #[test]
    fn same_index_at_any_thread_count() {
        let params = SynthParams {
            shape: [60, 56, 48],
            voxel_size: [0.3; 3],
            cell_size: 3.0,
            ..SynthParams::default()
        };
        let volume = dome_tissue(&params).unwrap().volume;
        let build = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| ImageBoundary::build(&volume, &BoundaryOptions::default()))
        };
        let one = build(1);
        assert!(one.stats().triples > 20 && one.stats().surface_faces > 0);
        for threads in [2, 3] {
            let other = build(threads);
            assert!(one == other, "{threads} threads");
        }
        let a = crate::analysis::analyze(
            &volume,
            &crate::analysis::AnalysisOptions::default(),
            &crate::progress::Progress::none(),
        )
        .unwrap();
        let s = one.stats();
        assert_eq!(s.pairs, a.walls.len());
        assert_eq!(s.triples, a.junctions.len());
        let faces: u64 = a
            .walls
            .iter()
            .map(|w| w.face_counts.iter().sum::<u64>())
            .sum();
        assert_eq!(s.faces, faces);
        let cubes: u64 = a.junctions.iter().map(|j| j.cubes as u64).sum();
        assert_eq!(s.junction_samples, cubes);
        // Parallel queries give the sequential answers.
        let pairs: Vec<[u32; 2]> = one.pairs().collect();
        let queries: Vec<([u32; 2], [f64; 3])> = (0..2000)
            .map(|q| {
                let p = pairs[q % pairs.len()];
                let x = one.wall_samples(p)[0];
                (p, [x[0] + 0.3, x[1] - 0.2, x[2] + 0.1])
            })
            .collect();
        let seq: Vec<_> = queries
            .iter()
            .map(|&(p, x)| one.wall_target(p, x, 2.0))
            .collect();
        let par: Vec<_> = queries
            .par_iter()
            .map(|&(p, x)| one.wall_target(p, x, 2.0))
            .collect();
        assert_eq!(seq, par);
        assert!(seq.iter().all(|t| t.is_some()));
    }

    #[test]
    fn degenerate_images() {
        let one = volume_of([1, 1, 1], [1.0; 3], 1, 1, |_, _, _| 5);
        let ib = ImageBoundary::build(&one, &inside_only());
        assert_eq!(ib.stats().faces, 0);
        assert!(ib.surface_target([0.0; 3], f64::INFINITY).is_none());
        // A single label fills the image: no boundary at all.
        let uniform = volume_of([20, 19, 18], [0.5; 3], 1, 2, |_, _, _| 3);
        let ib = ImageBoundary::build(&uniform, &inside_only());
        let s = ib.stats();
        assert_eq!((s.faces, s.pairs, s.triples, s.bins), (0, 0, 0, 0));
        assert!(ib.wall_target([3, 1], [1.0; 3], 100.0).is_none());
        // One voxel thick along each axis in turn.
        for axis in 0..3 {
            let mut shape = [7, 6, 5];
            shape[axis] = 1;
            let v = volume_of(shape, [0.5; 3], 1, 2, |i, j, k| {
                1 + ((i + j + k) % 3 == 0) as u32 + (i + 2 * j + k > 6) as u32
            });
            let ib = ImageBoundary::build(&v, &inside_only());
            assert_eq!(ib.stats().junction_samples, 0, "no 2x2x2 cube");
            assert!(ib.stats().faces > 0);
            for pair in ib.pairs().collect::<Vec<_>>() {
                let t = ib.wall_target(pair, [1.0, 1.0, 1.0], 10.0).unwrap();
                assert!(t[axis].abs() < 1e-9, "{t:?}");
            }
        }
        // A single row and extreme labels.
        let row = volume_of(
            [9, 1, 1],
            [0.2; 3],
            0,
            4,
            |i, _, _| {
                if i < 4 { u32::MAX } else { 0 }
            },
        );
        let ib = ImageBoundary::build(&row, &inside_only());
        let t = ib.surface_target([5.0, 3.0, -2.0], f64::INFINITY).unwrap();
        assert!(norm(sub(t, [0.7, 0.0, 0.0])) < 1e-9, "{t:?}");
        assert!(ib.wall_target([0, u32::MAX], [0.0; 3], 0.71).is_some());
        assert!(ib.wall_target([0, u32::MAX], [0.0; 3], 0.69).is_none());
        // No smoothing with a non-positive radius.
        let opts = BoundaryOptions {
            smoothing_radius: Some(-1.0),
            ..BoundaryOptions::default()
        };
        let ib = ImageBoundary::build(&row, &opts);
        assert_eq!(ib.smoothing_radius(), 0.0);
        assert!(ib.surface_target([5.0, 3.0, -2.0], 100.0).is_some());
    }

    #[test]
    fn eigen_solvers_on_known_matrices() {
        let (n, ev) = smallest_eigen([3.0, 1.0, 2.0, 0.0, 0.0, 0.0]).unwrap();
        assert_eq!(n.map(f64::abs), [0.0, 1.0, 0.0]);
        assert!((ev[0] - 1.0).abs() < 1e-12 && (ev[1] - 2.0).abs() < 1e-12);
        assert!((ev[2] - 3.0).abs() < 1e-12);
        // Eigenvalues 0.1 along (1, 1, 0)/√2, 1 along (1, −1, 0)/√2 and 5 along z.
        let m = [0.55, 0.55, 5.0, -0.45, 0.0, 0.0];
        let (n, ev) = smallest_eigen(m).unwrap();
        assert!(
            (n[0].abs() - 0.5f64.sqrt()).abs() < 1e-3 && (n[0] - n[1]).abs() < 1e-3,
            "{n:?}"
        );
        assert!(
            (ev[0] - 0.1).abs() < 1e-4 && (ev[1] - 1.0).abs() < 1e-4,
            "{ev:?}"
        );
        let (u, ev) = largest_eigen(m).unwrap();
        assert!((u[2].abs() - 1.0).abs() < 1e-9 && (ev[2] - 5.0).abs() < 1e-9);
        assert!(
            (ev[0] - 0.1).abs() < 1e-9 && (ev[1] - 1.0).abs() < 1e-9,
            "{ev:?}"
        );
        assert!(smallest_eigen([0.0; 6]).is_none() && largest_eigen([0.0; 6]).is_none());
    }
}
