//! The C API report of a pipeline mesh (`dracostem_mesh_report`,
//! `dracostem_mesh_unmeshed_cells`, `dracostem_mesh_unmeshed_reason`): a one-cell-thick
//! sheet of box cells, a single cell and a generated epidermis-only dome are reconstructed
//! as sheets with every cell; a tissue with an inside by the volume complex, also step by
//! step; a mesh from caller arrays reports no reconstruction; the 3D U-Net patch of the
//! shared data meshes every cell (the two without an image corner anchored by box
//! corners), so it lists no unmeshed cell.

mod capi_common;
mod data_common;

use capi_common::{c_image, options};
use dracostem::capi::complex::*;
use dracostem::capi::image::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::capi::tissue::*;
use dracostem::image::LabelVolume;
use dracostem::image::derive::epidermis_only;
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::quality::blocks::{Blocks, block_image};
use std::ffi::{CStr, CString};
use std::ptr;

fn tissue(img: *mut dracostem_image) -> *mut dracostem_tissue {
    let mut t = ptr::null_mut();
    let status = unsafe { dracostem_tissue_new(img, ptr::null(), None, ptr::null_mut(), &mut t) };
    assert_eq!(status, dracostem_status::Ok);
    t
}

/// The report, the unmeshed labels and their reasons of `mesh`.
fn report(mesh: *const dracostem_mesh) -> (dracostem_reconstruction_summary, Vec<(u32, String)>) {
    let mut r = dracostem_reconstruction_summary::default();
    assert_eq!(
        unsafe { dracostem_mesh_report(mesh, &mut r) },
        dracostem_status::Ok
    );
    let (mut labels, mut count) = (ptr::null(), 0usize);
    assert_eq!(
        unsafe { dracostem_mesh_unmeshed_cells(mesh, &mut labels, &mut count) },
        dracostem_status::Ok
    );
    assert_eq!(count as u64, r.unmeshed_cell_count);
    let labels: &[u32] = if count == 0 {
        &[]
    } else {
        unsafe { std::slice::from_raw_parts(labels, count) }
    };
    let unmeshed = labels
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            let reason = unsafe { dracostem_mesh_unmeshed_reason(mesh, i) };
            assert!(!reason.is_null());
            (
                l,
                unsafe { CStr::from_ptr(reason) }
                    .to_str()
                    .unwrap()
                    .to_string(),
            )
        })
        .collect();
    assert!(unsafe { dracostem_mesh_unmeshed_reason(mesh, count) }.is_null());
    (r, unmeshed)
}

/// Meshes `volume` through the C API with `method`; returns the report and unmeshed cells.
fn mesh_report(
    volume: &LabelVolume,
    method: &str,
) -> (dracostem_reconstruction_summary, Vec<(u32, String)>) {
    let img = c_image(volume);
    let t = tissue(img);
    let o = options(&[("method", method)]);
    let mut mesh = ptr::null_mut();
    let status = unsafe { dracostem_tissue_mesh(t, o, None, ptr::null_mut(), &mut mesh) };
    assert_eq!(status, dracostem_status::Ok, "{method}");
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    let out = report(mesh);
    unsafe {
        dracostem_mesh_free(mesh);
        dracostem_options_free(o);
        dracostem_tissue_free(t);
        dracostem_image_free(img);
    }
    out
}

/// Box cells of 4 µm on a `dims` grid with 1 µm of background around, 0.5 µm voxels.
fn boxes(dims: [usize; 3]) -> LabelVolume {
    let b = Blocks::grid(dims, 1.0, 4.0);
    let shape = dims.map(|d| ((2.0 + d as f64 * 4.0) / 0.5) as usize + 1);
    block_image(&b, shape, 0.5)
}

#[test]
fn a_sheet_and_a_single_cell_report_the_sheet_reconstruction() {
    for (dims, cells) in [([2, 2, 1], 4), ([1, 1, 1], 1), ([3, 1, 1], 3)] {
        for method in ["draco", "voronoi", "layers"] {
            let (r, unmeshed) = mesh_report(&boxes(dims), method);
            assert_eq!(
                r.reconstruction,
                dracostem_reconstruction::Sheet as u32,
                "{dims:?} {method}"
            );
            assert_eq!((r.image_cell_count, r.cell_count), (cells, cells));
            assert_eq!(r.separate_cell_count, 0);
            assert!(unmeshed.is_empty(), "{unmeshed:?}");
        }
    }
}

