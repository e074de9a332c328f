//! C API shell: version, statuses, options, handle checks (NULL, wrong type, freed),
//! images from caller buffers (absurd sizes, bad sample types, summaries).

use dracostem::capi::image::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::capi::version::*;
use std::ffi::{CStr, c_void};
use std::ptr;

fn text(p: *const std::ffi::c_char) -> String {
    assert!(!p.is_null());
    unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_owned()
}

fn new_options() -> *mut dracostem_options {
    let mut o = ptr::null_mut();
    assert_eq!(
        unsafe { dracostem_options_new(&mut o) },
        dracostem_status::Ok
    );
    assert!(!o.is_null());
    o
}

/// A 4x3x2 u16 image: background 1 on the x = 0 column, cells 2 and 3 split at z.
fn small_labels() -> Vec<u16> {
    let mut v = Vec::new();
    for k in 0..2 {
        for _j in 0..3 {
            for i in 0..4 {
                v.push(if i == 0 {
                    1
                } else if k == 0 {
                    2
                } else {
                    3
                });
            }
        }
    }
    v
}

fn image_from(
    labels: &[u16],
    shape: [usize; 3],
    options: *const dracostem_options,
) -> (dracostem_status, *mut dracostem_image) {
    let mut img = ptr::null_mut();
    let status = unsafe {
        dracostem_image_from_buffer(
            labels.as_ptr().cast::<c_void>(),
            dracostem_sample_type::U16 as u32,
            shape[0],
            shape[1],
            shape[2],
            0.5,
            0.5,
            1.0,
            options,
            &mut img,
        )
    };
    (status, img)
}

#[test]
fn runtime_version_matches_cargo_toml() {
    assert_eq!(text(dracostem_version()), env!("CARGO_PKG_VERSION"));
    let parts: Vec<u32> = env!("CARGO_PKG_VERSION")
        .split('.')
        .map(|p| p.parse().unwrap())
        .collect();
    assert_eq!(
        dracostem_version_number(),
        parts[0] * 10000 + parts[1] * 100 + parts[2]
    );
}

#[test]
fn every_status_has_a_distinct_description() {
    let codes = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 99];
    let texts: std::collections::BTreeSet<String> = codes
        .iter()
        .map(|&c| text(dracostem_status_str(c)))
        .collect();
    assert_eq!(texts.len(), codes.len());
    assert_eq!(text(dracostem_status_str(0)), "success");
    // WRONG_ORDER is reserved: every step takes what it depends on as a handle.
    assert!(text(dracostem_status_str(11)).contains("not returned"));
    assert_eq!(text(dracostem_status_str(-5)), "unknown status");
    assert_eq!(text(dracostem_status_str(7000)), "unknown status");
    assert_eq!(dracostem_status::Panic as i32, 99);
    assert_eq!(dracostem_status::NullArgument as i32, 1);
}

#[test]
fn null_arguments_give_null_argument() {
    unsafe {
        assert_eq!(
            dracostem_options_new(ptr::null_mut()),
            dracostem_status::NullArgument
        );
        assert_eq!(
            dracostem_options_set(ptr::null_mut(), c"seed".as_ptr(), c"1".as_ptr()),
            dracostem_status::NullArgument
        );
        let o = new_options();
        assert_eq!(
            dracostem_options_set(o, ptr::null(), c"1".as_ptr()),
            dracostem_status::NullArgument
        );
        assert!(text(dracostem_options_last_error(o)).contains("`key` is NULL"));
        let (status, img) = image_from(&[], [0, 0, 0], o);
        assert_eq!(status, dracostem_status::InvalidArgument);
        assert!(img.is_null());
        let mut img = ptr::null_mut();
        let status =
            dracostem_image_from_buffer(ptr::null(), 2, 2, 2, 2, 1.0, 1.0, 1.0, o, &mut img);
        assert_eq!(status, dracostem_status::NullArgument);
        assert!(img.is_null(), "out-param written on failure");
        assert!(text(dracostem_options_last_error(o)).contains("`data` is NULL"));
        let labels = small_labels();
        let labels_ptr = labels.as_ptr().cast();
        let status =
            dracostem_image_from_buffer(labels_ptr, 2, 4, 3, 2, 1.0, 1.0, 1.0, o, ptr::null_mut());
        assert_eq!(status, dracostem_status::NullArgument);
        assert_eq!(
            dracostem_image_info(ptr::null(), ptr::null_mut()),
            dracostem_status::NullArgument
        );
        assert_eq!(text(dracostem_image_last_error(ptr::null())), "NULL handle");
        assert_eq!(dracostem_options_free(o), dracostem_status::Ok);
    }
}

