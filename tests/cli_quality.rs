//! `dracostem quality MESH [MESH...] IMAGE`: the known scores of the cube-grid tissue's
//! exact mesh; on meshes written by `dracostem mesh --demo`, JSON objects (one mesh) and
//! arrays (several) whose counts are the meshes', DRACO's measured adjacency gain over
//! Voronoi, the table and the report files with one spider polygon per mesh;
//! `mesh --triangulation star|cdt`.

mod cli_common;

use cli_common::{
    Json, SCORE_KEYS, check_mean_and_min, cube_grid_files, cube_grid_scores, parse, run, run_ok,
    temp_dir,
};
use std::path::{Path, PathBuf};

/// The keys every quality object has besides the scores and "mesh".
const COUNT_KEYS: [&str; 3] = ["triangles", "cells", "seconds"];

/// The least cell 2-adjacency gain of DRACO-Star over Voronoi-Star on the demo tissue
/// (seed 1): measured 0.054 (0.926 → 0.980) when this check was written. A DRACO step that
/// does not optimize (the Voronoi complex dualized again) gains 0.
const DRACO_ADJACENCY_GAIN: f64 = 0.04;

/// Writes the demo image and its Voronoi-Star and DRACO-Star meshes into `dir`; returns
/// (image, voronoi mesh, draco mesh, their `mesh --json` summaries).
fn demo_files(dir: &Path) -> (PathBuf, PathBuf, PathBuf, Json, Json) {
    let image = dir.join("demo.tif");
    run_ok(&["synth", "--seed", "1", "-o", image.to_str().unwrap()]);
    let mut summaries = Vec::new();
    let mut paths = Vec::new();
    for method in ["voronoi", "draco"] {
        let path = dir.join(format!("{method}.ply"));
        let out = run_ok(&[
            "mesh",
            "--demo",
            "--method",
            method,
            "-o",
            path.to_str().unwrap(),
            "--json",
        ]);
        summaries.push(parse(&out));
        paths.push(path);
    }
    let draco = summaries.pop().unwrap();
    let voronoi = summaries.pop().unwrap();
    let d = paths.pop().unwrap();
    let v = paths.pop().unwrap();
    (image, v, d, voronoi, draco)
}

/// Every key present, the counts those of the mesh, mean and min those of the ten scores.
fn check_scores(q: &Json, summary: &Json) {
    for key in SCORE_KEYS.iter().chain(&COUNT_KEYS) {
        assert!(q.has(key), "missing {key}");
    }
    check_mean_and_min(q);
    assert_eq!(q.get("triangles").num(), summary.get("triangles").num());
    assert_eq!(q.get("cells").num(), summary.get("cells").num());
}

#[test]
fn quality_of_the_cube_grid_gives_its_known_scores() {
    let dir = temp_dir("quality-cubes");
    let (ply, tif) = cube_grid_files(&dir);
    let q = parse(&run_ok(&[
        "quality",
        ply.to_str().unwrap(),
        tif.to_str().unwrap(),
        "--json",
    ]));
    for (key, expected) in cube_grid_scores() {
        let v = q.get(key).num();
        assert!(
            (v - expected).abs() < 1e-9,
            "{key} = {v}, expected {expected}"
        );
    }
    check_mean_and_min(&q);
    assert_eq!(q.get("triangles").num(), 432.0);
    assert_eq!(q.get("cells").num(), 27.0);
}

