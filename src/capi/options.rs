//! `dracostem_options`: the settings handle passed to constructors and pipeline steps
//! (typed setters plus a string key/value setter, so new parameters never change the ABI).
//! It also receives the last-error message of every call it is passed to, which is how a
//! failed constructor (no handle yet) explains itself.

use super::ffi::{self, CallResult, Failure, HandleType};
use super::status::dracostem_status;
use crate::analysis::AnalysisOptions;
use crate::draco::optimize::OptimizeOptions;
use crate::draco::pipeline::{DracoOptions, Method};
use crate::draco::triangulate::InterfaceTriangulation;
use crate::image::LoadOptions;
use crate::stem::StemOptions;
use std::ffi::c_char;

/// Settings for loading, analysis and the pipeline steps. Create with
/// `dracostem_options_new`, free with `dracostem_options_free`. An options handle may be
/// passed to many calls; it is read (never kept) by them, and stores the error message of
/// the last failed call it was passed to. Not to be used from two threads at once.
pub struct dracostem_options {
    _private: [u8; 0],
}

/// The option values behind a `dracostem_options` handle.
#[derive(Debug, Clone, Default)]
pub(crate) struct OptionValues {
    /// Background label, memory limit, voxel size override.
    pub load: LoadOptions,
    /// Seed of the randomized steps.
    pub seed: u64,
    /// Stack margin and component counting of the image analysis.
    pub analysis: AnalysisOptions,
    /// Voronoi-Star, DRACO-Star or layers.
    pub method: Method,
    /// Whether `dracostem_tissue_mesh` enhances the reconstruction with STEM
    /// (methods `draco-stem`, `voronoi-stem`, `layers-stem`).
    pub stem_after: bool,
    /// STEM parameters (`stem_*` keys; `dracostem_mesh_enhance` and the `-stem` methods).
    pub stem: StemOptions,
    /// Number of DRACO annealing cycles (`None`: the default, 3).
    pub optimize_cycles: Option<usize>,
    /// Interface triangulation: star or constrained Delaunay.
    pub triangulation: InterfaceTriangulation,
    /// The other pipeline parameters (Delaunay z scale, carving, dualization), starting
    /// from the reference defaults; method, seed, cycles and triangulation come from the
    /// fields above.
    pub pipeline: DracoOptions,
}

impl HandleType for dracostem_options {
    type Inner = OptionValues;
    const TAG: u64 = 0x4452_4143_4f50_5431; // "DRACOPT1"
    const NAME: &'static str = "dracostem_options";
}

/// The keys accepted by `dracostem_options_set`, with their value syntax.
pub(crate) const OPTION_KEYS: &[(&str, &str)] = &[
    (
        "background",
        "label of the exterior, an unsigned integer (default 1)",
    ),
    (
        "memory_limit",
        "largest label volume in bytes, an unsigned integer (default 8 GiB)",
    ),
    (
        "voxel_size",
        "\"vx,vy,vz\" in µm, overriding the file's voxel size, or \"file\"",
    ),
    ("seed", "seed of the randomized steps, an unsigned integer"),
    (
        "margin_voxels",
        "distance in voxels under which a cell is \"at the margin\" (default 5)",
    ),
    (
        "components",
        "count the connected components of every label: true or false (default true)",
    ),
    (
        "method",
        "meshing method: voronoi, draco or layers, or one of them followed by STEM: draco-stem, voronoi-stem, layers-stem (default draco)",
    ),
    (
        "optimize_cycles",
        "number of DRACO annealing cycles, an unsigned integer (default 3)",
    ),
    (
        "triangulation",
        "interface triangulation: star or cdt (constrained Delaunay; default star)",
    ),
    (
        "delaunay_z_scale",
        "factor applied to z before the Delaunay step, a positive number (default 1; reference 0.7)",
    ),
    (
        "carve_erosion_radius",
        "erosion of the tissue mask for the carving's exterior criterion, µm (default 0.6)",
    ),
    (
        "carve_maximal_distance",
        "longest kept edge in µm, or \"auto\": the 99th percentile of image corner pair distances (default auto)",
    ),
    (
        "carve_maximal_eccentricity",
        "largest kept tetrahedron eccentricity in (0, 1] (default 0.95)",
    ),
    (
        "corner_constraint",
        "snap dual vertices to the image corners of the same 4 cells: true or false (default true)",
    ),
    (
        "surface_push",
        "push the exterior dual vertices onto the tissue surface: true or false (default true)",
    ),
    (
        "untangle",
        "move the dual vertices of crossing walls towards safe positions: true or false (default true)",
    ),
];

