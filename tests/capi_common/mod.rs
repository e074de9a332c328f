//! Helpers of the C API tests: a C image of a label volume, an options handle from
//! key/value pairs, a C mesh of a `TissueMesh` or of flat arrays, the vertex, triangle and
//! cell-label arrays of a mesh.

#![allow(dead_code)]

use dracostem::capi::image::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::image::LabelVolume;
use dracostem::mesh::TissueMesh;
use std::ffi::CString;
use std::ptr;

/// `dracostem_image_from_buffer` of `volume` (as 16-bit labels) with `options` (may be
/// NULL): the status and the image (NULL on failure).
pub fn image_with(
    volume: &LabelVolume,
    options: *const dracostem_options,
) -> (dracostem_status, *mut dracostem_image) {
    let labels: Vec<u16> = (0..volume.len())
        .map(|i| volume.data().get(i) as u16)
        .collect();
    let [nx, ny, nz] = volume.shape();
    let [vx, vy, vz] = volume.voxel_size();
    let mut img = ptr::null_mut();
    let status = unsafe {
        dracostem_image_from_buffer(
            labels.as_ptr().cast(),
            2,
            nx,
            ny,
            nz,
            vx,
            vy,
            vz,
            options,
            &mut img,
        )
    };
    (status, img)
}

/// A C image of `volume` (16-bit labels, default options).
pub fn c_image(volume: &LabelVolume) -> *mut dracostem_image {
    let (status, img) = image_with(volume, ptr::null());
    assert_eq!(status, dracostem_status::Ok);
    img
}

/// Options with the `key = value` pairs set (each must be accepted).
pub fn options(pairs: &[(&str, &str)]) -> *mut dracostem_options {
    let mut o = ptr::null_mut();
    unsafe {
        assert_eq!(dracostem_options_new(&mut o), dracostem_status::Ok);
        for (key, value) in pairs {
            let (k, v) = (CString::new(*key).unwrap(), CString::new(*value).unwrap());
            assert_eq!(
                dracostem_options_set(o, k.as_ptr(), v.as_ptr()),
                dracostem_status::Ok,
                "{key} = {value}"
            );
        }
    }
    o
}

/// A C mesh of the arrays of `mesh` (`dracostem_mesh_from_arrays`, no options).
pub fn c_mesh(mesh: &TissueMesh) -> *mut dracostem_mesh {
    c_mesh_of(
        mesh.vertices.as_flattened(),
        mesh.triangles.as_flattened(),
        mesh.triangle_cells.as_flattened(),
        mesh.exterior,
    )
}

/// A C mesh of flat arrays (3 coordinates per vertex, 3 vertices and 2 cell labels per
/// triangle) with `exterior` (`dracostem_mesh_from_arrays`, no options; must succeed).
pub fn c_mesh_of(
    xyz: &[f64],
    triangles: &[u32],
    cells: &[u32],
    exterior: u32,
) -> *mut dracostem_mesh {
    let mut out = ptr::null_mut();
    let status = unsafe {
        dracostem_mesh_from_arrays(
            xyz.as_ptr(),
            xyz.len() / 3,
            triangles.as_ptr(),
            cells.as_ptr(),
            triangles.len() / 3,
            exterior,
            ptr::null(),
            &mut out,
        )
    };
    assert_eq!(status, dracostem_status::Ok);
    out
}

/// The two cell labels of every triangle of a mesh (2 per triangle).
pub fn triangle_cells(mesh: *const dracostem_mesh) -> Vec<u32> {
    unsafe {
        let (mut cells, mut n) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_triangle_cells(mesh, &mut cells, &mut n),
            dracostem_status::Ok
        );
        std::slice::from_raw_parts(cells, 2 * n).to_vec()
    }
}

/// The vertex positions (3 per vertex) and triangles (3 per triangle) of a mesh.
pub fn vertices_and_triangles(mesh: *const dracostem_mesh) -> (Vec<f64>, Vec<u32>) {
    unsafe {
        let (mut xyz, mut nv) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_vertices(mesh, &mut xyz, &mut nv),
            dracostem_status::Ok
        );
        let (mut ijk, mut nt) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_triangles(mesh, &mut ijk, &mut nt),
            dracostem_status::Ok
        );
        (
            std::slice::from_raw_parts(xyz, 3 * nv).to_vec(),
            std::slice::from_raw_parts(ijk, 3 * nt).to_vec(),
        )
    }
}
