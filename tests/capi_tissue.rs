//! C API tissues: analysis of an image built in the test (8 octant cells in a background
//! shell: known counts, volumes, barycenters), progress and cancellation, empty images.

use dracostem::capi::image::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::capi::tissue::*;
use std::ffi::{CStr, c_char, c_void};
use std::ptr;

/// 6×6×6 voxels of 0.5 µm: background 1 on the outer shell, the inner 4×4×4 split into
/// eight 2×2×2 octant cells labelled 2..=9.
fn octants() -> Vec<u16> {
    let mut v = vec![1u16; 216];
    for k in 1..5 {
        for j in 1..5 {
            for i in 1..5 {
                let octant = (i - 1) / 2 + 2 * ((j - 1) / 2) + 4 * ((k - 1) / 2);
                v[i + 6 * (j + 6 * k)] = 2 + octant as u16;
            }
        }
    }
    v
}

fn image(labels: &[u16], n: usize) -> *mut dracostem_image {
    let mut img = ptr::null_mut();
    let status = unsafe {
        dracostem_image_from_buffer(
            labels.as_ptr().cast(),
            2,
            n,
            n,
            n,
            0.5,
            0.5,
            0.5,
            ptr::null(),
            &mut img,
        )
    };
    assert_eq!(status, dracostem_status::Ok);
    img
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

unsafe extern "C" fn cancel(_step: *const c_char, _fraction: f64, _userdata: *mut c_void) -> i32 {
    0
}

#[test]
fn octant_tissue_counts_and_cells() {
    let img = image(&octants(), 6);
    let mut calls = 0u32;
    let mut tissue = ptr::null_mut();
    let mut options = ptr::null_mut();
    unsafe {
        // With the reference's 5-voxel stack margin every cell of this 6-voxel image is
        // "at the margin" and in no layer; a zero margin makes all eight octants L1.
        assert_eq!(dracostem_options_new(&mut options), dracostem_status::Ok);
        let (key, value) = (c"margin_voxels", c"0");
        assert_eq!(
            dracostem_options_set(options, key.as_ptr(), value.as_ptr()),
            dracostem_status::Ok
        );
        let status = dracostem_tissue_new(
            img,
            options,
            Some(count_calls),
            (&mut calls as *mut u32).cast(),
            &mut tissue,
        );
        assert_eq!(status, dracostem_status::Ok);
        assert!(calls > 0, "the progress callback was called");
        // The tissue keeps the image alive on its own.
        assert_eq!(dracostem_image_free(img), dracostem_status::Ok);

        let mut info = dracostem_tissue_summary::default();
        assert_eq!(
            dracostem_tissue_info(tissue, &mut info),
            dracostem_status::Ok
        );
        assert_eq!(info.cell_count, 8);
        assert_eq!(info.cell_pair_count, 12, "each octant touches 3 others");
        assert_eq!(
            info.adjacent_pair_count, 20,
            "plus one wall with the background each"
        );
        assert_eq!(info.l1_count, 8);
        assert_eq!(info.background, 1);
        assert!(
            info.corner_count >= 70,
            "the centre cube alone has C(8,4) 4-tuples"
        );

        let (mut labels, mut n) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_tissue_cells(tissue, &mut labels, &mut n),
            dracostem_status::Ok
        );
        assert_eq!(
            std::slice::from_raw_parts(labels, n),
            &[2, 3, 4, 5, 6, 7, 8, 9]
        );

        let (mut pairs, mut m) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_tissue_cell_pairs(tissue, &mut pairs, &mut m),
            dracostem_status::Ok
        );
        let pairs = std::slice::from_raw_parts(pairs, 2 * m);
        assert!(pairs.chunks(2).all(|p| p[0] < p[1] && p[0] >= 2));
        assert!(pairs.chunks(2).any(|p| p == [2, 3]));
        assert!(
            !pairs.chunks(2).any(|p| p == [2, 9]),
            "opposite octants do not touch"
        );

        let mut cell = dracostem_cell_info::default();
        assert_eq!(
            dracostem_tissue_cell(tissue, 2, &mut cell),
            dracostem_status::Ok
        );
        assert_eq!(cell.voxel_count, 8);
        assert!((cell.volume - 8.0 * 0.125).abs() < 1e-12);
        // Voxels 1 and 2 on each axis: centre 1.5 voxels = 0.75 µm.
        for c in cell.barycenter {
            assert!((c - 0.75).abs() < 1e-12, "{:?}", cell.barycenter);
        }
        assert_eq!(cell.layer, 1);
        assert_eq!(
            dracostem_tissue_cell(tissue, 1, &mut cell),
            dracostem_status::InvalidArgument,
            "the background is not a cell"
        );
        let message = CStr::from_ptr(dracostem_tissue_last_error(tissue))
            .to_string_lossy()
            .into_owned();
        assert!(message.contains("label 1"), "{message}");

        let mut area = 0.0;
        assert_eq!(
            dracostem_tissue_wall_area(tissue, 2, 3, &mut area),
            dracostem_status::Ok
        );
        assert!(
            (area - 4.0 * 0.25).abs() < 1e-12,
            "2x2 voxel faces of 0.25 µm²"
        );
        assert_eq!(
            dracostem_tissue_wall_area(tissue, 2, 9, &mut area),
            dracostem_status::InvalidArgument
        );

        let (mut corners, mut positions, mut c) = (ptr::null(), ptr::null(), 0usize);
        assert_eq!(
            dracostem_tissue_corners(tissue, &mut corners, &mut positions, &mut c),
            dracostem_status::Ok
        );
        assert_eq!(c as u64, info.corner_count);
        let quads = std::slice::from_raw_parts(corners, 4 * c);
        assert!(quads.chunks(4).any(|q| q == [2, 3, 4, 5]));
        assert!(!positions.is_null());
        assert_eq!(dracostem_tissue_free(tissue), dracostem_status::Ok);
        assert_eq!(dracostem_options_free(options), dracostem_status::Ok);
    }
}

