//! Every key of `dracostem_options_set` reaches the call it is for: for each key (the list
//! is read from the library's own "unknown option" message, so a new key without a case
//! here fails), a value that changes what that call produces — the image
//! (`dracostem_image_from_buffer`), the tissue analysis (`dracostem_tissue_new`), the
//! pipeline mesh (`dracostem_tissue_mesh`) or the STEM result (`dracostem_mesh_enhance`) —
//! compared with the same call without it. Some keys act only in a context (the seed and
//! the cycles on DRACO, the untangling on a mesh with crossing walls, the Taubin sigma
//! with smoothing, the flip valence weight with flips): the context is set on both sides.

mod capi_common;

use capi_common::{
    c_image, c_mesh_of, image_with, options, triangle_cells, vertices_and_triangles,
};
use dracostem::capi::image::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::capi::stem::dracostem_mesh_enhance;
use dracostem::capi::tissue::*;
use dracostem::image::LabelVolume;
use dracostem::image::synth::{SynthParams, dome_tissue};
use std::collections::BTreeSet;
use std::ffi::CStr;
use std::ptr;

type Pairs<'a> = &'a [(&'a str, &'a str)];

/// Every option key, from the message of an unknown one ("... (known: a, b, ...)").
fn known_keys() -> BTreeSet<String> {
    let o = options(&[]);
    unsafe {
        let status = dracostem_options_set(o, c"no_such_key".as_ptr(), c"1".as_ptr());
        assert_eq!(status, dracostem_status::InvalidArgument);
        let message = CStr::from_ptr(dracostem_options_last_error(o))
            .to_string_lossy()
            .into_owned();
        dracostem_options_free(o);
        let list = message.split("(known: ").nth(1).expect("known keys listed");
        list.trim_end_matches(')')
            .split(", ")
            .map(str::to_string)
            .collect()
    }
}

/// The default small dome (about 75 cells) as 16-bit labels.
fn dome() -> LabelVolume {
    dome_tissue(&SynthParams::default()).unwrap().volume
}

/// `dracostem_image_from_buffer` of `volume` with `pairs`: the status and the summary.
fn image_summary(volume: &LabelVolume, pairs: Pairs) -> (dracostem_status, Vec<String>) {
    let o = options(pairs);
    let (status, img) = image_with(volume, o);
    let mut info = dracostem_image_summary::default();
    unsafe {
        if status == dracostem_status::Ok {
            assert_eq!(dracostem_image_info(img, &mut info), dracostem_status::Ok);
        }
        dracostem_image_free(img);
        dracostem_options_free(o);
    }
    let summary = format!(
        "{:?} {} {}",
        info.voxel_size, info.background, info.cell_count
    );
    (status, vec![summary])
}

fn tissue_with(image: *const dracostem_image, pairs: Pairs) -> *mut dracostem_tissue {
    let o = options(pairs);
    let mut tissue = ptr::null_mut();
    unsafe {
        let status = dracostem_tissue_new(image, o, None, ptr::null_mut(), &mut tissue);
        assert_eq!(status, dracostem_status::Ok);
        dracostem_options_free(o);
    }
    tissue
}

/// The layer, margin flag and component count of every cell of the tissue analysed with
/// `pairs`.
fn analysis(image: *const dracostem_image, pairs: Pairs) -> Vec<[u32; 3]> {
    let tissue = tissue_with(image, pairs);
    unsafe {
        let (mut labels, mut n) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_tissue_cells(tissue, &mut labels, &mut n),
            dracostem_status::Ok
        );
        let out = std::slice::from_raw_parts(labels, n)
            .iter()
            .map(|&label| {
                let mut cell = dracostem_cell_info::default();
                assert_eq!(
                    dracostem_tissue_cell(tissue, label, &mut cell),
                    dracostem_status::Ok
                );
                [cell.layer, cell.at_margin, cell.components]
            })
            .collect();
        dracostem_tissue_free(tissue);
        out
    }
}

fn pipeline_mesh(tissue: *const dracostem_tissue, pairs: Pairs) -> *mut dracostem_mesh {
    let o = options(pairs);
    let mut mesh = ptr::null_mut();
    unsafe {
        let status = dracostem_tissue_mesh(tissue, o, None, ptr::null_mut(), &mut mesh);
        assert_eq!(status, dracostem_status::Ok, "{pairs:?}");
        dracostem_options_free(o);
    }
    mesh
}

/// The arrays of a mesh that `dracostem_mesh_from_arrays` takes back.
struct MeshCopy {
    vertices: Vec<f64>,
    triangles: Vec<u32>,
    cells: Vec<u32>,
}

impl MeshCopy {
    /// The same tissue with every triangle on vertices of its own (coincident vertices
    /// not shared): what `stem_repair` welds back.
    fn unwelded(&self) -> MeshCopy {
        let vertices = self
            .triangles
            .iter()
            .flat_map(|&v| self.vertices[3 * v as usize..3 * v as usize + 3].to_vec())
            .collect();
        MeshCopy {
            vertices,
            triangles: (0..self.triangles.len() as u32).collect(),
            cells: self.cells.clone(),
        }
    }
}

