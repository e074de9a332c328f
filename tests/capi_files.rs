//! C API image loading: missing files, wrong magic, truncated data, memory limit, a file
//! written by the library itself, and a real image from `$DRACOSTEM_DATA`.

mod data_common;

use data_common::data_dir;

use dracostem::capi::image::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use dracostem::image::{BufferRef, LabelVolume, LoadOptions};
use std::ffi::{CStr, CString};
use std::path::PathBuf;
use std::ptr;

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dracostem-capi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

struct Loaded {
    status: dracostem_status,
    image: *mut dracostem_image,
    message: String,
}

fn load(path: &std::path::Path, configure: impl Fn(*mut dracostem_options)) -> Loaded {
    unsafe {
        let mut options = ptr::null_mut();
        assert_eq!(dracostem_options_new(&mut options), dracostem_status::Ok);
        configure(options);
        let c_path = CString::new(path.to_str().unwrap()).unwrap();
        let mut image = ptr::null_mut();
        let status = dracostem_image_load(c_path.as_ptr(), options, &mut image);
        let message = CStr::from_ptr(dracostem_options_last_error(options))
            .to_string_lossy()
            .into_owned();
        dracostem_options_free(options);
        Loaded {
            status,
            image,
            message,
        }
    }
}

fn write_test_inr(path: &std::path::Path) {
    let labels: Vec<u16> = (0..6 * 5 * 4).map(|i| [1u16, 2, 3][i % 3]).collect();
    let volume = LabelVolume::from_buffer(
        [6, 5, 4],
        [0.5, 0.5, 1.0],
        BufferRef::U16(&labels),
        &LoadOptions::default(),
    )
    .unwrap();
    dracostem::image::inr::write_inr(&volume, path).unwrap();
}

#[test]
fn missing_file_is_file_not_found_with_the_path() {
    let path = temp_path("does-not-exist.inr");
    let r = load(&path, |_| {});
    assert_eq!(r.status, dracostem_status::FileNotFound);
    assert!(r.image.is_null());
    assert!(r.message.contains("does-not-exist.inr"), "{}", r.message);
}

#[test]
fn wrong_magic_is_bad_format() {
    let path = temp_path("not-an-image.inr");
    std::fs::write(&path, b"hello, this is plain text and not a label image\n").unwrap();
    let r = load(&path, |_| {});
    assert_eq!(r.status, dracostem_status::BadFormat);
    assert!(r.image.is_null());
    assert!(r.message.contains("not-an-image.inr"), "{}", r.message);
}

#[test]
fn written_inr_loads_back_and_truncated_copy_is_refused() {
    let path = temp_path("small.inr");
    write_test_inr(&path);
    let r = load(&path, |_| {});
    assert_eq!(r.status, dracostem_status::Ok, "{}", r.message);
    let mut info = dracostem_image_summary::default();
    unsafe {
        assert_eq!(
            dracostem_image_info(r.image, &mut info),
            dracostem_status::Ok
        );
        dracostem_image_free(r.image);
    }
    assert_eq!(info.shape, [6, 5, 4]);
    assert_eq!(info.voxel_size, [0.5, 0.5, 1.0]);
    assert_eq!(info.cell_count, 2);

    let bytes = std::fs::read(&path).unwrap();
    let truncated = temp_path("truncated.inr");
    std::fs::write(&truncated, &bytes[..bytes.len() - 10]).unwrap();
    let r = load(&truncated, |_| {});
    assert_eq!(r.status, dracostem_status::Truncated, "{}", r.message);
    assert!(r.image.is_null());
}

#[test]
fn memory_limit_applies_to_files_before_reading() {
    let path = temp_path("limited.inr");
    write_test_inr(&path);
    let r = load(&path, |o| unsafe {
        assert_eq!(
            dracostem_options_set_memory_limit(o, 100),
            dracostem_status::Ok
        );
    });
    assert_eq!(r.status, dracostem_status::TooLarge, "{}", r.message);
    assert!(r.image.is_null());
    assert!(r.message.contains("memory limit"), "{}", r.message);
}

#[test]
fn real_image_loads_through_the_c_api() {
    let path = data_dir().join("vplants/tissue_meta_display_stack/segmentation.inr.gz");
    assert!(
        path.exists(),
        "real data missing: {} (set DRACOSTEM_DATA)",
        path.display()
    );
    let r = load(&path, |_| {});
    assert_eq!(r.status, dracostem_status::Ok, "{}", r.message);
    let mut info = dracostem_image_summary::default();
    unsafe {
        assert_eq!(
            dracostem_image_info(r.image, &mut info),
            dracostem_status::Ok
        );
        dracostem_image_free(r.image);
    }
    assert_eq!(info.shape, [100, 100, 100]);
    assert_eq!(info.background, 1);
    assert_eq!(info.cell_count, 253);
    assert!((info.voxel_size[0] - 0.40049).abs() < 1e-5);
}
