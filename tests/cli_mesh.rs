//! `dracostem mesh --demo` and `dracostem quality` on the result: counts, a mesh file that
//! reads back, and a quality object whose counts are the mesh's and whose mean and min are
//! those of its ten scores (the scores themselves are checked against known figures in
//! `cli_quality.rs`, on the cube grid).

mod cli_common;
mod random_volumes;

use cli_common::{SCORE_KEYS, check_mean_and_min, parse, run, run_ok, temp_dir};

#[test]
fn mesh_demo_json_file_and_quality() {
    let dir = temp_dir("mesh-demo");
    let ply = dir.join("demo.ply");
    let ply_s = ply.to_str().unwrap();
    let report = dir.join("report");
    let json = parse(&run_ok(&[
        "mesh",
        "--demo",
        "-o",
        ply_s,
        "--method",
        "voronoi",
        "--json",
        "--report",
        report.to_str().unwrap(),
    ]));
    let triangles = json.get("triangles").num() as usize;
    let cells = json.get("cells").num() as usize;
    assert!(triangles > 100 && cells > 10, "{json:?}");
    assert!(cells <= json.get("image_cells").num() as usize);
    for step in [
        "load",
        "analysis",
        "delaunay",
        "carve",
        "dual",
        "triangulate",
        "write",
    ] {
        assert!(json.get("seconds").has(step), "{step}");
    }
    let mesh = dracostem::io::ply::read_ply(&ply).unwrap();
    assert_eq!(mesh.triangles.len(), triangles);
    dracostem::mesh::invariants::check(&mesh).unwrap();
    for file in ["quality.txt", "quality.json", "quality.svg"] {
        assert!(report.join(file).exists(), "{file}");
    }

    // Quality of the written mesh against the demo image written by synth (same tissue).
    let tif = dir.join("demo.tif");
    run_ok(&["synth", "--seed", "1", "-o", tif.to_str().unwrap()]);
    let q = parse(&run_ok(&[
        "quality",
        ply_s,
        tif.to_str().unwrap(),
        "--json",
    ]));
    for key in SCORE_KEYS {
        assert!(q.has(key), "{key}");
    }
    assert_eq!(q.get("triangles").num() as usize, triangles);
    assert_eq!(q.get("cells").num() as usize, cells);
    check_mean_and_min(&q);
}

