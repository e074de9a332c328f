//! C API pipeline steps (`dracostem_complex`): the steps give the same mesh as
//! `dracostem_tissue_mesh` (Voronoi and DRACO), cancellation and failures leave the complex
//! unchanged, NULL / wrong / foreign handles, and the layer complex on tissues with L1/L2.

mod capi_common;

use capi_common::{c_image as image_of, options, vertices_and_triangles};
use dracostem::capi::complex::*;
use dracostem::capi::image::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::capi::tissue::*;
use dracostem::image::LabelVolume;
use dracostem::image::synth::{SphereParams, SynthParams, dome_tissue, sphere_tissue};
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr;

/// The analysed tissue of `volume`.
fn tissue_of(volume: &LabelVolume) -> *mut dracostem_tissue {
    let img = image_of(volume);
    let mut tissue = ptr::null_mut();
    unsafe {
        let status = dracostem_tissue_new(img, ptr::null(), None, ptr::null_mut(), &mut tissue);
        assert_eq!(status, dracostem_status::Ok);
        assert_eq!(dracostem_image_free(img), dracostem_status::Ok);
    }
    tissue
}

/// The default small synthetic dome (about 75 cells).
fn small_dome() -> LabelVolume {
    dome_tissue(&SynthParams::default()).unwrap().volume
}

/// The reference's layered sphere with two shells: L1 the outer, L2 the inner shell.
fn layered_sphere() -> LabelVolume {
    sphere_tissue(&SphereParams {
        n_layers: 2,
        ..SphereParams::default()
    })
    .unwrap()
    .volume
}

/// The arrays of a mesh: vertices, triangles, triangle cells.
type MeshArrays = (Vec<f64>, Vec<u32>, Vec<u32>);

fn mesh_arrays(mesh: *const dracostem_mesh) -> MeshArrays {
    let (xyz, ijk) = vertices_and_triangles(mesh);
    let nt = ijk.len() / 3;
    let (mut cells, mut nc) = (ptr::null(), 0usize);
    assert_eq!(
        unsafe { dracostem_mesh_triangle_cells(mesh, &mut cells, &mut nc) },
        dracostem_status::Ok
    );
    assert_eq!(nc, nt);
    let cells = unsafe { std::slice::from_raw_parts(cells, 2 * nt) }.to_vec();
    (xyz, ijk, cells)
}

fn tetrahedra(complex: *const dracostem_complex) -> Vec<u32> {
    let (mut labels, mut n) = (ptr::null(), 0usize);
    unsafe {
        assert_eq!(
            dracostem_complex_tetrahedra(complex, &mut labels, &mut n),
            dracostem_status::Ok
        );
        std::slice::from_raw_parts(labels, 4 * n).to_vec()
    }
}

fn info(complex: *const dracostem_complex) -> dracostem_complex_summary {
    let mut summary = dracostem_complex_summary::default();
    assert_eq!(
        unsafe { dracostem_complex_info(complex, &mut summary) },
        dracostem_status::Ok
    );
    summary
}

fn complex_error(complex: *const dracostem_complex) -> String {
    unsafe { CStr::from_ptr(dracostem_complex_last_error(complex)) }
        .to_string_lossy()
        .into_owned()
}

/// The mesh of `dracostem_tissue_mesh` with `opts`.
fn tissue_mesh(tissue: *const dracostem_tissue, opts: *const dracostem_options) -> MeshArrays {
    let mut mesh = ptr::null_mut();
    unsafe {
        let status = dracostem_tissue_mesh(tissue, opts, None, ptr::null_mut(), &mut mesh);
        assert_eq!(status, dracostem_status::Ok);
        let arrays = mesh_arrays(mesh);
        assert_eq!(dracostem_mesh_free(mesh), dracostem_status::Ok);
        arrays
    }
}

/// The mesh of `dracostem_complex_dualize`, checked.
fn dual_mesh(
    complex: *const dracostem_complex,
    tissue: *const dracostem_tissue,
    opts: *const dracostem_options,
) -> MeshArrays {
    let mut mesh = ptr::null_mut();
    unsafe {
        let status = dracostem_complex_dualize(complex, tissue, opts, &mut mesh);
        assert_eq!(status, dracostem_status::Ok, "{}", complex_error(complex));
        assert_eq!(dracostem_mesh_check(mesh), dracostem_status::Ok);
        let arrays = mesh_arrays(mesh);
        assert_eq!(dracostem_mesh_free(mesh), dracostem_status::Ok);
        arrays
    }
}