#[test]
fn a_generated_epidermis_only_dome_is_a_sheet_with_every_cell() {
    let params = SynthParams {
        l1_thickness: 0.6 * SynthParams::default().cell_size,
        base_z: 0.0,
        ..SynthParams::default()
    };
    let volume = epidermis_only(&dome_tissue(&params).unwrap().volume);
    for method in ["draco", "layers"] {
        let (r, unmeshed) = mesh_report(&volume, method);
        assert_eq!(r.reconstruction, dracostem_reconstruction::Sheet as u32);
        assert!(r.image_cell_count >= 30);
        assert_eq!(r.cell_count, r.image_cell_count, "{method}");
        assert!(unmeshed.is_empty());
    }
}

#[test]
fn a_tissue_with_an_inside_is_a_volume_one_step_by_step_too() {
    let volume = dome_tissue(&SynthParams::default()).unwrap().volume;
    let (r, _) = mesh_report(&volume, "draco");
    assert_eq!(r.reconstruction, dracostem_reconstruction::Volume as u32);
    assert_eq!(r.cell_count + r.unmeshed_cell_count, r.image_cell_count);

    let img = c_image(&volume);
    let t = tissue(img);
    let mut complex = ptr::null_mut();
    assert_eq!(
        unsafe { dracostem_tissue_delaunay(t, ptr::null(), &mut complex) },
        dracostem_status::Ok
    );
    let mut mesh = ptr::null_mut();
    assert_eq!(
        unsafe { dracostem_complex_dualize(complex, t, ptr::null(), &mut mesh) },
        dracostem_status::Ok
    );
    let (r, _) = report(mesh);
    assert_eq!(r.reconstruction, dracostem_reconstruction::Volume as u32);
    assert_eq!(r.cell_count + r.unmeshed_cell_count, r.image_cell_count);
    unsafe {
        dracostem_mesh_free(mesh);
        dracostem_complex_free(complex);
        dracostem_tissue_free(t);
        dracostem_image_free(img);
    }
}

#[test]
fn a_mesh_from_arrays_reports_no_reconstruction() {
    // One tetrahedron cell 2 against the exterior 0.
    let vertices = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let triangles: [u32; 12] = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
    let cells: [u32; 8] = [2, 0, 2, 0, 2, 0, 2, 0];
    let mut mesh = ptr::null_mut();
    let status = unsafe {
        dracostem_mesh_from_arrays(
            vertices.as_ptr(),
            4,
            triangles.as_ptr(),
            cells.as_ptr(),
            4,
            0,
            ptr::null(),
            &mut mesh,
        )
    };
    assert_eq!(status, dracostem_status::Ok);
    let (r, unmeshed) = report(mesh);
    assert_eq!(r.reconstruction, dracostem_reconstruction::None as u32);
    assert_eq!((r.image_cell_count, r.cell_count), (0, 1));
    assert!(unmeshed.is_empty());
    unsafe { dracostem_mesh_free(mesh) };
    assert!(unsafe { dracostem_mesh_unmeshed_reason(ptr::null(), 0) }.is_null());
}

#[test]
fn the_3d_unet_patch_meshes_every_cell() {
    let path = data_common::data_dir().join("derived/sample_patch_label.inr.gz");
    let path = CString::new(path.to_str().unwrap()).unwrap();
    let mut img = ptr::null_mut();
    assert_eq!(
        unsafe { dracostem_image_load(path.as_ptr(), ptr::null(), &mut img) },
        dracostem_status::Ok
    );
    let t = tissue(img);
    let mut mesh = ptr::null_mut();
    let status = unsafe { dracostem_tissue_mesh(t, ptr::null(), None, ptr::null_mut(), &mut mesh) };
    assert_eq!(status, dracostem_status::Ok);
    let (r, unmeshed) = report(mesh);
    assert_eq!(r.reconstruction, dracostem_reconstruction::Volume as u32);
    assert_eq!(r.image_cell_count, 105);
    // The two cells without an image corner inside the box are anchored by box corners.
    assert_eq!((r.cell_count, r.unmeshed_cell_count), (105, 0));
    assert!(unmeshed.is_empty(), "{unmeshed:?}");
    unsafe {
        dracostem_mesh_free(mesh);
        dracostem_tissue_free(t);
        dracostem_image_free(img);
    }
}