#[test]
fn free_null_is_a_no_op_and_double_free_is_detected() {
    unsafe {
        assert_eq!(
            dracostem_options_free(ptr::null_mut()),
            dracostem_status::Ok
        );
        assert_eq!(dracostem_image_free(ptr::null_mut()), dracostem_status::Ok);
        let o = new_options();
        assert_eq!(dracostem_options_free(o), dracostem_status::Ok);
        assert_eq!(dracostem_options_free(o), dracostem_status::InvalidHandle);
        assert_eq!(
            dracostem_options_set_seed(o, 3),
            dracostem_status::InvalidHandle
        );
        assert!(text(dracostem_options_last_error(o)).starts_with("invalid handle"));
    }
}

#[test]
fn wrong_handle_type_is_detected_not_dereferenced() {
    unsafe {
        let o = new_options();
        let labels = small_labels();
        let (status, img) = image_from(&labels, [4, 3, 2], o);
        assert_eq!(status, dracostem_status::Ok);
        // An image passed where options are expected, and the reverse.
        let as_options = img.cast::<dracostem_options>();
        assert_eq!(
            dracostem_options_set_seed(as_options, 1),
            dracostem_status::InvalidHandle
        );
        assert_eq!(
            dracostem_options_free(as_options),
            dracostem_status::InvalidHandle
        );
        let mut info = dracostem_image_summary::default();
        assert_eq!(
            dracostem_image_info(o.cast::<dracostem_image>(), &mut info),
            dracostem_status::InvalidHandle
        );
        // A pointer that never was a handle.
        let mut bogus = [0u64; 8];
        assert_eq!(
            dracostem_image_info(bogus.as_mut_ptr().cast(), &mut info),
            dracostem_status::InvalidHandle
        );
        // The image still works after the misuse.
        assert_eq!(dracostem_image_info(img, &mut info), dracostem_status::Ok);
        assert_eq!(dracostem_image_free(img), dracostem_status::Ok);
        assert_eq!(dracostem_options_free(o), dracostem_status::Ok);
    }
}

#[test]
fn options_setters_validate_and_report() {
    unsafe {
        let o = new_options();
        for (key, value) in [
            ("seed", "42"),
            ("background", "0"),
            ("memory_limit", "1000"),
            ("voxel_size", "0.2, 0.2,0.5"),
            ("voxel_size", "file"),
        ] {
            let k = std::ffi::CString::new(key).unwrap();
            let v = std::ffi::CString::new(value).unwrap();
            assert_eq!(
                dracostem_options_set(o, k.as_ptr(), v.as_ptr()),
                dracostem_status::Ok,
                "{key}={value}"
            );
        }
        assert_eq!(
            dracostem_options_set(o, c"colour".as_ptr(), c"red".as_ptr()),
            dracostem_status::InvalidArgument
        );
        let message = text(dracostem_options_last_error(o));
        assert!(
            message.contains("unknown option `colour`") && message.contains("seed"),
            "{message}"
        );
        assert_eq!(
            dracostem_options_set(o, c"seed".as_ptr(), c"-3".as_ptr()),
            dracostem_status::InvalidArgument
        );
        assert!(text(dracostem_options_last_error(o)).contains("`-3`"));
        assert_eq!(
            dracostem_options_set(o, c"voxel_size".as_ptr(), c"1,0,1".as_ptr()),
            dracostem_status::InvalidArgument
        );
        assert_eq!(
            dracostem_options_set_voxel_size(o, 1.0, f64::NAN, 1.0),
            dracostem_status::InvalidArgument
        );
        assert_eq!(dracostem_options_free(o), dracostem_status::Ok);
    }
}

