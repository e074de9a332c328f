//! STEM through the C API: `dracostem_mesh_enhance` (in place, report, no intersecting
//! triangles, the mesh unchanged on cancel or failure), `dracostem_tissue_mesh` with method
//! draco-stem, external meshes from arrays and from a PLY file (`dracostem_mesh_read`),
//! and the validation of the `stem_*` option keys.

mod capi_common;

use capi_common::{c_image, c_mesh_of, options, triangle_cells, vertices_and_triangles};
use dracostem::capi::image::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::capi::stem::*;
use dracostem::capi::tissue::*;
use dracostem::image::synth::{SynthParams, dome_tissue};
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr;

/// The analysed tissue of the default small dome.
fn tissue() -> *mut dracostem_tissue {
    let volume = dome_tissue(&SynthParams::default()).unwrap().volume;
    let img = c_image(&volume);
    let mut tissue = ptr::null_mut();
    unsafe {
        let status = dracostem_tissue_new(img, ptr::null(), None, ptr::null_mut(), &mut tissue);
        assert_eq!(status, dracostem_status::Ok);
        assert_eq!(dracostem_image_free(img), dracostem_status::Ok);
    }
    tissue
}

/// The mesh of `tissue` with `method`.
fn mesh_of(tissue: *const dracostem_tissue, method: &str) -> *mut dracostem_mesh {
    let o = options(&[("method", method)]);
    let mut mesh = ptr::null_mut();
    unsafe {
        let status = dracostem_tissue_mesh(tissue, o, None, ptr::null_mut(), &mut mesh);
        assert_eq!(status, dracostem_status::Ok, "{}", error(o));
        dracostem_options_free(o);
    }
    mesh
}

fn error(o: *const dracostem_options) -> String {
    unsafe { CStr::from_ptr(dracostem_options_last_error(o)) }
        .to_string_lossy()
        .into_owned()
}

fn mesh_error(m: *const dracostem_mesh) -> String {
    unsafe { CStr::from_ptr(dracostem_mesh_last_error(m)) }
        .to_string_lossy()
        .into_owned()
}

