//! `dracostem_quality_compute` on the cube-grid tissue (exact mesh and image): the known
//! scores against the tissue, the same scores from the image analysed with the options'
//! settings or from both handles, a refused image that is not the tissue's, and only the
//! image-free estimators without an image.

mod capi_common;

use capi_common::{c_image, c_mesh, options};
use dracostem::capi::image::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::quality::*;
use dracostem::capi::status::*;
use dracostem::capi::tissue::*;
use dracostem::quality::blocks::{Blocks, block_image, block_mesh};
use std::ffi::CStr;
use std::ptr;

/// 3×3×3 cubes of 2 µm, walls between the centres of 0.5 µm voxels (as in
/// `src/quality/tests.rs`).
fn cube_grid() -> Blocks {
    Blocks::grid([3, 3, 3], 1.75, 2.0)
}

/// The twelve scores (None: not available) of a quality computation.
fn scores(
    mesh: *const dracostem_mesh,
    image: *const dracostem_image,
    tissue: *const dracostem_tissue,
    options: *const dracostem_options,
) -> Vec<Option<f64>> {
    let mut q = ptr::null_mut();
    unsafe {
        assert_eq!(
            dracostem_quality_compute(mesh, image, tissue, options, &mut q),
            dracostem_status::Ok
        );
        let out = (0..12)
            .map(|e| {
                let mut v = f64::NAN;
                match dracostem_quality_get(q, e, &mut v) {
                    dracostem_status::Ok => Some(v),
                    dracostem_status::NotAvailable => None,
                    other => panic!("estimator {e}: {other:?}"),
                }
            })
            .collect();
        dracostem_quality_free(q);
        out
    }
}

#[test]
fn quality_from_the_tissue_the_image_or_both_gives_the_known_scores() {
    let blocks = cube_grid();
    let volume = block_image(&blocks, [19, 19, 19], 0.5);
    let (image, mesh) = (c_image(&volume), c_mesh(&block_mesh(&blocks)));
    let mut tissue = ptr::null_mut();
    unsafe {
        assert_eq!(
            dracostem_tissue_new(image, ptr::null(), None, ptr::null_mut(), &mut tissue),
            dracostem_status::Ok
        );
    }
    let from_tissue = scores(mesh, ptr::null(), tissue, ptr::null());
    // Known figures (src/quality/tests.rs): convex cells, exact voxel overlap and volumes,
    // every corner a clique.
    let known = [
        (dracostem_estimator::CellConvexity, 1.0),
        (dracostem_estimator::CellCliques, 0.0),
        (dracostem_estimator::ImageAccuracy, 1.0),
        (dracostem_estimator::CellVolumeError, 1.0),
        (dracostem_estimator::MeshComplexity, 1.0),
    ];
    for (e, v) in known {
        let got = from_tissue[e as usize].unwrap();
        assert!((got - v).abs() < 1e-9, "{e:?} = {got}, expected {v}");
    }
    // The image alone, analysed with the options' analysis settings; both handles.
    let options = options(&[("margin_voxels", "0"), ("components", "false")]);
    assert_eq!(scores(mesh, image, ptr::null(), options), from_tissue);
    assert_eq!(scores(mesh, image, tissue, ptr::null()), from_tissue);
    // No image: the seven image-free estimators, the same values.
    let intrinsic = scores(mesh, ptr::null(), ptr::null(), ptr::null());
    for e in 0..12 {
        let needs_image = [3, 4, 5, 10, 11].contains(&e);
        let expected = if needs_image { None } else { from_tissue[e] };
        assert_eq!(intrinsic[e], expected, "estimator {e}");
    }
    unsafe {
        dracostem_options_free(options);
        dracostem_tissue_free(tissue);
        dracostem_image_free(image);
        dracostem_mesh_free(mesh);
    }
}

#[test]
fn an_image_that_is_not_the_tissues_is_refused() {
    let blocks = cube_grid();
    let volume = block_image(&blocks, [19, 19, 19], 0.5);
    let (image, other, mesh) = (
        c_image(&volume),
        c_image(&volume),
        c_mesh(&block_mesh(&blocks)),
    );
    let options = options(&[]);
    unsafe {
        let mut tissue = ptr::null_mut();
        assert_eq!(
            dracostem_tissue_new(image, ptr::null(), None, ptr::null_mut(), &mut tissue),
            dracostem_status::Ok
        );
        let mut q = ptr::null_mut();
        assert_eq!(
            dracostem_quality_compute(mesh, other, tissue, options, &mut q),
            dracostem_status::InvalidArgument
        );
        assert!(q.is_null(), "out written only on success");
        let message = CStr::from_ptr(dracostem_options_last_error(options)).to_string_lossy();
        assert!(message.contains("not made from this image"), "{message}");
        dracostem_tissue_free(tissue);
    }
    unsafe {
        dracostem_options_free(options);
        dracostem_image_free(image);
        dracostem_image_free(other);
        dracostem_mesh_free(mesh);
    }
}