/// The DRACO mesh of the dome without untangling (some crossing walls): the STEM input.
fn stem_input(tissue: *const dracostem_tissue) -> MeshCopy {
    let mesh = pipeline_mesh(tissue, &[("method", "draco"), ("untangle", "false")]);
    let (vertices, triangles) = vertices_and_triangles(mesh);
    let cells = triangle_cells(mesh);
    unsafe { dracostem_mesh_free(mesh) };
    MeshCopy {
        vertices,
        triangles,
        cells,
    }
}

/// `dracostem_mesh_enhance` of a mesh of `input` with `pairs`: its status and the mesh's
/// vertices and triangles after the call.
fn enhance_call(
    input: &MeshCopy,
    tissue: *const dracostem_tissue,
    pairs: Pairs,
) -> (dracostem_status, (Vec<f64>, Vec<u32>)) {
    let o = options(pairs);
    let mesh = c_mesh_of(&input.vertices, &input.triangles, &input.cells, 1);
    unsafe {
        let status = dracostem_mesh_enhance(mesh, tissue, o, None, ptr::null_mut());
        let out = vertices_and_triangles(mesh);
        dracostem_mesh_free(mesh);
        dracostem_options_free(o);
        (status, out)
    }
}

/// The enhanced mesh of `input` with `pairs` (the call must succeed).
fn enhanced(
    input: &MeshCopy,
    tissue: *const dracostem_tissue,
    pairs: Pairs,
) -> (Vec<f64>, Vec<u32>) {
    let (status, out) = enhance_call(input, tissue, pairs);
    assert_eq!(status, dracostem_status::Ok, "{pairs:?}");
    out
}

/// The status of `dracostem_mesh_enhance` on a mesh of `input` with `pairs`, and the
/// mesh's vertex count after the call.
fn enhance_status(
    input: &MeshCopy,
    tissue: *const dracostem_tissue,
    pairs: Pairs,
) -> (dracostem_status, usize) {
    let (status, (vertices, _)) = enhance_call(input, tissue, pairs);
    (status, vertices.len() / 3)
}

/// One case: a key, a value with an effect, and the context both sides are run in.
type Case = (&'static str, &'static str, Pairs<'static>);

/// (key, value, context): pipeline keys, on the mesh of `dracostem_tissue_mesh`.
const PIPELINE_CASES: &[Case] = &[
    ("method", "draco", &[]),
    ("triangulation", "cdt", &[]),
    ("delaunay_z_scale", "3", &[]),
    ("carve_erosion_radius", "4", &[]),
    ("carve_maximal_distance", "6", &[]),
    ("carve_maximal_eccentricity", "0.5", &[]),
    ("corner_constraint", "false", &[]),
    ("surface_push", "false", &[]),
    ("optimize_cycles", "0", &[("method", "draco")]),
    ("untangle", "false", &[("method", "draco")]),
];

/// (key, value, context): STEM keys, on the result of `dracostem_mesh_enhance`, all with
/// a short run (BASE_STEM) on both sides.
const STEM_CASES: &[Case] = &[
    ("stem_edge_length", "1.5", &[]),
    ("stem_triangles_per_cell", "60", &[]),
    ("stem_split", "false", &[]),
    ("stem_remesh_iterations", "0", &[]),
    ("stem_project_surface", "false", &[]),
    ("stem_iterations", "0", &[]),
    ("stem_sigma", "0.05", &[]),
    ("stem_sigma_decay", "0.3", &[]),
    (
        "stem_taubin_sigma",
        "0.9",
        &[("stem_smoothing_iterations", "2")],
    ),
    ("stem_weight_taubin", "3", &[]),
    ("stem_weight_laplacian", "3", &[]),
    ("stem_weight_planarization", "3", &[]),
    ("stem_weight_epidermis_planarization", "3", &[]),
    ("stem_weight_convexity", "3", &[]),
    ("stem_weight_regularization", "3", &[]),
    ("stem_weight_image", "0", &[]),
    ("stem_attach_max_distance", "0.05", &[]),
    // Nearest points only, for the outer walls too.
    ("stem_attach_ray_distance", "0", &[]),
    ("stem_project_ray_distance", "0", &[]),
    // Guarding every pass instead of once at the end of the short run's 3 passes.
    ("stem_guard_every", "1", &[]),
    // Querying the image targets every pass instead of every other one.
    ("stem_attach_every", "1", &[]),
    ("stem_flip_passes", "2", &[]),
    (
        "stem_flip_valence_weight",
        "0",
        &[("stem_flip_passes", "2")],
    ),
    ("stem_polish_iterations", "1", &[]),
    ("stem_smoothing_iterations", "2", &[]),
    ("stem_untangle_rounds", "0", &[]),
    // The reach pulls in the smoothing rounds, which run only where the relaxation leaves
    // pairs: with the corners freed, the relaxation removes them all on this input.
    (
        "stem_untangle_reach",
        "0.05",
        &[("stem_untangle_free_corners", "false")],
    ),
    ("stem_untangle_free_corners", "false", &[]),
];

/// The short STEM run of both sides of every STEM case.
const BASE_STEM: &[(&str, &str)] = &[
    ("stem_iterations", "3"),
    ("stem_remesh_iterations", "1"),
    ("stem_polish_iterations", "0"),
    // The short run leaves some of the input's crossings: return the mesh anyway.
    ("stem_require_embedded", "false"),
];

/// `context` plus `extra` (later pairs override earlier ones in the options).
fn with<'a>(base: Pairs<'a>, context: Pairs<'a>, extra: Pairs<'a>) -> Vec<(&'a str, &'a str)> {
    base.iter().chain(context).chain(extra).copied().collect()
}