unsafe extern "C" fn count_calls(
    _step: *const c_char,
    fraction: f64,
    userdata: *mut c_void,
) -> i32 {
    assert!((0.0..=1.0).contains(&fraction));
    unsafe { *userdata.cast::<u32>() += 1 };
    1
}

/// Cancels at the call numbered `*userdata` (counting down).
unsafe extern "C" fn cancel_after(
    _step: *const c_char,
    _fraction: f64,
    userdata: *mut c_void,
) -> i32 {
    let left = unsafe { &mut *userdata.cast::<u32>() };
    if *left == 0 {
        return 0;
    }
    *left -= 1;
    1
}

#[test]
fn steps_give_the_tissue_mesh_for_voronoi_and_draco() {
    let tissue = tissue_of(&small_dome());
    for method in ["voronoi", "draco"] {
        let opts = options(&[("method", method), ("seed", "3")]);
        let expected = tissue_mesh(tissue, opts);
        let mut complex = ptr::null_mut();
        unsafe {
            assert_eq!(
                dracostem_tissue_delaunay(tissue, opts, &mut complex),
                dracostem_status::Ok
            );
            let built = info(complex);
            assert_eq!(built.kind, dracostem_complex_kind::Delaunay as u32);
            assert!(built.cell_count >= 50 && built.tetrahedron_count > built.cell_count);
            assert!(
                built.carved_tetrahedra > 0,
                "a dome has hull tetrahedra to carve"
            );
            assert_eq!(
                tetrahedra(complex).len() as u64,
                4 * built.tetrahedron_count
            );
            if method == "draco" {
                let mut calls = 0u32;
                let status = dracostem_complex_optimize(
                    complex,
                    tissue,
                    opts,
                    Some(count_calls),
                    (&mut calls as *mut u32).cast(),
                );
                assert_eq!(status, dracostem_status::Ok, "{}", complex_error(complex));
                assert!(calls > 0, "the optimization reports progress");
                let optimized = info(complex);
                assert_eq!(optimized.optimize_runs, 1);
                assert!(optimized.optimize_steps > 0);
                assert!(optimized.corner_count > 0);
                assert!(
                    optimized.matched_corners_after > optimized.matched_corners_before,
                    "{optimized:?}"
                );
                assert_eq!(
                    optimized.carved_tetrahedra, built.carved_tetrahedra,
                    "the build figures are kept"
                );
            }
            let stepped = dual_mesh(complex, tissue, opts);
            assert_eq!(stepped.0.len(), expected.0.len(), "{method}: vertex count");
            assert_eq!(
                stepped.1.len(),
                expected.1.len(),
                "{method}: triangle count"
            );
            assert_eq!(stepped, expected, "{method}: same vertices and triangles");
            assert_eq!(dracostem_complex_free(complex), dracostem_status::Ok);
            assert_eq!(dracostem_options_free(opts), dracostem_status::Ok);
        }
    }
    assert_eq!(
        unsafe { dracostem_tissue_free(tissue) },
        dracostem_status::Ok
    );
}

#[test]
fn cdt_triangulation_option_adds_no_vertex() {
    let tissue = tissue_of(&small_dome());
    let (star, cdt) = (
        options(&[("triangulation", "star")]),
        options(&[("triangulation", "cdt")]),
    );
    let mut complex = ptr::null_mut();
    unsafe {
        assert_eq!(
            dracostem_tissue_delaunay(tissue, star, &mut complex),
            dracostem_status::Ok
        );
        let with_star = dual_mesh(complex, tissue, star);
        let with_cdt = dual_mesh(complex, tissue, cdt);
        assert!(
            with_cdt.0.len() < with_star.0.len(),
            "the star adds a centre per interface"
        );
        assert_eq!(
            with_cdt.0[..],
            with_star.0[..with_cdt.0.len()],
            "same dual vertices"
        );
        let bad = CString::new("quad").unwrap();
        assert_eq!(
            dracostem_options_set(cdt, c"triangulation".as_ptr(), bad.as_ptr()),
            dracostem_status::InvalidArgument
        );
        dracostem_complex_free(complex);
        dracostem_options_free(star);
        dracostem_options_free(cdt);
        dracostem_tissue_free(tissue);
    }
}