#[test]
fn default_stack_margin_keeps_small_images_out_of_the_layers() {
    let img = image(&octants(), 6);
    let mut tissue = ptr::null_mut();
    unsafe {
        let status = dracostem_tissue_new(img, ptr::null(), None, ptr::null_mut(), &mut tissue);
        assert_eq!(status, dracostem_status::Ok);
        let mut info = dracostem_tissue_summary::default();
        assert_eq!(
            dracostem_tissue_info(tissue, &mut info),
            dracostem_status::Ok
        );
        assert_eq!((info.cell_count, info.l1_count, info.l2_count), (8, 0, 0));
        dracostem_tissue_free(tissue);
        dracostem_image_free(img);
    }
}

#[test]
fn cancelling_gives_cancelled_and_no_tissue() {
    let img = image(&octants(), 6);
    let mut options = ptr::null_mut();
    let mut tissue = ptr::null_mut();
    unsafe {
        assert_eq!(dracostem_options_new(&mut options), dracostem_status::Ok);
        let status = dracostem_tissue_new(img, options, Some(cancel), ptr::null_mut(), &mut tissue);
        assert_eq!(status, dracostem_status::Cancelled);
        assert!(tissue.is_null());
        let message = CStr::from_ptr(dracostem_options_last_error(options))
            .to_string_lossy()
            .into_owned();
        assert!(message.contains("cancel"), "{message}");
        dracostem_options_free(options);
        dracostem_image_free(img);
    }
}

#[test]
fn background_only_and_one_cell_images() {
    let empty = vec![1u16; 27];
    let img = image(&empty, 3);
    let mut options = ptr::null_mut();
    let mut tissue = ptr::null_mut();
    unsafe {
        assert_eq!(dracostem_options_new(&mut options), dracostem_status::Ok);
        let status = dracostem_tissue_new(img, options, None, ptr::null_mut(), &mut tissue);
        assert_eq!(status, dracostem_status::NoCells);
        assert!(tissue.is_null());
        dracostem_image_free(img);

        let mut one = vec![1u16; 27];
        one[13] = 5; // the centre voxel
        let img = image(&one, 3);
        let status = dracostem_tissue_new(img, options, None, ptr::null_mut(), &mut tissue);
        assert_eq!(status, dracostem_status::Ok);
        let mut info = dracostem_tissue_summary::default();
        assert_eq!(
            dracostem_tissue_info(tissue, &mut info),
            dracostem_status::Ok
        );
        assert_eq!(
            (
                info.cell_count,
                info.cell_pair_count,
                info.adjacent_pair_count
            ),
            (1, 0, 1)
        );
        assert_eq!(info.corner_count, 0);
        dracostem_tissue_free(tissue);
        dracostem_image_free(img);
        dracostem_options_free(options);
    }
}