/// A finite number in `range`, for option `key`.
fn parse_real(key: &str, value: &str, range: std::ops::RangeInclusive<f64>) -> CallResult<f64> {
    match value.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && range.contains(&v) => Ok(v),
        _ => Err(Failure::invalid(format!(
            "option `{key}`: `{value}` is not a number in [{}, {}]",
            range.start(),
            range.end()
        ))),
    }
}

/// A positive finite number, for option `key`.
fn parse_positive(key: &str, value: &str) -> CallResult<f64> {
    parse_real(key, value, f64::MIN_POSITIVE..=f64::MAX)
}

fn parse_number<T: std::str::FromStr>(key: &str, value: &str) -> CallResult<T> {
    value.trim().parse().map_err(|_| {
        Failure::invalid(format!(
            "option `{key}`: `{value}` is not a valid unsigned integer"
        ))
    })
}

fn parse_bool(key: &str, value: &str) -> CallResult<bool> {
    match value.trim() {
        "true" | "1" | "yes" => Ok(true),
        "false" | "0" | "no" => Ok(false),
        _ => Err(Failure::invalid(format!(
            "option `{key}`: `{value}` is not true or false"
        ))),
    }
}

/// A method name, optionally with the `-stem` suffix: the method and whether STEM follows.
fn parse_method(value: &str) -> CallResult<(Method, bool)> {
    let given = value.trim();
    let (base, stem) = match given.strip_suffix("-stem") {
        Some(base) => (base, true),
        None => (given, false),
    };
    match base {
        "voronoi" => Ok((Method::Voronoi, stem)),
        "draco" => Ok((Method::Draco, stem)),
        "layers" => Ok((Method::Layers, stem)),
        _ => Err(Failure::invalid(format!(
            "option `method`: `{value}` is not voronoi, draco, layers, draco-stem, voronoi-stem or layers-stem"
        ))),
    }
}

fn parse_triangulation(value: &str) -> CallResult<InterfaceTriangulation> {
    match value.trim() {
        "star" => Ok(InterfaceTriangulation::Star),
        "cdt" => Ok(InterfaceTriangulation::Delaunay),
        _ => Err(Failure::invalid(format!(
            "option `triangulation`: `{value}` is not star or cdt"
        ))),
    }
}

fn parse_voxel_size(value: &str) -> CallResult<Option<[f64; 3]>> {
    if value.trim() == "file" {
        return Ok(None);
    }
    let parts: Vec<&str> = value.split(',').map(str::trim).collect();
    let numbers: Vec<f64> = parts.iter().filter_map(|p| p.parse().ok()).collect();
    if parts.len() != 3 || numbers.len() != 3 {
        return Err(Failure::invalid(format!(
            "option `voxel_size`: expected \"vx,vy,vz\", got `{value}`"
        )));
    }
    let size = [numbers[0], numbers[1], numbers[2]];
    check_voxel_size(size)?;
    Ok(Some(size))
}

pub(crate) fn check_voxel_size(size: [f64; 3]) -> CallResult<()> {
    if size.iter().all(|v| v.is_finite() && *v > 0.0) {
        Ok(())
    } else {
        Err(Failure::invalid(format!(
            "voxel size must be finite and positive, got {size:?}"
        )))
    }
}