#[test]
fn mesh_refuses_unknown_extension_and_method() {
    let dir = temp_dir("mesh-bad");
    let out = run(&["mesh", "--demo", "-o", dir.join("x.stl").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.stl"));
    let out = run(&[
        "mesh",
        "--demo",
        "-o",
        dir.join("x.ply").to_str().unwrap(),
        "--method",
        "magic",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.join("x.ply").exists());
}

#[test]
fn mesh_defaults_to_draco_stem() {
    let dir = temp_dir("mesh-default-method");
    let ply = dir.join("demo.ply");
    let json = parse(&run_ok(&[
        "mesh",
        "--demo",
        "-o",
        ply.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(
        json.get("method"),
        &cli_common::Json::Str("draco-stem".into())
    );
    assert!(json.get("seconds").get("optimize").num() > 0.0);
    assert!(json.get("seconds").get("stem_optimize").num() > 0.0);
    assert!(json.get("seconds").get("stem_remesh").num() > 0.0);
    let per_cell = json.get("triangles_per_cell").num();
    assert!(
        (60.0..=150.0).contains(&per_cell),
        "{per_cell} triangles per cell"
    );
    // Embedded: no crossing walls after STEM on the demo.
    assert_eq!(json.get("crossing_triangle_pairs").num(), 0.0);
    // DRACO-Star alone, with the reference's placement: some crossings.
    let reference = parse(&run_ok(&[
        "mesh",
        "--demo",
        "--method",
        "draco",
        "-o",
        ply.to_str().unwrap(),
        "--no-untangle",
        "--json",
    ]));
    assert!(reference.get("crossing_triangle_pairs").num() > 0.0);
}

#[test]
fn mesh_layers_meshes_only_the_outer_layers() {
    let dir = temp_dir("mesh-layers");
    let ply = dir.join("layers.ply");
    let json = parse(&run_ok(&[
        "mesh",
        "--demo",
        "--method",
        "layers",
        "-o",
        ply.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(json.get("method"), &cli_common::Json::Str("layers".into()));
    let cells = json.get("cells").num();
    assert!(cells >= 10.0, "{json:?}");
    assert!(
        cells < json.get("image_cells").num(),
        "inner cells are not meshed"
    );
    let mesh = dracostem::io::ply::read_ply(&ply).unwrap();
    dracostem::mesh::invariants::check(&mesh).unwrap();
}

/// The string (panics otherwise).
fn text(json: &cli_common::Json) -> &str {
    match json {
        cli_common::Json::Str(s) => s,
        other => panic!("not a string: {other:?}"),
    }
}

#[test]
fn mesh_json_says_an_epidermis_only_image_is_a_sheet_with_every_cell() {
    use dracostem::image::derive::epidermis_only;
    use dracostem::image::synth::{SynthParams, dome_tissue};
    let dir = temp_dir("mesh-epidermis");
    let params = SynthParams {
        l1_thickness: 0.6 * SynthParams::default().cell_size,
        base_z: 0.0,
        ..SynthParams::default()
    };
    let image = dir.join("epidermis.inr");
    let volume = epidermis_only(&dome_tissue(&params).unwrap().volume);
    dracostem::image::inr::write_inr(&volume, &image).unwrap();
    for method in ["draco", "layers"] {
        let ply = dir.join(format!("{method}.ply"));
        let json = parse(&run_ok(&[
            "mesh",
            image.to_str().unwrap(),
            "-o",
            ply.to_str().unwrap(),
            "--method",
            method,
            "--json",
        ]));
        assert_eq!(text(json.get("reconstruction")), "sheet", "{method}");
        assert_eq!(json.get("cells").num(), json.get("image_cells").num());
        assert!(json.get("image_cells").num() >= 30.0);
        assert!(json.get("unmeshed_cells").arr().is_empty());
    }
}

#[test]
fn mesh_json_reports_every_patch_cell_meshed() {
    let dir = temp_dir("mesh-patch");
    let image = cli_common::data_dir().join("derived/sample_patch_label.inr.gz");
    let json = parse(&run_ok(&[
        "mesh",
        image.to_str().unwrap(),
        "--method",
        "draco",
        "-o",
        dir.join("patch.ply").to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(text(json.get("reconstruction")), "volume");
    let unmeshed = json.get("unmeshed_cells").arr();
    assert_eq!(json.get("image_cells").num() as usize, 105);
    // Every cell, the two without an image corner inside the box anchored by box corners.
    assert_eq!(json.get("cells").num() as usize, 105);
    assert!(unmeshed.is_empty(), "{unmeshed:?}");
}

#[test]
fn mesh_untangles_the_unet_patch() {
    // The 3D U-Net patch: DRACO-Star's reconstruction of this tiled crop is tangled (191
    // pairs); STEM untangles it (the relaxation with freed corners), and also with the
    // reference's dual placement (--no-untangle), whose tangle is worse.
    let dir = temp_dir("mesh-crossings");
    let image = cli_common::data_dir().join("derived/sample_patch_label.inr.gz");
    let image = image.to_str().unwrap();
    let out = dir.join("patch.ply");
    let out = out.to_str().unwrap();
    for placement in [&[][..], &["--no-untangle"]] {
        let args = [&["mesh", image, "-o", out, "--json"][..], placement].concat();
        let json = parse(&run_ok(&args));
        assert_eq!(json.get("crossing_triangle_pairs").num(), 0.0, "{args:?}");
    }
}

#[test]
fn mesh_refuses_crossing_walls_unless_allowed() {
    // A random tissue of cells a few voxels across (the property test's "voronoi" seed
    // 0): its DRACO-Star mesh is tangled and STEM cannot untangle it.
    let dir = temp_dir("mesh-refused");
    let image = dir.join("voronoi-0.inr");
    dracostem::image::inr::write_inr(&random_volumes::case("voronoi", 0), &image).unwrap();
    let image = image.to_str().unwrap();
    let out = dir.join("tissue.ply");
    let out = out.to_str().unwrap();
    let refused = run(&["mesh", image, "-o", out]);
    assert_eq!(refused.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("intersecting triangle pairs") && stderr.contains("--allow-crossings"),
        "{stderr}"
    );
    assert!(
        !std::path::Path::new(out).exists(),
        "a refused mesh was written"
    );
    let json = parse(&run_ok(&[
        "mesh",
        image,
        "-o",
        out,
        "--allow-crossings",
        "--json",
    ]));
    assert!(json.get("crossing_triangle_pairs").num() > 0.0);
    assert!(std::path::Path::new(out).exists());
}