#[test]
fn every_option_key_changes_the_result_of_its_call() {
    let volume = dome();
    let mut covered = BTreeSet::new();
    // Loading: the image summary, or a refusal.
    let plain = image_summary(&volume, &[]);
    assert_eq!(plain.0, dracostem_status::Ok);
    for (key, value) in [("background", "0"), ("voxel_size", "2,2,2")] {
        let changed = image_summary(&volume, &[(key, value)]);
        assert_eq!(changed.0, dracostem_status::Ok, "{key}");
        assert!(changed.1 != plain.1, "{key} = {value} changes nothing");
        covered.insert(key);
    }
    let refused = image_summary(&volume, &[("memory_limit", "1000")]);
    assert_eq!(refused.0, dracostem_status::TooLarge, "memory_limit");
    covered.insert("memory_limit");

    // Analysis: the cells' layers, margin flags and component counts.
    let image = c_image(&volume);
    let reference = analysis(image, &[]);
    for (key, value) in [("margin_voxels", "0"), ("components", "false")] {
        assert_ne!(
            analysis(image, &[(key, value)]),
            reference,
            "{key} = {value}"
        );
        covered.insert(key);
    }

    // The pipeline mesh.
    let tissue = tissue_with(image, &[]);
    let mesh_arrays = |pairs: Pairs| {
        let mesh = pipeline_mesh(tissue, pairs);
        let out = vertices_and_triangles(mesh);
        unsafe { dracostem_mesh_free(mesh) };
        out
    };
    for (key, value, context) in PIPELINE_CASES {
        let base = mesh_arrays(&with(&[("method", "voronoi")], context, &[]));
        let changed = mesh_arrays(&with(&[("method", "voronoi")], context, &[(key, value)]));
        assert!(changed != base, "{key} = {value} changes nothing");
        covered.insert(key);
    }
    // `seed` reaches the annealing's Metropolis test, but with the pair term (weight 40)
    // every ΔE is large against the temperatures (2.5 → 0.25), so the test is decided by
    // the sign of ΔE and no seed changes the dome's mesh (seeds 1, 2, 3, 42, 1000 and
    // 99991 were tried). Asserted as measured, so a change that makes the seed matter
    // again shows here and the case moves to PIPELINE_CASES.
    let draco = [("method", "draco")];
    let seeded = mesh_arrays(&with(&draco, &[], &[("seed", "7")]));
    assert!(
        seeded == mesh_arrays(&draco),
        "seed = 7 now changes the DRACO mesh"
    );
    covered.insert("seed");

    // STEM.
    let input = stem_input(tissue);
    for (key, value, context) in STEM_CASES {
        let base = enhanced(&input, tissue, &with(BASE_STEM, context, &[]));
        let changed = enhanced(&input, tissue, &with(BASE_STEM, context, &[(key, value)]));
        assert!(changed != base, "{key} = {value} changes nothing");
        covered.insert(key);
    }
    // Without the freed corners the short run is not embedded: required, the call fails
    // and leaves the mesh as given. With them (the default) it untangles its input.
    let pinned = [("stem_untangle_free_corners", "false")];
    let strict = with(BASE_STEM, &pinned, &[("stem_require_embedded", "true")]);
    assert_eq!(
        enhance_status(&input, tissue, &strict),
        (dracostem_status::Algorithm, input.vertices.len() / 3)
    );
    let freed = with(BASE_STEM, &[], &[("stem_require_embedded", "true")]);
    assert_eq!(
        enhance_status(&input, tissue, &freed).0,
        dracostem_status::Ok
    );
    covered.insert("stem_require_embedded");
    // Unwelded, the input is not a tissue (its cells are open); repaired, it is.
    let unwelded = input.unwelded();
    assert_eq!(
        enhance_status(&unwelded, tissue, BASE_STEM).0,
        dracostem_status::InvalidArgument
    );
    let repair = with(BASE_STEM, &[], &[("stem_repair", "true")]);
    assert_eq!(
        enhance_status(&unwelded, tissue, &repair).0,
        dracostem_status::Ok
    );
    covered.insert("stem_repair");
    unsafe {
        dracostem_tissue_free(tissue);
        dracostem_image_free(image);
    }
    let covered: BTreeSet<String> = covered.into_iter().map(str::to_string).collect();
    assert_eq!(
        covered,
        known_keys(),
        "keys without a case here, or cases of no key"
    );
}