impl OptionValues {
    /// Sets option `key` from its text `value`.
    pub(crate) fn set(&mut self, key: &str, value: &str) -> CallResult<()> {
        match key {
            "background" => self.load.background = parse_number(key, value)?,
            "memory_limit" => self.load.memory_limit = parse_number(key, value)?,
            "voxel_size" => self.load.voxel_size_override = parse_voxel_size(value)?,
            "seed" => self.seed = parse_number(key, value)?,
            "margin_voxels" => self.analysis.margin_voxels = parse_number(key, value)?,
            "components" => self.analysis.components = parse_bool(key, value)?,
            "method" => (self.method, self.stem_after) = parse_method(value)?,
            "optimize_cycles" => self.optimize_cycles = Some(parse_number(key, value)?),
            "triangulation" => self.triangulation = parse_triangulation(value)?,
            "delaunay_z_scale" => self.pipeline.delaunay_z_scale = parse_positive(key, value)?,
            "carve_erosion_radius" => {
                self.pipeline.carve.erosion_radius = parse_real(key, value, 0.0..=f64::MAX)?
            }
            "carve_maximal_distance" => {
                self.pipeline.carve.maximal_distance = match value.trim() {
                    "auto" => None,
                    _ => Some(parse_positive(key, value)?),
                }
            }
            "carve_maximal_eccentricity" => {
                self.pipeline.carve.maximal_eccentricity =
                    parse_real(key, value, f64::MIN_POSITIVE..=1.0)?
            }
            "corner_constraint" => {
                self.pipeline.dual.cell_corner_constraint = parse_bool(key, value)?
            }
            "surface_push" => self.pipeline.dual.surface_push = parse_bool(key, value)?,
            "untangle" => self.pipeline.dual.untangle = parse_bool(key, value)?,
            _ if super::stem::set_stem_option(&mut self.stem, key, value)? => {}
            _ => {
                let known: Vec<&str> = OPTION_KEYS
                    .iter()
                    .chain(super::stem::STEM_OPTION_KEYS)
                    .map(|(k, _)| *k)
                    .collect();
                return Err(Failure::invalid(format!(
                    "unknown option `{key}` (known: {})",
                    known.join(", ")
                )));
            }
        }
        Ok(())
    }

    /// The pipeline options these values select: method, seed, annealing cycles and
    /// triangulation from their keys, the rest from [`OptionValues::pipeline`].
    pub(crate) fn draco_options(&self) -> DracoOptions {
        let defaults = OptimizeOptions::default();
        DracoOptions {
            method: self.method,
            seed: self.seed,
            optimize: OptimizeOptions {
                cycles: self.optimize_cycles.unwrap_or(defaults.cycles),
                ..defaults
            },
            triangulation: self.triangulation,
            ..self.pipeline.clone()
        }
    }
}

/// The options of an optional handle, or the defaults.
pub(crate) fn values_or_default(values: Option<&OptionValues>) -> OptionValues {
    values.cloned().unwrap_or_default()
}

/// Creates an options handle with the defaults (background 1, memory limit 8 GiB, voxel
/// size from the file, seed 0) in `*out`. Free it with `dracostem_options_free`.
///
/// # Safety
/// `out` must be NULL or point to writable storage for one pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_new(
    out: *mut *mut dracostem_options,
) -> dracostem_status {
    ffi::call("dracostem_options_new", |_| {
        let out = ffi::Out::new(out, "out")?;
        out.write(ffi::new_handle::<dracostem_options>(OptionValues::default()));
        Ok(())
    })
}

/// Frees an options handle. NULL is a no-op (returns OK); a freed or foreign pointer is
/// detected and gives `DRACOSTEM_STATUS_INVALID_HANDLE`.
///
/// # Safety
/// `options` must be NULL or a pointer obtained from `dracostem_options_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_free(
    options: *mut dracostem_options,
) -> dracostem_status {
    ffi::free_handle(options)
}

