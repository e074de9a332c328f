//! The C API from several threads at once, each with its own handles (the documented
//! rule: a handle is not used from two threads at the same time; different handles may be):
//! the shared handle registry stays consistent and every thread gets the same mesh as a
//! single-threaded run.

use dracostem::capi::image::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::capi::tissue::*;
use dracostem::image::synth::{SynthParams, dome_tissue};
use std::ffi::CString;
use std::ptr;

/// Loads `labels` as an image, analyses and meshes it (Voronoi-Star), frees everything and
/// returns the vertex coordinates and the triangles.
fn mesh_once(labels: &[u16], shape: [usize; 3], voxel: [f64; 3]) -> (Vec<f64>, Vec<u32>) {
    unsafe {
        let mut options = ptr::null_mut();
        assert_eq!(dracostem_options_new(&mut options), dracostem_status::Ok);
        let (key, value) = (
            CString::new("method").unwrap(),
            CString::new("voronoi").unwrap(),
        );
        assert_eq!(
            dracostem_options_set(options, key.as_ptr(), value.as_ptr()),
            dracostem_status::Ok
        );
        let mut image = ptr::null_mut();
        assert_eq!(
            dracostem_image_from_buffer(
                labels.as_ptr().cast(),
                2,
                shape[0],
                shape[1],
                shape[2],
                voxel[0],
                voxel[1],
                voxel[2],
                options,
                &mut image,
            ),
            dracostem_status::Ok
        );
        let mut tissue = ptr::null_mut();
        assert_eq!(
            dracostem_tissue_new(image, options, None, ptr::null_mut(), &mut tissue),
            dracostem_status::Ok
        );
        let mut mesh = ptr::null_mut();
        assert_eq!(
            dracostem_tissue_mesh(tissue, options, None, ptr::null_mut(), &mut mesh),
            dracostem_status::Ok
        );
        let (mut xyz, mut nv) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_vertices(mesh, &mut xyz, &mut nv),
            dracostem_status::Ok
        );
        let vertices = std::slice::from_raw_parts(xyz, 3 * nv).to_vec();
        let (mut tri, mut nt) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_triangles(mesh, &mut tri, &mut nt),
            dracostem_status::Ok
        );
        let triangles = std::slice::from_raw_parts(tri, 3 * nt).to_vec();
        for status in [
            dracostem_mesh_free(mesh),
            dracostem_tissue_free(tissue),
            dracostem_image_free(image),
            dracostem_options_free(options),
        ] {
            assert_eq!(status, dracostem_status::Ok);
        }
        // (No double-free check here: with other threads allocating, the freed address may
        // already belong to another thread's new mesh.)
        (vertices, triangles)
    }
}

#[test]
fn threads_with_their_own_handles_get_the_single_threaded_mesh() {
    let volume = dome_tissue(&SynthParams::default()).unwrap().volume;
    let labels: Vec<u16> = (0..volume.len())
        .map(|i| volume.data().get(i) as u16)
        .collect();
    let (shape, voxel) = (volume.shape(), volume.voxel_size());
    let reference = mesh_once(&labels, shape, voxel);
    assert!(reference.1.len() > 300);
    let results: Vec<Vec<(Vec<f64>, Vec<u32>)>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..4)
            .map(|_| {
                scope.spawn(|| {
                    (0..3)
                        .map(|_| mesh_once(&labels, shape, voxel))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().expect("no panic"))
            .collect()
    });
    for result in results.iter().flatten() {
        assert_eq!(result, &reference);
    }
}
