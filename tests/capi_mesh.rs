//! C API meshes: arrays in, validation, borrowed views, topology counts, orientation,
//! user cell values and file output.

use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use std::ffi::{CStr, CString};
use std::ptr;

const VERTICES: [f64; 12] = [0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.];
/// Outward-oriented faces of the unit tetrahedron.
const TRIANGLES: [u32; 12] = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
const CELLS: [u32; 8] = [2, 1, 2, 1, 2, 1, 2, 1];

fn tetra(triangles: &[u32]) -> (dracostem_status, *mut dracostem_mesh) {
    let mut mesh = ptr::null_mut();
    let status = unsafe {
        dracostem_mesh_from_arrays(
            VERTICES.as_ptr(),
            4,
            triangles.as_ptr(),
            CELLS.as_ptr(),
            4,
            1,
            ptr::null(),
            &mut mesh,
        )
    };
    (status, mesh)
}

fn last_error(mesh: *const dracostem_mesh) -> String {
    unsafe { CStr::from_ptr(dracostem_mesh_last_error(mesh)) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn tetrahedron_views_and_counts() {
    let (status, mesh) = tetra(&TRIANGLES);
    assert_eq!(status, dracostem_status::Ok);
    unsafe {
        let mut info = dracostem_mesh_summary::default();
        assert_eq!(dracostem_mesh_info(mesh, &mut info), dracostem_status::Ok);
        assert_eq!(info.vertex_count, 4);
        assert_eq!(info.triangle_count, 4);
        assert_eq!(info.cell_count, 1);
        assert_eq!(info.edge_count, 6);
        assert_eq!(info.wall_count, 1);
        assert_eq!(info.junction_edge_count, 0);
        assert_eq!(info.exterior, 1);

        let (mut xyz, mut n) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_vertices(mesh, &mut xyz, &mut n),
            dracostem_status::Ok
        );
        assert_eq!(n, 4);
        assert_eq!(std::slice::from_raw_parts(xyz, 3 * n), &VERTICES);
        let (mut ijk, mut m) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_triangles(mesh, &mut ijk, &mut m),
            dracostem_status::Ok
        );
        assert_eq!(std::slice::from_raw_parts(ijk, 3 * m), &TRIANGLES);
        let (mut pairs, mut m2) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_triangle_cells(mesh, &mut pairs, &mut m2),
            dracostem_status::Ok
        );
        assert_eq!(std::slice::from_raw_parts(pairs, 2 * m2), &CELLS);
        let (mut labels, mut c) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_cell_labels(mesh, &mut labels, &mut c),
            dracostem_status::Ok
        );
        assert_eq!(std::slice::from_raw_parts(labels, c), &[2]);
        let (mut tris, mut t) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_cell_triangles(mesh, 2, &mut tris, &mut t),
            dracostem_status::Ok
        );
        assert_eq!(std::slice::from_raw_parts(tris, t), &[0, 1, 2, 3]);
        // Not a cell: an error, and the out-params stay untouched.
        let mut untouched: *const u32 = ptr::null();
        let mut untouched_n = 77usize;
        assert_eq!(
            dracostem_mesh_cell_triangles(mesh, 9, &mut untouched, &mut untouched_n),
            dracostem_status::InvalidArgument
        );
        assert!(untouched.is_null() && untouched_n == 77);
        assert!(last_error(mesh).contains("label 9"));
        assert_eq!(
            dracostem_mesh_vertices(mesh, ptr::null_mut(), &mut n),
            dracostem_status::NullArgument
        );
        assert_eq!(dracostem_mesh_check(mesh), dracostem_status::Ok);
        assert_eq!(dracostem_mesh_free(mesh), dracostem_status::Ok);
    }
}

