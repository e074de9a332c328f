//! Helpers of the CLI tests: run the built `dracostem` binary, temporary paths, and a
//! minimal JSON parser for the `--json` outputs.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `dracostem args...`.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dracostem"))
        .args(args)
        .output()
        .expect("the dracostem binary runs")
}

/// Stdout of a successful run (panics with stderr otherwise).
pub fn run_ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "dracostem {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The keys of the scores (each in [0, 1]) of a `dracostem quality --json` object: the ten
/// estimators, the two extra ones, and the mean and min over the ten.
pub const SCORE_KEYS: [&str; 14] = [
    "cell_convexity",
    "epidermis_cell_angle",
    "cell_cliques",
    "image_accuracy",
    "vertex_distance",
    "cell_2_adjacency",
    "triangle_area_deviation",
    "triangle_eccentricity",
    "vertex_valence",
    "mesh_complexity",
    "cell_volume_error",
    "cell_4_adjacency",
    "mean",
    "min",
];

/// A fresh temporary directory for one test.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dracostem-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shared real-data directory.
pub fn data_dir() -> PathBuf {
    std::env::var_os("DRACOSTEM_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data")))
}

/// The cube-grid tissue of the quality known-answer tests (`src/quality/tests.rs`): 3×3×3
/// cubes of 2 µm (labels 2–28, exterior 1) whose walls sit at 1.75 + 2i µm between the
/// centres of 0.5 µm voxels, in a 19³ image. Writes its exact block mesh (`cubes.ply`) and
/// its image (`cubes.tif`) into `dir` and returns their paths.
pub fn cube_grid_files(dir: &std::path::Path) -> (PathBuf, PathBuf) {
    use dracostem::quality::blocks::{Blocks, block_image, block_mesh};
    let blocks = Blocks::grid([3, 3, 3], 1.75, 2.0);
    let (ply, tif) = (dir.join("cubes.ply"), dir.join("cubes.tif"));
    dracostem::io::write(&block_mesh(&blocks), &ply, dracostem::io::Format::Ply).unwrap();
    dracostem::image::tiff::write_tiff(&block_image(&blocks, [19, 19, 19], 0.5), &tif).unwrap();
    (ply, tif)
}

/// The known scores of the cube grid's exact mesh against its image (derived in
/// `src/quality/tests.rs`, `cube_grid_*_match_the_analytic_values`): convex cells, every
/// corner a clique, 90° surface angles penalised 1 − e^{−(10/20)²}, equal right isosceles
/// triangles, 108 face centres of valence 4 among 116 target-6 vertices, 24 triangles per
/// cell, the walls exactly on the image's voxel faces (exact voxel overlap and volumes).
/// The three corner-based scores (vertex distance, cell 2- and 4-adjacency) are left out:
/// they depend on which 2×2×2 voxel cubes the image analysis reports as corners, which the
/// exact mesh's corners need not match (vertex distance 0.26 measured here: image corners
/// about 1.7 µm from the nearest mesh corner on average, as if at the inner lattice points).
pub fn cube_grid_scores() -> Vec<(&'static str, f64)> {
    let sines = 1.0 + 2f64.sqrt();
    let eccentricity = 1.0 - 2.0 * (1.0 - 2.0 * sines / (3.0 * 3f64.sqrt()));
    vec![
        ("cell_convexity", 1.0),
        ("epidermis_cell_angle", (-0.25f64).exp()),
        ("cell_cliques", 0.0),
        ("image_accuracy", 1.0),
        ("triangle_area_deviation", 1.0),
        ("triangle_eccentricity", eccentricity),
        ("vertex_valence", 1.0 - (108.0 * 2.0 / 116.0) / 6.0),
        ("mesh_complexity", 1.0),
        ("cell_volume_error", 1.0),
    ]
}

/// Checks the "mean" and "min" of a quality object against the ten paper estimators
/// (the first ten of [`SCORE_KEYS`]) recomputed here.
pub fn check_mean_and_min(q: &Json) {
    let ten: Vec<f64> = SCORE_KEYS[..10].iter().map(|k| q.get(k).num()).collect();
    let mean = ten.iter().sum::<f64>() / 10.0;
    let min = ten.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((q.get("mean").num() - mean).abs() < 1e-9, "mean of {ten:?}");
    assert_eq!(q.get("min").num(), min, "min of {ten:?}");
}