#[test]
fn image_from_buffer_summary() {
    unsafe {
        let labels = small_labels();
        let (status, img) = image_from(&labels, [4, 3, 2], ptr::null());
        assert_eq!(status, dracostem_status::Ok);
        let mut info = dracostem_image_summary::default();
        assert_eq!(dracostem_image_info(img, &mut info), dracostem_status::Ok);
        assert_eq!(info.shape, [4, 3, 2]);
        assert_eq!(info.voxel_size, [0.5, 0.5, 1.0]);
        assert_eq!(info.background, 1);
        assert_eq!(info.sample_type, 2);
        assert_eq!(info.voxel_count, 24);
        assert_eq!(info.cell_count, 2);
        assert_eq!(text(dracostem_image_last_error(img)), "");
        assert_eq!(dracostem_image_free(img), dracostem_status::Ok);
    }
}

#[test]
fn zero_merges_into_background_and_background_zero_counts_label_one() {
    unsafe {
        let mut labels = small_labels();
        labels[0] = 0; // one voxel of 0 among the background column
        let (status, img) = image_from(&labels, [4, 3, 2], ptr::null());
        assert_eq!(status, dracostem_status::Ok);
        let mut info = dracostem_image_summary::default();
        assert_eq!(dracostem_image_info(img, &mut info), dracostem_status::Ok);
        assert_eq!(info.cell_count, 2, "0 merged into background 1");
        dracostem_image_free(img);

        let o = new_options();
        assert_eq!(dracostem_options_set_background(o, 0), dracostem_status::Ok);
        let (status, img) = image_from(&labels, [4, 3, 2], o);
        assert_eq!(status, dracostem_status::Ok);
        assert_eq!(dracostem_image_info(img, &mut info), dracostem_status::Ok);
        assert_eq!(info.background, 0);
        assert_eq!(
            info.cell_count, 3,
            "labels 1, 2, 3 are cells when 0 is the background"
        );
        dracostem_image_free(img);
        dracostem_options_free(o);
    }
}

#[test]
fn absurd_dimensions_are_refused_before_reading() {
    unsafe {
        let o = new_options();
        let one = [2u16];
        // nx*ny*nz overflows usize: must fail without touching the 1-element buffer.
        let (status, img) = image_from(&one, [usize::MAX, 2, 3], o);
        assert_eq!(status, dracostem_status::TooLarge);
        assert!(img.is_null());
        assert!(text(dracostem_options_last_error(o)).contains("overflow"));
        // Fits usize but not the memory limit.
        assert_eq!(
            dracostem_options_set_memory_limit(o, 1 << 20),
            dracostem_status::Ok
        );
        let (status, img) = image_from(&one, [1024, 1024, 1], o);
        assert_eq!(status, dracostem_status::TooLarge);
        assert!(img.is_null());
        let message = text(dracostem_options_last_error(o));
        assert!(
            message.contains("1024x1024x1") && message.contains("1048576"),
            "{message}"
        );
        dracostem_options_free(o);
    }
}

#[test]
fn unsupported_sample_type_and_bad_voxel_size() {
    unsafe {
        let o = new_options();
        let labels = small_labels();
        let mut img = ptr::null_mut();
        let status = dracostem_image_from_buffer(
            labels.as_ptr().cast(),
            3,
            4,
            3,
            2,
            1.0,
            1.0,
            1.0,
            o,
            &mut img,
        );
        assert_eq!(status, dracostem_status::UnsupportedSampleType);
        assert!(img.is_null());
        let status = dracostem_image_from_buffer(
            labels.as_ptr().cast(),
            2,
            4,
            3,
            2,
            -1.0,
            1.0,
            1.0,
            o,
            &mut img,
        );
        assert_eq!(status, dracostem_status::InvalidArgument);
        assert!(text(dracostem_options_last_error(o)).contains("voxel size"));
        assert!(img.is_null());
        dracostem_options_free(o);
    }
}

#[test]
fn all_background_image_has_no_cells() {
    unsafe {
        let labels = vec![1u16; 8];
        let (status, img) = image_from(&labels, [2, 2, 2], ptr::null());
        assert_eq!(status, dracostem_status::Ok);
        let mut info = dracostem_image_summary::default();
        assert_eq!(dracostem_image_info(img, &mut info), dracostem_status::Ok);
        assert_eq!(info.cell_count, 0);
        dracostem_image_free(img);
    }
}