#[test]
fn invalid_arrays_are_refused_with_the_triangle_named() {
    let mut bad = TRIANGLES;
    bad[4] = 7; // vertex index out of range in triangle 1
    let mut options = ptr::null_mut();
    let mut mesh = ptr::null_mut();
    unsafe {
        assert_eq!(dracostem_options_new(&mut options), dracostem_status::Ok);
        let status = dracostem_mesh_from_arrays(
            VERTICES.as_ptr(),
            4,
            bad.as_ptr(),
            CELLS.as_ptr(),
            4,
            1,
            options,
            &mut mesh,
        );
        assert_eq!(status, dracostem_status::InvalidArgument);
        let message = CStr::from_ptr(dracostem_options_last_error(options)).to_string_lossy();
        assert!(message.contains("triangle 1"), "{message}");
        dracostem_options_free(options);
    }
    assert!(mesh.is_null());
    let mut out = ptr::null_mut();
    let status = unsafe {
        dracostem_mesh_from_arrays(
            ptr::null(),
            4,
            TRIANGLES.as_ptr(),
            CELLS.as_ptr(),
            4,
            1,
            ptr::null(),
            &mut out,
        )
    };
    assert_eq!(status, dracostem_status::NullArgument);
    assert!(out.is_null());
}

#[test]
fn flipped_triangle_fails_the_check_and_orient_repairs_it() {
    let mut flipped = TRIANGLES;
    flipped.swap(0, 1); // triangle 0 now points into the cell
    let (status, mesh) = tetra(&flipped);
    assert_eq!(status, dracostem_status::Ok);
    unsafe {
        assert_eq!(dracostem_mesh_check(mesh), dracostem_status::Algorithm);
        assert!(
            last_error(mesh).contains("invariant"),
            "{}",
            last_error(mesh)
        );
        assert_eq!(dracostem_mesh_orient(mesh), dracostem_status::Ok);
        assert_eq!(dracostem_mesh_check(mesh), dracostem_status::Ok);
        dracostem_mesh_free(mesh);
    }
}

#[test]
fn write_with_user_values_and_bad_names_formats() {
    let (_, mesh) = tetra(&TRIANGLES);
    let dir = std::env::temp_dir().join(format!("dracostem-capi-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    unsafe {
        let labels = [2u32];
        let values = [3.5f64];
        assert_eq!(
            dracostem_mesh_set_cell_values(
                mesh,
                c"pressure".as_ptr(),
                labels.as_ptr(),
                values.as_ptr(),
                1
            ),
            dracostem_status::Ok
        );
        assert_eq!(
            dracostem_mesh_set_cell_values(
                mesh,
                c"9bad name".as_ptr(),
                labels.as_ptr(),
                values.as_ptr(),
                1
            ),
            dracostem_status::InvalidArgument
        );
        let ply = dir.join("tetra.ply");
        let c_ply = CString::new(ply.to_str().unwrap()).unwrap();
        assert_eq!(
            dracostem_mesh_write(mesh, c_ply.as_ptr(), dracostem_mesh_format::PlyAscii as u32),
            dracostem_status::Ok
        );
        let text = std::fs::read_to_string(&ply).unwrap();
        assert!(text.starts_with("ply\nformat ascii"));
        assert!(text.contains("pressure"), "user values written");
        let obj = dir.join("tetra.obj");
        let c_obj = CString::new(obj.to_str().unwrap()).unwrap();
        assert_eq!(
            dracostem_mesh_write(mesh, c_obj.as_ptr(), 0),
            dracostem_status::Ok
        );
        assert!(std::fs::metadata(&obj).unwrap().len() > 0);
        let unknown = dir.join("tetra.xyz");
        let c_unknown = CString::new(unknown.to_str().unwrap()).unwrap();
        assert_eq!(
            dracostem_mesh_write(mesh, c_unknown.as_ptr(), 0),
            dracostem_status::InvalidArgument
        );
        assert_eq!(
            dracostem_mesh_write(mesh, c_ply.as_ptr(), 42),
            dracostem_status::InvalidArgument
        );
        let missing_dir = dir.join("no/such/dir/t.ply");
        let c_missing = CString::new(missing_dir.to_str().unwrap()).unwrap();
        assert_ne!(
            dracostem_mesh_write(mesh, c_missing.as_ptr(), 1),
            dracostem_status::Ok
        );
        assert!(!missing_dir.exists());
        dracostem_mesh_free(mesh);
    }
}
