//! Every INR / INR.GZ image of the shared data set (see its README.md) loads with the shape,
//! sample width, voxel size and label count stated there.
//!
//! The data directory is `$DRACOSTEM_DATA`, by default `../shared/data` next to the crate;
//! the tests FAIL when it is missing. The two HDF5 files (`plantseg/sample_ovule.h5`,
//! `pytorch-3dunet/sample_patch.h5`) are not a supported input format: their `derived/` INR
//! copies are tested instead.
//!
//! Run: `DRACOSTEM_DATA=/work/shared/data cargo test --test real_data_images`.

mod data_common;

use data_common::data_dir;

use dracostem::image::tiff::{read_tiff, write_tiff};
use dracostem::image::{LabelData, LabelVolume, LoadOptions, load};

/// One row of the README's summary table.
struct Expected {
    file: &'static str,
    shape: [usize; 3],
    bytes_per_sample: usize,
    voxel_size: [f64; 3],
    /// Distinct voxel values in the file.
    labels: usize,
    /// The background label: 1 for the MARS-ALT images; `None` for the files without
    /// background (loaded with background 0 so that label 0 is kept as a value).
    background: Option<u32>,
}

const EXPECTED: &[Expected] = &[
    Expected {
        file: "vplants/tissue_data/p194-t1_imgSeg_SegExp_CellShapeCorr.inr.gz",
        shape: [384, 384, 205],
        bytes_per_sample: 2,
        voxel_size: [0.195312; 3],
        labels: 1092,
        background: Some(1),
    },
    Expected {
        file: "vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz",
        shape: [428, 428, 344],
        bytes_per_sample: 2,
        voxel_size: [0.194704; 3],
        labels: 975,
        background: Some(1),
    },
    Expected {
        file: "vplants/tissueshape_test/segmentation.inr.gz",
        shape: [340, 340, 235],
        bytes_per_sample: 2,
        voxel_size: [0.40049; 3],
        labels: 357,
        background: Some(1),
    },
    Expected {
        file: "vplants/mars_alt_test/seg_2_ok.inr.gz",
        shape: [340, 340, 235],
        bytes_per_sample: 2,
        voxel_size: [0.40049; 3],
        labels: 582,
        background: Some(1),
    },
    Expected {
        file: "vplants/tissue_meta_display_stack/segmentation.inr.gz",
        shape: [100, 100, 100],
        bytes_per_sample: 2,
        voxel_size: [0.40049; 3],
        labels: 254,
        background: Some(1),
    },
    Expected {
        file: "draco_stem/8bit_image.inr.gz",
        shape: [428, 428, 344],
        bytes_per_sample: 1,
        // The header says 1.0 (the true size, 0.194704, was dropped when it was written).
        voxel_size: [1.0; 3],
        labels: 255,
        background: Some(1),
    },
    Expected {
        file: "cgal/liver.inr.gz",
        shape: [438, 353, 165],
        bytes_per_sample: 1,
        voxel_size: [0.617188, 0.617188, 1.33333],
        labels: 5,
        background: Some(0),
    },
    Expected {
        file: "derived/sample_ovule_label.inr.gz",
        shape: [128, 128, 32],
        bytes_per_sample: 2,
        voxel_size: [0.15, 0.15, 0.235],
        labels: 51,
        background: None,
    },
    Expected {
        file: "derived/sample_patch_label.inr.gz",
        shape: [200, 200, 64],
        bytes_per_sample: 2,
        voxel_size: [1.0; 3],
        labels: 107,
        background: None,
    },
];

fn options_for(background: Option<u32>) -> LoadOptions {
    LoadOptions {
        background: background.unwrap_or(0),
        ..LoadOptions::default()
    }
}

fn load_expected(e: &Expected) -> LabelVolume {
    let path = data_dir().join(e.file);
    load(&path, &options_for(e.background))
        .unwrap_or_else(|err| panic!("{}: {err} ({:?})", e.file, err.kind))
}

