//! `dracostem synth` + `dracostem info --json` on a generated tissue and on a real image.

mod cli_common;

use cli_common::{cube_grid_files, data_dir, parse, run_ok, temp_dir};

#[test]
fn synth_then_info_json_agree() {
    let dir = temp_dir("synth-info");
    let tif = dir.join("tissue.tif");
    let tif_s = tif.to_str().unwrap();
    let synth = run_ok(&["synth", "--seed", "3", "-o", tif_s]);
    let cells: u64 = synth
        .split(", ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("synth summary: {synth}"));
    assert!(cells > 10, "{synth}");

    let xyz = dir.join("barycenters.xyz");
    let json = parse(&run_ok(&[
        "info",
        tif_s,
        "--json",
        "--barycenters",
        xyz.to_str().unwrap(),
    ]));
    assert_eq!(json.get("shape").u64s(), vec![64, 64, 48]);
    assert_eq!(json.get("voxel_size").arr().len(), 3);
    assert_eq!(json.get("background").num(), 1.0);
    assert_eq!(json.get("cells").num() as u64, cells);
    let all = json.get("adjacent_pairs").arr();
    let cell_pairs = json.get("cell_pairs").arr();
    assert!(!cell_pairs.is_empty());
    // Background pairs are in adjacent_pairs only; every cell pair is also an adjacent pair.
    assert!(all.iter().any(|p| p.u64s().contains(&1)));
    assert!(cell_pairs.iter().all(|p| !p.u64s().contains(&1)));
    assert_eq!(
        all.len() - cell_pairs.len(),
        all.iter().filter(|p| p.u64s().contains(&1)).count()
    );
    for p in all {
        let p = p.u64s();
        assert!(p.len() == 2 && p[0] < p[1]);
    }
    let corners = json.get("corners").arr();
    assert!(!corners.is_empty());
    assert!(corners.iter().all(|c| c.u64s().len() == 4));
    let seconds = json.get("seconds");
    assert!(seconds.has("load") && seconds.has("analysis"));

    let lines: Vec<String> = std::fs::read_to_string(&xyz)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(str::to_string)
        .collect();
    assert_eq!(lines.len() as u64, cells);
    assert!(lines.iter().all(|l| l.split_whitespace().count() == 3));
}

#[test]
fn info_json_of_the_cube_grid_counts_its_pairs() {
    let dir = temp_dir("info-cubes");
    let (_, tif) = cube_grid_files(&dir);
    let json = parse(&run_ok(&["info", tif.to_str().unwrap(), "--json"]));
    assert_eq!(json.get("shape").u64s(), vec![19, 19, 19]);
    assert_eq!(json.get("cells").num(), 27.0);
    // 3×3×3 cubes: 2·3·3 face-adjacent pairs across each of the 3 axes; every cube but
    // the centre one touches the exterior.
    assert_eq!(json.get("cell_pairs").arr().len(), 54);
    assert_eq!(json.get("adjacent_pairs").arr().len(), 54 + 26);
}

#[test]
fn info_text_on_the_demo() {
    let text = run_ok(&["info", "--demo"]);
    for field in [
        "dimensions",
        "voxel size",
        "cells",
        "adjacent pairs",
        "corners",
        "time",
    ] {
        assert!(text.contains(field), "{text}");
    }
}

#[test]
fn info_json_on_a_real_image() {
    let path = data_dir().join("vplants/tissue_meta_display_stack/segmentation.inr.gz");
    assert!(
        path.exists(),
        "real data missing: {} (set DRACOSTEM_DATA)",
        path.display()
    );
    let json = parse(&run_ok(&["info", path.to_str().unwrap(), "--json"]));
    assert_eq!(json.get("shape").u64s(), vec![100, 100, 100]);
    assert_eq!(json.get("cells").num(), 253.0);
    assert!((json.get("voxel_size").arr()[0].num() - 0.40049).abs() < 1e-5);
}