fn crossings(mesh: *const dracostem_mesh) -> usize {
    let (mut pairs, mut n) = (ptr::null(), 0usize);
    let status = unsafe { dracostem_mesh_crossing_pairs(mesh, &mut pairs, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    n
}

fn report(mesh: *const dracostem_mesh) -> dracostem_stem_report {
    let mut r = dracostem_stem_report::default();
    let status = unsafe { dracostem_mesh_stem_report(mesh, &mut r) };
    assert_eq!(status, dracostem_status::Ok, "{}", mesh_error(mesh));
    r
}

#[test]
fn enhance_replaces_the_mesh_and_reports_every_stage() {
    let t = tissue();
    let mesh = mesh_of(t, "draco");
    let (before, before_triangles) = vertices_and_triangles(mesh);
    let mut r = dracostem_stem_report::default();
    assert_eq!(
        unsafe { dracostem_mesh_stem_report(mesh, &mut r) },
        dracostem_status::NotAvailable,
        "a DRACO-Star mesh has no STEM report"
    );
    let status = unsafe { dracostem_mesh_enhance(mesh, t, ptr::null(), None, ptr::null_mut()) };
    assert_eq!(status, dracostem_status::Ok, "{}", mesh_error(mesh));
    let (after, after_triangles) = vertices_and_triangles(mesh);
    assert_ne!(before, after);
    let r = report(mesh);
    assert_eq!(r.triangles as usize, after_triangles.len() / 3);
    assert_eq!(r.vertices as usize, after.len() / 3);
    assert!(r.triangles as usize > before_triangles.len() / 3);
    assert!(r.remesh_splits + r.remesh_collapses > 0);
    assert!(r.attach_samples > 0);
    assert_eq!(r.optimize_passes, 21);
    assert!(r.edge_length > 0.0);
    assert_eq!(r.crossing_triangle_pairs, 0);
    assert_eq!(crossings(mesh), 0);
    assert!(r.seconds >= r.optimize_seconds);
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    unsafe {
        dracostem_mesh_free(mesh);
        dracostem_tissue_free(t);
    }
}

#[test]
fn draco_stem_method_gives_the_enhanced_draco_mesh() {
    let t = tissue();
    let one_call = mesh_of(t, "draco-stem");
    let stepwise = mesh_of(t, "draco");
    unsafe {
        let status = dracostem_mesh_enhance(stepwise, t, ptr::null(), None, ptr::null_mut());
        assert_eq!(status, dracostem_status::Ok);
    }
    assert_eq!(
        vertices_and_triangles(one_call),
        vertices_and_triangles(stepwise)
    );
    assert_eq!(report(one_call).triangles, report(stepwise).triangles);
    unsafe {
        dracostem_mesh_free(one_call);
        dracostem_mesh_free(stepwise);
        dracostem_tissue_free(t);
    }
}

extern "C" fn cancel_in_optimize(step: *const c_char, _: f64, calls: *mut c_void) -> i32 {
    let step = unsafe { CStr::from_ptr(step) }.to_string_lossy();
    unsafe { *(calls as *mut usize) += 1 };
    i32::from(step != "stem optimize")
}

#[test]
fn a_cancelled_enhance_leaves_the_mesh_as_it_was() {
    let t = tissue();
    let mesh = mesh_of(t, "draco");
    let before = vertices_and_triangles(mesh);
    let mut calls = 0usize;
    let status = unsafe {
        dracostem_mesh_enhance(
            mesh,
            t,
            ptr::null(),
            Some(cancel_in_optimize),
            (&mut calls as *mut usize).cast(),
        )
    };
    assert_eq!(status, dracostem_status::Cancelled);
    assert!(calls > 0);
    assert_eq!(vertices_and_triangles(mesh), before);
    unsafe {
        dracostem_mesh_free(mesh);
        dracostem_tissue_free(t);
    }
}

#[test]
fn every_stem_key_is_validated() {
    let o = options(&[]);
    let bad = [
        ("stem_edge_length", "-1"),
        ("stem_edge_length", "big"),
        ("stem_triangles_per_cell", "0"),
        ("stem_split", "maybe"),
        ("stem_remesh_iterations", "-2"),
        ("stem_iterations", "x"),
        ("stem_sigma", "0"),
        ("stem_sigma_decay", "0"),
        ("stem_taubin_sigma", "nan"),
        ("stem_weight_taubin", "-0.1"),
        ("stem_weight_image", "inf"),
        ("stem_attach_max_distance", "0"),
        ("stem_attach_ray_distance", "-1"),
        ("stem_project_ray_distance", "nan"),
        ("stem_flip_passes", "1.5"),
        ("stem_guard_every", "0"),
        ("stem_attach_every", "0"),
        ("stem_untangle_rounds", ""),
    ];
    for (key, value) in bad {
        let (k, v) = (CString::new(key).unwrap(), CString::new(value).unwrap());
        let status = unsafe { dracostem_options_set(o, k.as_ptr(), v.as_ptr()) };
        assert_eq!(status, dracostem_status::InvalidArgument, "{key} = {value}");
        assert!(error(o).contains(key), "{}", error(o));
    }
    let good = [
        ("stem_edge_length", "auto"),
        ("stem_edge_length", "1.5"),
        ("stem_split", "false"),
        ("stem_weight_image", "0"),
        ("stem_iterations", "5"),
        ("stem_guard_every", "1"),
        ("stem_attach_every", "3"),
        ("stem_attach_ray_distance", "0"),
        ("stem_project_ray_distance", "6.5"),
    ];
    for (key, value) in good {
        let (k, v) = (CString::new(key).unwrap(), CString::new(value).unwrap());
        let status = unsafe { dracostem_options_set(o, k.as_ptr(), v.as_ptr()) };
        assert_eq!(status, dracostem_status::Ok, "{key} = {value}");
    }
    unsafe { dracostem_options_free(o) };
}

#[test]
fn stem_options_reach_the_enhancement() {
    let t = tissue();
    let triangles = |pairs: &[(&str, &str)]| {
        let mesh = mesh_of(t, "draco");
        let o = options(pairs);
        let status = unsafe { dracostem_mesh_enhance(mesh, t, o, None, ptr::null_mut()) };
        assert_eq!(status, dracostem_status::Ok, "{}", error(o));
        let r = report(mesh);
        unsafe {
            dracostem_options_free(o);
            dracostem_mesh_free(mesh);
        }
        r
    };
    let default = triangles(&[]);
    let fine = triangles(&[("stem_triangles_per_cell", "300")]);
    assert!(fine.triangles as f64 > 1.6 * default.triangles as f64);
    let few = triangles(&[("stem_iterations", "3")]);
    assert_eq!(few.optimize_passes, 4);
    let no_flips = triangles(&[("stem_flip_passes", "0")]);
    assert_eq!(no_flips.optimize_flips, 0);
    unsafe { dracostem_tissue_free(t) };
}

#[test]
fn external_meshes_from_arrays_and_files_are_enhanced_without_an_image() {
    let t = tissue();
    let source = mesh_of(t, "draco");
    let (xyz, tri) = vertices_and_triangles(source);
    let cells = triangle_cells(source);
    let from_arrays = c_mesh_of(&xyz, &tri, &cells, 1);
    let status = unsafe {
        dracostem_mesh_enhance(from_arrays, ptr::null(), ptr::null(), None, ptr::null_mut())
    };
    assert_eq!(status, dracostem_status::Ok, "{}", mesh_error(from_arrays));
    let r = report(from_arrays);
    assert_eq!(r.attach_samples, 0, "no image, no attachment");
    assert_eq!(r.crossing_triangle_pairs, 0);

    // Through a PLY file.
    let dir = std::env::temp_dir().join(format!("dracostem-capi-stem-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = CString::new(dir.join("draco.ply").to_str().unwrap()).unwrap();
    unsafe {
        assert_eq!(
            dracostem_mesh_write(source, path.as_ptr(), dracostem_mesh_format::Ply as u32),
            dracostem_status::Ok
        );
    }
    let mut read = ptr::null_mut();
    let status = unsafe { dracostem_mesh_read(path.as_ptr(), ptr::null(), &mut read) };
    assert_eq!(status, dracostem_status::Ok);
    assert_eq!(vertices_and_triangles(read), (xyz.clone(), tri.clone()));
    let status = unsafe { dracostem_mesh_enhance(read, t, ptr::null(), None, ptr::null_mut()) };
    assert_eq!(status, dracostem_status::Ok, "{}", mesh_error(read));
    assert_eq!(report(read).crossing_triangle_pairs, 0);

    // A file that is not a mesh, and a mesh that is not a tissue (an open cell).
    let junk = dir.join("junk.ply");
    std::fs::write(&junk, b"ply\nformat ascii 1.0\nelement vertex 2\n").unwrap();
    let junk = CString::new(junk.to_str().unwrap()).unwrap();
    let o = options(&[]);
    let mut none = ptr::null_mut();
    let status = unsafe { dracostem_mesh_read(junk.as_ptr(), o, &mut none) };
    assert_ne!(status, dracostem_status::Ok);
    assert!(none.is_null());
    assert!(!error(o).is_empty());
    // The last triangle left out: an open cell.
    let open = c_mesh_of(&xyz, &tri[..tri.len() - 3], &cells[..cells.len() - 2], 1);
    let before = vertices_and_triangles(open);
    let status = unsafe { dracostem_mesh_enhance(open, t, ptr::null(), None, ptr::null_mut()) };
    assert_eq!(status, dracostem_status::InvalidArgument);
    assert!(
        mesh_error(open).contains("valid tissue mesh"),
        "{}",
        mesh_error(open)
    );
    assert_eq!(vertices_and_triangles(open), before);
    unsafe {
        dracostem_options_free(o);
        dracostem_mesh_free(open);
        dracostem_mesh_free(read);
        dracostem_mesh_free(from_arrays);
        dracostem_mesh_free(source);
        dracostem_tissue_free(t);
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A mesh exported cell by cell (every cell's surface on vertices of its own, each inner
/// wall listed by both its cells) is refused as it is and enhanced with `stem_repair`.
#[test]
fn a_mesh_exported_cell_by_cell_is_enhanced_with_the_repair_option() {
    let t = tissue();
    let source = mesh_of(t, "draco");
    let (xyz, tri) = vertices_and_triangles(source);
    let cells = triangle_cells(source);
    // Explode: three vertices per triangle side, the inner walls twice.
    let (mut ex_xyz, mut ex_tri, mut ex_cells) = (Vec::new(), Vec::new(), Vec::new());
    let mut inner = 0;
    for k in 0..tri.len() / 3 {
        let corners = [tri[3 * k], tri[3 * k + 1], tri[3 * k + 2]];
        let (a, b) = (cells[2 * k], cells[2 * k + 1]);
        let sides: &[([usize; 3], [u32; 2])] = if b == 1 {
            &[([0, 1, 2], [a, b])]
        } else {
            inner += 1;
            &[([0, 1, 2], [a, b]), ([0, 2, 1], [b, a])]
        };
        for (order, labels) in sides {
            for &i in order {
                let v = corners[i] as usize;
                ex_tri.push((ex_xyz.len() / 3) as u32);
                ex_xyz.extend_from_slice(&xyz[3 * v..3 * v + 3]);
            }
            ex_cells.extend_from_slice(labels);
        }
    }
    let exploded = || c_mesh_of(&ex_xyz, &ex_tri, &ex_cells, 1);
    let refused = exploded();
    let status = unsafe { dracostem_mesh_enhance(refused, t, ptr::null(), None, ptr::null_mut()) };
    assert_eq!(status, dracostem_status::InvalidArgument);
    assert!(
        mesh_error(refused).contains("stem_repair"),
        "{}",
        mesh_error(refused)
    );
    assert_eq!(
        vertices_and_triangles(refused),
        (ex_xyz.clone(), ex_tri.clone())
    );

    let repaired = exploded();
    let o = options(&[("stem_repair", "true")]);
    let status = unsafe { dracostem_mesh_enhance(repaired, t, o, None, ptr::null_mut()) };
    assert_eq!(status, dracostem_status::Ok, "{}", mesh_error(repaired));
    let r = report(repaired);
    assert_eq!(
        r.repair_welded_vertices as usize,
        ex_xyz.len() / 3 - xyz.len() / 3
    );
    assert_eq!(r.repair_removed_triangles, inner);
    let direct = mesh_of(t, "draco");
    let status = unsafe { dracostem_mesh_enhance(direct, t, ptr::null(), None, ptr::null_mut()) };
    assert_eq!(status, dracostem_status::Ok);
    assert_eq!(r.cells, report(direct).cells);
    unsafe {
        dracostem_mesh_free(refused);
        dracostem_mesh_free(repaired);
        dracostem_mesh_free(direct);
        dracostem_mesh_free(source);
        dracostem_options_free(o);
        dracostem_tissue_free(t);
    }
}