#[test]
fn cancel_and_failures_leave_the_complex_unchanged() {
    let tissue = tissue_of(&small_dome());
    let mut complex = ptr::null_mut();
    unsafe {
        assert_eq!(
            dracostem_tissue_delaunay(tissue, ptr::null(), &mut complex),
            dracostem_status::Ok
        );
        let before = tetrahedra(complex);
        let summary = info(complex);
        // Count the reports of an optimization (of a copy of the complex).
        let mut copy = ptr::null_mut();
        assert_eq!(
            dracostem_tissue_delaunay(tissue, ptr::null(), &mut copy),
            dracostem_status::Ok
        );
        let mut calls = 0u32;
        let status = dracostem_complex_optimize(
            copy,
            tissue,
            ptr::null(),
            Some(count_calls),
            (&mut calls as *mut u32).cast(),
        );
        assert_eq!(status, dracostem_status::Ok);
        assert!(calls >= 3, "{calls} progress reports");
        dracostem_complex_free(copy);
        // Cancel at the first, a middle and the last report.
        for after in [0, calls / 2, calls - 1] {
            let mut left = after;
            let status = dracostem_complex_optimize(
                complex,
                tissue,
                ptr::null(),
                Some(cancel_after),
                (&mut left as *mut u32).cast(),
            );
            assert_eq!(status, dracostem_status::Cancelled, "cancel after {after}");
            assert_eq!(left, 0, "the callback was called {after} times first");
            assert_eq!(tetrahedra(complex), before);
            let unchanged = info(complex);
            assert_eq!(unchanged.optimize_runs, 0);
            assert_eq!(unchanged.tetrahedron_count, summary.tetrahedron_count);
            assert!(complex_error(complex).contains("dracostem_complex_optimize"));
        }
        // Zero annealing cycles: only the boundary cleaning runs.
        let opts = options(&[("optimize_cycles", "0")]);
        let status = dracostem_complex_optimize(complex, tissue, opts, None, ptr::null_mut());
        assert_eq!(status, dracostem_status::Ok, "zero cycles only cleans");
        assert_eq!(info(complex).optimize_runs, 1);
        assert_eq!(
            info(complex).edge_removals + info(complex).triangle_flips,
            0
        );
        let bad = CString::new("many").unwrap();
        assert_eq!(
            dracostem_options_set(opts, c"optimize_cycles".as_ptr(), bad.as_ptr()),
            dracostem_status::InvalidArgument
        );
        // A successful optimization changes the complex.
        let opts_one = options(&[("optimize_cycles", "1")]);
        let status = dracostem_complex_optimize(complex, tissue, opts_one, None, ptr::null_mut());
        assert_eq!(status, dracostem_status::Ok);
        assert_ne!(tetrahedra(complex), before);
        assert_eq!(info(complex).optimize_runs, 2);
        dracostem_options_free(opts);
        dracostem_options_free(opts_one);
        assert_eq!(dracostem_complex_free(complex), dracostem_status::Ok);
        assert_eq!(dracostem_tissue_free(tissue), dracostem_status::Ok);
    }
}