/// A parsed JSON value.
#[derive(Debug, Clone, PartialEq)]
pub enum Json {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    Obj(BTreeMap<String, Json>),
}

impl Json {
    /// Member `key` of an object (panics when absent).
    pub fn get(&self, key: &str) -> &Json {
        match self {
            Json::Obj(m) => m
                .get(key)
                .unwrap_or_else(|| panic!("no key {key:?} in {m:?}")),
            other => panic!("not an object: {other:?}"),
        }
    }

    /// Whether an object has `key`.
    pub fn has(&self, key: &str) -> bool {
        matches!(self, Json::Obj(m) if m.contains_key(key))
    }

    /// The number (panics otherwise).
    pub fn num(&self) -> f64 {
        match self {
            Json::Num(v) => *v,
            other => panic!("not a number: {other:?}"),
        }
    }

    /// The array (panics otherwise).
    pub fn arr(&self) -> &[Json] {
        match self {
            Json::Arr(v) => v,
            other => panic!("not an array: {other:?}"),
        }
    }

    /// An array of numbers as u64.
    pub fn u64s(&self) -> Vec<u64> {
        self.arr().iter().map(|v| v.num() as u64).collect()
    }
}

/// Parses one JSON document (panics on malformed input or trailing text).
pub fn parse(text: &str) -> Json {
    let bytes = text.trim().as_bytes();
    let mut pos = 0;
    let value = value(bytes, &mut pos);
    assert_eq!(pos, bytes.len(), "trailing text after JSON: {text}");
    value
}

fn skip_ws(b: &[u8], pos: &mut usize) {
    while *pos < b.len() && b[*pos].is_ascii_whitespace() {
        *pos += 1;
    }
}

fn value(b: &[u8], pos: &mut usize) -> Json {
    skip_ws(b, pos);
    match b[*pos] {
        b'{' => {
            *pos += 1;
            let mut m = BTreeMap::new();
            skip_ws(b, pos);
            if b[*pos] == b'}' {
                *pos += 1;
            } else {
                loop {
                    skip_ws(b, pos);
                    let Json::Str(k) = value(b, pos) else {
                        panic!("object key is not a string")
                    };
                    skip_ws(b, pos);
                    assert_eq!(b[*pos], b':');
                    *pos += 1;
                    let v = value(b, pos);
                    assert!(m.insert(k.clone(), v).is_none(), "duplicate key {k}");
                    skip_ws(b, pos);
                    *pos += 1;
                    if b[*pos - 1] == b'}' {
                        break;
                    }
                    assert_eq!(b[*pos - 1], b',');
                }
            }
            Json::Obj(m)
        }
        b'[' => {
            *pos += 1;
            let mut items = Vec::new();
            skip_ws(b, pos);
            if b[*pos] == b']' {
                *pos += 1;
            } else {
                loop {
                    items.push(value(b, pos));
                    skip_ws(b, pos);
                    *pos += 1;
                    if b[*pos - 1] == b']' {
                        break;
                    }
                    assert_eq!(b[*pos - 1], b',');
                }
            }
            Json::Arr(items)
        }
        b'"' => {
            *pos += 1;
            let mut s = String::new();
            while b[*pos] != b'"' {
                if b[*pos] == b'\\' {
                    *pos += 1;
                    s.push(match b[*pos] {
                        b'n' => '\n',
                        b't' => '\t',
                        b'r' => '\r',
                        c => c as char,
                    });
                    *pos += 1;
                } else {
                    let rest = std::str::from_utf8(&b[*pos..]).unwrap();
                    let c = rest.chars().next().unwrap();
                    s.push(c);
                    *pos += c.len_utf8();
                }
            }
            *pos += 1;
            Json::Str(s)
        }
        b't' if b[*pos..].starts_with(b"true") => {
            *pos += 4;
            Json::Bool(true)
        }
        b'f' if b[*pos..].starts_with(b"false") => {
            *pos += 5;
            Json::Bool(false)
        }
        b'n' if b[*pos..].starts_with(b"null") => {
            *pos += 4;
            Json::Null
        }
        _ => {
            let start = *pos;
            while *pos < b.len()
                && matches!(b[*pos], b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E')
            {
                *pos += 1;
            }
            let text = std::str::from_utf8(&b[start..*pos]).unwrap();
            Json::Num(
                text.parse()
                    .unwrap_or_else(|_| panic!("bad number {text:?}")),
            )
        }
    }
}