#[test]
fn quality_of_two_meshes_json_table_and_report() {
    let dir = temp_dir("quality-two");
    let (image, v, d, v_summary, d_summary) = demo_files(&dir);
    let (image, v, d) = (
        image.to_str().unwrap(),
        v.to_str().unwrap(),
        d.to_str().unwrap(),
    );
    let report = dir.join("report");
    let out = run_ok(&[
        "quality",
        v,
        d,
        image,
        "--json",
        "--report",
        report.to_str().unwrap(),
    ]);
    let json = parse(&out);
    let items = json.arr();
    assert_eq!(items.len(), 2);
    assert_eq!(items[0].get("mesh"), &Json::Str("voronoi.ply".into()));
    assert_eq!(items[1].get("mesh"), &Json::Str("draco.ply".into()));
    check_scores(&items[0], &v_summary);
    check_scores(&items[1], &d_summary);
    // The DRACO mesh is optimized against the image adjacencies.
    let adjacency = |q: &Json| q.get("cell_2_adjacency").num();
    let gain = adjacency(&items[1]) - adjacency(&items[0]);
    assert!(
        gain >= DRACO_ADJACENCY_GAIN,
        "DRACO gains {gain} over Voronoi"
    );

    // The report: the same JSON, a table with both columns, a spider plot with one
    // filled polygon per mesh (besides the 5 grid rings and the target ring).
    let saved = parse(&std::fs::read_to_string(report.join("quality.json")).unwrap());
    assert_eq!(saved.arr().len(), 2);
    assert_eq!(
        saved.arr()[1].get("cell_convexity"),
        items[1].get("cell_convexity")
    );
    let table = std::fs::read_to_string(report.join("quality.txt")).unwrap();
    let header = table.lines().next().unwrap();
    assert!(header.contains("voronoi.ply") && header.contains("draco.ply"));
    let svg = std::fs::read_to_string(report.join("quality.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<polygon").count(), 6 + 2);
    assert_eq!(svg.matches("fill-opacity=\"0.12\"").count(), 2);
    assert!(svg.contains("voronoi.ply") && svg.contains("draco.ply"));

    // Without --json: the table on stdout, no line padded at its end.
    let text = run_ok(&["quality", v, d, image]);
    assert!(text.contains("voronoi.ply") && text.contains("draco.ply"));
    assert!(text.contains("Cell 4-adjacency"));
    assert!(text.lines().all(|l| l == l.trim_end()));
}

#[test]
fn quality_of_one_mesh_is_one_object_and_report_writes_three_files() {
    let dir = temp_dir("quality-one");
    let (image, v, _, v_summary, _) = demo_files(&dir);
    let report = dir.join("one");
    let q = parse(&run_ok(&[
        "quality",
        v.to_str().unwrap(),
        image.to_str().unwrap(),
        "--json",
        "--report",
        report.to_str().unwrap(),
    ]));
    assert_eq!(q.get("mesh"), &Json::Str("voronoi.ply".into()));
    check_scores(&q, &v_summary);
    for file in ["quality.txt", "quality.json", "quality.svg"] {
        let len = std::fs::metadata(report.join(file)).unwrap().len();
        assert!(len > 100, "{file}: {len} bytes");
    }
    let saved = parse(&std::fs::read_to_string(report.join("quality.json")).unwrap());
    assert_eq!(saved.get("mean"), q.get("mean"));
    let svg = std::fs::read_to_string(report.join("quality.svg")).unwrap();
    assert_eq!(svg.matches("fill-opacity=\"0.12\"").count(), 1);
}

#[test]
fn quality_usage_and_file_errors() {
    let dir = temp_dir("quality-bad");
    let (image, v, _, _, _) = demo_files(&dir);
    let out = run(&["quality", image.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("<MESH.ply>... <IMAGE>"));
    let missing = dir.join("missing.ply");
    let out = run(&[
        "quality",
        v.to_str().unwrap(),
        missing.to_str().unwrap(),
        image.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "no partial JSON");
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.ply"));
}

#[test]
fn mesh_triangulation_star_and_cdt() {
    let dir = temp_dir("mesh-triangulation");
    let mut summaries = Vec::new();
    for kind in ["star", "cdt"] {
        let path = dir.join(format!("{kind}.ply"));
        let s = parse(&run_ok(&[
            "mesh",
            "--demo",
            "--method",
            "voronoi",
            "--triangulation",
            kind,
            "-o",
            path.to_str().unwrap(),
            "--json",
        ]));
        assert_eq!(s.get("triangulation"), &Json::Str(kind.into()));
        let mesh = dracostem::io::ply::read_ply(&path).unwrap();
        dracostem::mesh::invariants::check(&mesh).unwrap();
        assert_eq!(mesh.triangles.len() as f64, s.get("triangles").num());
        summaries.push(s);
    }
    // Same walls and corners. On the Voronoi-Star demo every wall is one convex polygon: star adds its centre
    // vertex and n triangles for n sides, CDT no vertex (only the corners) and n − 2.
    let (star, cdt) = (&summaries[0], &summaries[1]);
    assert_eq!(star.get("walls"), cdt.get("walls"));
    assert_eq!(star.get("corners"), cdt.get("corners"));
    let walls = star.get("walls").num();
    assert_eq!(cdt.get("vertices").num(), cdt.get("corners").num());
    assert_eq!(
        star.get("vertices").num(),
        cdt.get("vertices").num() + walls
    );
    assert_eq!(
        star.get("triangles").num(),
        cdt.get("triangles").num() + 2.0 * walls
    );
    let out = run(&[
        "mesh",
        "--demo",
        "--triangulation",
        "quads",
        "-o",
        dir.join("x.ply").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("quads"));
}