#[test]
fn null_wrong_and_foreign_handles() {
    let volume = small_dome();
    let tissue = tissue_of(&volume);
    let other = tissue_of(&volume);
    let opts = options(&[]);
    let mut complex = ptr::null_mut();
    unsafe {
        assert_eq!(
            dracostem_tissue_delaunay(ptr::null(), opts, &mut complex),
            dracostem_status::NullArgument
        );
        assert!(complex.is_null(), "out-param untouched on failure");
        assert_eq!(
            dracostem_tissue_delaunay(opts.cast(), ptr::null(), &mut complex),
            dracostem_status::InvalidHandle
        );
        assert_eq!(
            dracostem_tissue_delaunay(tissue, ptr::null(), ptr::null_mut()),
            dracostem_status::NullArgument
        );
        assert_eq!(
            dracostem_tissue_delaunay(tissue, ptr::null(), &mut complex),
            dracostem_status::Ok
        );
        let before = tetrahedra(complex);
        // Wrong handle types.
        assert_eq!(
            dracostem_complex_optimize(opts.cast(), tissue, ptr::null(), None, ptr::null_mut()),
            dracostem_status::InvalidHandle
        );
        assert_eq!(
            dracostem_complex_optimize(complex, complex.cast(), ptr::null(), None, ptr::null_mut()),
            dracostem_status::InvalidHandle
        );
        assert_eq!(
            dracostem_complex_info(tissue.cast(), &mut dracostem_complex_summary::default()),
            dracostem_status::InvalidHandle
        );
        assert_eq!(
            dracostem_complex_info(complex, ptr::null_mut()),
            dracostem_status::NullArgument
        );
        let (mut labels, mut n) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_complex_tetrahedra(ptr::null(), &mut labels, &mut n),
            dracostem_status::NullArgument
        );
        let mut mesh = ptr::null_mut();
        assert_eq!(
            dracostem_complex_dualize(complex, opts.cast(), ptr::null(), &mut mesh),
            dracostem_status::InvalidHandle
        );
        // Another tissue (same image, another analysis) is refused.
        assert_eq!(
            dracostem_complex_optimize(complex, other, ptr::null(), None, ptr::null_mut()),
            dracostem_status::InvalidArgument
        );
        assert!(
            complex_error(complex).contains("not the tissue"),
            "{}",
            complex_error(complex)
        );
        assert_eq!(
            dracostem_complex_dualize(complex, other, ptr::null(), &mut mesh),
            dracostem_status::InvalidArgument
        );
        assert!(mesh.is_null());
        assert_eq!(tetrahedra(complex), before);
        // The cell views.
        let (mut cells, mut positions, mut count) = (ptr::null(), ptr::null(), 0usize);
        assert_eq!(
            dracostem_complex_cells(complex, &mut cells, &mut positions, &mut count),
            dracostem_status::Ok
        );
        assert_eq!(count as u64, info(complex).cell_count);
        let cells = std::slice::from_raw_parts(cells, count);
        assert!(cells.windows(2).all(|w| w[0] < w[1]));
        assert!(before.iter().all(|l| cells.binary_search(l).is_ok()));
        let positions = std::slice::from_raw_parts(positions, 3 * count);
        assert!(positions.iter().all(|x| x.is_finite()));
        // Free: NULL no-op, double free and wrong type detected; freed tissue detected.
        assert_eq!(
            dracostem_complex_free(ptr::null_mut()),
            dracostem_status::Ok
        );
        assert_eq!(
            dracostem_complex_free(opts.cast()),
            dracostem_status::InvalidHandle
        );
        assert_eq!(dracostem_tissue_free(other), dracostem_status::Ok);
        assert_eq!(
            dracostem_complex_dualize(complex, other, ptr::null(), &mut mesh),
            dracostem_status::InvalidHandle
        );
        assert_eq!(dracostem_complex_free(complex), dracostem_status::Ok);
        assert_eq!(
            dracostem_complex_free(complex),
            dracostem_status::InvalidHandle
        );
        let freed = CStr::from_ptr(dracostem_complex_last_error(complex));
        assert!(freed.to_string_lossy().contains("invalid handle"));
        assert_eq!(dracostem_tissue_free(tissue), dracostem_status::Ok);
        assert_eq!(dracostem_options_free(opts), dracostem_status::Ok);
    }
}

#[test]
fn layer_complex_of_a_layered_sphere() {
    let tissue = tissue_of(&layered_sphere());
    let mut summary = dracostem_tissue_summary::default();
    let mut complex = ptr::null_mut();
    unsafe {
        assert_eq!(
            dracostem_tissue_info(tissue, &mut summary),
            dracostem_status::Ok
        );
        assert!(summary.l1_count > 0 && summary.l2_count > 0, "{summary:?}");
        assert_eq!(
            dracostem_tissue_layer_complex(tissue, ptr::null(), &mut complex),
            dracostem_status::Ok
        );
        let built = info(complex);
        assert_eq!(built.kind, dracostem_complex_kind::Layers as u32);
        assert_eq!(
            built.cell_count,
            summary.l1_count + summary.l2_count,
            "every L1 and L2 cell is in the complex"
        );
        let layer = |label: u32| {
            let mut cell = dracostem_cell_info::default();
            assert_eq!(
                dracostem_tissue_cell(tissue, label, &mut cell),
                dracostem_status::Ok
            );
            cell.layer
        };
        let tets = tetrahedra(complex);
        assert!(!tets.is_empty());
        for t in tets.chunks(4) {
            let layers: Vec<u32> = t.iter().map(|&l| layer(l)).collect();
            assert!(layers.iter().all(|&l| l == 1 || l == 2), "{t:?}");
            assert!(
                layers.contains(&1) && layers.contains(&2),
                "{t:?} spans both layers"
            );
        }
        // A layer complex is not optimized.
        assert_eq!(
            dracostem_complex_optimize(complex, tissue, ptr::null(), None, ptr::null_mut()),
            dracostem_status::InvalidArgument
        );
        // Its dual is a valid mesh, the one of dracostem_tissue_mesh with method layers.
        let opts = options(&[("method", "layers")]);
        let stepped = dual_mesh(complex, tissue, opts);
        assert_eq!(stepped, tissue_mesh(tissue, opts));
        let mut cell_labels: Vec<u32> = stepped.2.clone();
        cell_labels.sort_unstable();
        cell_labels.dedup();
        assert_eq!(
            cell_labels.len() as u64,
            built.cell_count + 1,
            "the layer cells and the exterior"
        );
        dracostem_options_free(opts);
        dracostem_complex_free(complex);
        dracostem_tissue_free(tissue);
    }
}