fn check(e: &Expected, v: &LabelVolume) {
    assert_eq!(v.shape(), e.shape, "{}", e.file);
    assert_eq!(
        v.data().bytes_per_sample(),
        e.bytes_per_sample,
        "{}",
        e.file
    );
    for (got, want) in v.voxel_size().iter().zip(e.voxel_size) {
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "{}: voxel size {:?}",
            e.file,
            v.voxel_size()
        );
    }
    let labels = v.distinct_labels();
    assert_eq!(labels.len(), e.labels, "{}: distinct labels", e.file);
    if let Some(bg) = e.background {
        assert!(labels.contains(&bg), "{}: background {bg} absent", e.file);
        assert_eq!(v.cell_count(), e.labels - 1, "{}: cells", e.file);
    }
}

fn count_of(v: &LabelVolume, label: u32) -> usize {
    (0..v.len()).filter(|&i| v.data().get(i) == label).count()
}

#[test]
fn small_and_mid_size_images_match_the_readme() {
    for e in EXPECTED
        .iter()
        .filter(|e| !e.file.starts_with("vplants/tissue_data"))
    {
        check(e, &load_expected(e));
    }
}

#[test]
fn full_meristems_match_the_readme_with_their_background_volume() {
    for (e, background_voxels) in EXPECTED[..2].iter().zip([7_995_525usize, 32_121_572]) {
        let v = load_expected(e);
        check(e, &v);
        assert_eq!(count_of(&v, 1), background_voxels, "{}", e.file);
    }
}

#[test]
fn liver_value_histogram_matches_the_readme() {
    let e = EXPECTED
        .iter()
        .find(|e| e.file == "cgal/liver.inr.gz")
        .unwrap();
    let v = load_expected(e);
    let LabelData::U8(samples) = v.data() else {
        panic!("liver is 8-bit");
    };
    let mut histogram = [0usize; 256];
    samples.iter().for_each(|&s| histogram[s as usize] += 1);
    for (value, count) in [
        (0, 22_019_024),
        (84, 2),
        (85, 17_702),
        (127, 314_086),
        (255, 3_160_496),
    ] {
        assert_eq!(histogram[value], count, "liver value {value}");
    }
}

#[test]
fn cgal_junction_cases_have_the_stated_voxels() {
    // Values in (z, y, x) nesting, i.e. in file order (x fastest).
    let cases: [(&str, [u8; 8]); 4] = [
        ("cgal/420.inr", [4, 4, 4, 4, 2, 2, 0, 0]),
        ("cgal/12323.inr", [0, 0, 0, 1, 2, 3, 2, 3]),
        ("cgal/40420.inr", [4, 0, 4, 4, 2, 2, 0, 0]),
        ("cgal/20012323.inr", [2, 0, 0, 1, 2, 3, 2, 3]),
    ];
    for (file, voxels) in cases {
        let path = data_dir().join(file);
        let raw = load(&path, &options_for(Some(0))).unwrap();
        assert_eq!(raw.shape(), [2, 2, 2], "{file}");
        assert_eq!(raw.voxel_size(), [100.0; 3], "{file}");
        assert_eq!(raw.data(), &LabelData::U8(voxels.to_vec()), "{file}");
        // With the default background 1, label 0 merges into it.
        let merged = load(&path, &LoadOptions::default()).unwrap();
        let expected: Vec<u8> = voxels.iter().map(|&x| if x == 0 { 1 } else { x }).collect();
        assert_eq!(merged.data(), &LabelData::U8(expected), "{file}");
    }
}

#[test]
fn crop_equals_the_corresponding_block_of_seg_2_ok() {
    let crop = load_expected(&EXPECTED[4]);
    let full = load_expected(&EXPECTED[3]);
    for k in 0..100 {
        for j in 0..100 {
            for i in 0..100 {
                assert_eq!(crop.label(i, j, k), full.label(i + 100, j + 100, k));
            }
        }
    }
}

#[test]
fn a_real_image_survives_a_tiff_round_trip() {
    let v = load_expected(&EXPECTED[4]);
    let path = std::env::temp_dir().join(format!("dracostem-real-{}.tif", std::process::id()));
    write_tiff(&v, &path).unwrap();
    let back = read_tiff(&path, &LoadOptions::default());
    let _ = std::fs::remove_file(&path);
    let back = back.unwrap();
    assert_eq!(back.data(), v.data());
    assert_eq!(back.shape(), v.shape());
    for (a, b) in back.voxel_size().iter().zip(v.voxel_size()) {
        assert!((a - b).abs() < 1e-9 * b);
    }
}