/// Sets option `key` to the text `value` (both NUL-terminated UTF-8). Keys:
/// `background` (unsigned integer), `memory_limit` (bytes), `voxel_size` ("vx,vy,vz" in µm
/// or "file"), `seed` (unsigned integer), `margin_voxels` (unsigned integer, default 5),
/// `components` (true/false), `method` (voronoi/draco/layers), `optimize_cycles` (unsigned
/// integer, default 3), `triangulation` (star/cdt), `delaunay_z_scale` (positive, default 1),
/// `carve_erosion_radius` (µm, default 0.6), `carve_maximal_distance` (µm or "auto"),
/// `carve_maximal_eccentricity` (in (0, 1], default 0.95), `corner_constraint`,
/// `surface_push` and `untangle` (true/false, default true), and the STEM keys
/// `stem_edge_length` (µm or "auto"), `stem_triangles_per_cell`, `stem_split`,
/// `stem_remesh_iterations`, `stem_project_surface`, `stem_project_ray_distance`,
/// `stem_iterations`, `stem_sigma`,
/// `stem_sigma_decay`, `stem_taubin_sigma`, `stem_weight_taubin`, `stem_weight_laplacian`,
/// `stem_weight_planarization`, `stem_weight_epidermis_planarization`,
/// `stem_weight_convexity`, `stem_weight_regularization`, `stem_weight_image`,
/// `stem_attach_max_distance`, `stem_attach_ray_distance`, `stem_guard_every`, `stem_attach_every`, `stem_flip_passes`,
/// `stem_flip_valence_weight`, `stem_polish_iterations`, `stem_smoothing_iterations`,
/// `stem_untangle_rounds`, `stem_untangle_reach`, `stem_untangle_free_corners`,
/// `stem_require_embedded`, `stem_repair` (see the README for their defaults and meaning).
/// An unknown key or a malformed value gives
/// `DRACOSTEM_STATUS_INVALID_ARGUMENT` and leaves the options unchanged.
///
/// # Safety
/// `options` must be a live options handle; `key` and `value` NUL-terminated strings.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_set(
    options: *mut dracostem_options,
    key: *const c_char,
    value: *const c_char,
) -> dracostem_status {
    ffi::call("dracostem_options_set", |sinks| {
        let values = sinks.subject_mut(ffi::handle_mut(options, "options")?);
        let key = ffi::c_str(key, "key")?;
        let value = ffi::c_str(value, "value")?;
        let mut updated = values.clone();
        updated.set(key, value)?;
        *values = updated;
        Ok(())
    })
}

/// Sets the background (exterior) label (default 1). With a non-zero background, voxels
/// labelled 0 are merged into it; with 0, label 0 alone is the background.
///
/// # Safety
/// `options` must be a live options handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_set_background(
    options: *mut dracostem_options,
    background: u32,
) -> dracostem_status {
    ffi::call("dracostem_options_set_background", |sinks| {
        sinks
            .subject_mut(ffi::handle_mut(options, "options")?)
            .load
            .background = background;
        Ok(())
    })
}

/// Sets the largest label volume, in bytes, that loading or importing may allocate
/// (default 8 GiB). Larger images fail with `DRACOSTEM_STATUS_TOO_LARGE` before allocating.
///
/// # Safety
/// `options` must be a live options handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_set_memory_limit(
    options: *mut dracostem_options,
    bytes: u64,
) -> dracostem_status {
    ffi::call("dracostem_options_set_memory_limit", |sinks| {
        sinks
            .subject_mut(ffi::handle_mut(options, "options")?)
            .load
            .memory_limit = bytes;
        Ok(())
    })
}

/// Overrides the voxel size (µm) read from files. All three must be finite and positive.
///
/// # Safety
/// `options` must be a live options handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_set_voxel_size(
    options: *mut dracostem_options,
    vx: f64,
    vy: f64,
    vz: f64,
) -> dracostem_status {
    ffi::call("dracostem_options_set_voxel_size", |sinks| {
        let values = sinks.subject_mut(ffi::handle_mut(options, "options")?);
        check_voxel_size([vx, vy, vz])?;
        values.load.voxel_size_override = Some([vx, vy, vz]);
        Ok(())
    })
}

/// Sets the seed of the randomized steps (same seed and input → same output).
///
/// # Safety
/// `options` must be a live options handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_set_seed(
    options: *mut dracostem_options,
    seed: u64,
) -> dracostem_status {
    ffi::call("dracostem_options_set_seed", |sinks| {
        sinks.subject_mut(ffi::handle_mut(options, "options")?).seed = seed;
        Ok(())
    })
}

/// The message of the last failed call this options handle was passed to ("" if none),
/// with context (file, label, dimension...). The string is owned by the handle and valid
/// until the next failing call with it or until it is freed. For an invalid handle,
/// returns a static message. Never NULL.
///
/// # Safety
/// `options` may be anything; only live handles are dereferenced.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_options_last_error(
    options: *const dracostem_options,
) -> *const c_char {
    ffi::last_error(options)
}