#[test]
fn layer_complex_without_layers_is_no_cells() {
    // With the default 5-voxel stack margin every cell of a 10-voxel sphere tissue is at
    // the margin, so L1 and L2 are empty.
    let volume = sphere_tissue(&SphereParams {
        size: 10,
        ..SphereParams::default()
    })
    .unwrap()
    .volume;
    let tissue = tissue_of(&volume);
    let opts = options(&[]);
    let mut complex = ptr::null_mut();
    unsafe {
        assert_eq!(
            dracostem_tissue_layer_complex(tissue, opts, &mut complex),
            dracostem_status::NoCells
        );
        assert!(complex.is_null());
        let message = CStr::from_ptr(dracostem_options_last_error(opts)).to_string_lossy();
        assert!(message.contains("layer"), "{message}");
        dracostem_options_free(opts);
        dracostem_tissue_free(tissue);
    }
}

#[test]
fn layer_triangles_are_copied_with_a_size_query() {
    let volume = layered_sphere();
    let tissue = tissue_of(&volume);
    unsafe {
        let mut count = 0usize;
        assert_eq!(
            dracostem_tissue_layer_triangles(
                tissue,
                1,
                ptr::null(),
                ptr::null_mut(),
                0,
                &mut count
            ),
            dracostem_status::Ok
        );
        assert!(count >= 4, "{count} L1 triangles");
        let mut small = vec![0u32; 3 * (count - 1)];
        let mut reported = 0usize;
        assert_eq!(
            dracostem_tissue_layer_triangles(
                tissue,
                1,
                ptr::null(),
                small.as_mut_ptr(),
                count - 1,
                &mut reported
            ),
            dracostem_status::BufferTooSmall
        );
        assert_eq!(reported, count);
        assert!(small.iter().all(|&l| l == 0), "buffer untouched");
        let mut labels = vec![0u32; 3 * count];
        assert_eq!(
            dracostem_tissue_layer_triangles(
                tissue,
                1,
                ptr::null(),
                labels.as_mut_ptr(),
                count,
                &mut reported
            ),
            dracostem_status::Ok
        );
        // Every triangle is three distinct L1 cells, sorted; triangles are distinct.
        let mut seen = std::collections::BTreeSet::new();
        for tri in labels.chunks(3) {
            assert!(tri[0] < tri[1] && tri[1] < tri[2], "{tri:?}");
            for &label in tri {
                let mut cell = dracostem_cell_info::default();
                assert_eq!(
                    dracostem_tissue_cell(tissue, label, &mut cell),
                    dracostem_status::Ok
                );
                assert_eq!(cell.layer, 1, "cell {label}");
            }
            assert!(seen.insert(tri.to_vec()));
        }
        assert_eq!(
            dracostem_tissue_layer_triangles(
                tissue,
                3,
                ptr::null(),
                ptr::null_mut(),
                0,
                &mut count
            ),
            dracostem_status::InvalidArgument
        );
        // A layer beyond 255 is named as given, not as a truncated byte.
        assert_eq!(
            dracostem_tissue_layer_triangles(
                tissue,
                257,
                ptr::null(),
                ptr::null_mut(),
                0,
                &mut count
            ),
            dracostem_status::InvalidArgument
        );
        let message = CStr::from_ptr(dracostem_tissue_last_error(tissue)).to_string_lossy();
        assert!(message.contains("got 257"), "{message}");
        dracostem_tissue_free(tissue);
    }
}

/// (That every key has an effect is `tests/capi_option_effects.rs`.)
#[test]
fn malformed_pipeline_option_values_are_refused() {
    let opts = options(&[]);
    unsafe {
        for (key, value) in [
            ("delaunay_z_scale", "0"),
            ("carve_maximal_eccentricity", "1.5"),
            ("carve_maximal_distance", "-3"),
            ("surface_push", "maybe"),
        ] {
            let (k, v) = (CString::new(key).unwrap(), CString::new(value).unwrap());
            assert_eq!(
                dracostem_options_set(opts, k.as_ptr(), v.as_ptr()),
                dracostem_status::InvalidArgument,
                "{key} = {value}"
            );
        }
        dracostem_options_free(opts);
    }
}
