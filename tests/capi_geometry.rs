//! C API geometric properties of a mesh (issue "Quality" §4), through the exported
//! functions only: per-cell volumes, areas, barycenters and neighbour counts and per-wall
//! label pairs, areas, normals and centres on a box tissue with exact answers; outer-surface
//! curvature on spheres (≈ 1/R); cache invalidation by `dracostem_mesh_orient`; user cell
//! values carried by the VTU and PLY writers.

mod capi_common;

use capi_common::c_mesh;
use dracostem::capi::mesh::*;
use dracostem::capi::status::*;
use dracostem::mesh::TissueMesh;
use dracostem::quality::blocks::{Blocks, block_mesh};
use std::collections::HashMap;
use std::ffi::CString;
use std::ptr;

/// Block boundaries of the 3 × 2 × 1 box tissue (µm): unequal sizes so that every cell
/// has its own volume, area and barycenter.
const X: [f64; 4] = [0.0, 1.0, 3.0, 6.0];
const Y: [f64; 3] = [0.0, 2.0, 3.0];
const Z: [f64; 2] = [0.0, 4.0];

fn box_blocks() -> Blocks {
    let mut b = Blocks::grid([3, 2, 1], 0.0, 1.0);
    b.edges = [X.to_vec(), Y.to_vec(), Z.to_vec()];
    b
}

/// Label of block (i, j) of the box tissue (`Blocks::grid` numbering).
fn label(i: usize, j: usize) -> u32 {
    (i + 3 * j) as u32 + 2
}

fn cell_labels(mesh: *const dracostem_mesh) -> Vec<u32> {
    let (mut labels, mut n) = (ptr::null(), 0usize);
    assert_eq!(
        unsafe { dracostem_mesh_cell_labels(mesh, &mut labels, &mut n) },
        dracostem_status::Ok
    );
    unsafe { std::slice::from_raw_parts(labels, n) }.to_vec()
}

/// Per-cell arrays copied out of the borrowed views.
struct Cells {
    volumes: Vec<f64>,
    areas: Vec<f64>,
    barycenters: Vec<f64>,
    neighbors: Vec<u32>,
}

fn cell_geometry(mesh: *const dracostem_mesh) -> Cells {
    let (mut v, mut a, mut b, mut nb, mut n) =
        (ptr::null(), ptr::null(), ptr::null(), ptr::null(), 0usize);
    let status =
        unsafe { dracostem_mesh_cell_geometry(mesh, &mut v, &mut a, &mut b, &mut nb, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    unsafe {
        Cells {
            volumes: std::slice::from_raw_parts(v, n).to_vec(),
            areas: std::slice::from_raw_parts(a, n).to_vec(),
            barycenters: std::slice::from_raw_parts(b, 3 * n).to_vec(),
            neighbors: std::slice::from_raw_parts(nb, n).to_vec(),
        }
    }
}

/// Per-wall values keyed by label pair.
type Walls = HashMap<[u32; 2], (f64, [f64; 3], [f64; 3])>;

fn wall_geometry(mesh: *const dracostem_mesh) -> Walls {
    let (mut l, mut a, mut nr, mut c, mut n) =
        (ptr::null(), ptr::null(), ptr::null(), ptr::null(), 0usize);
    let status =
        unsafe { dracostem_mesh_wall_geometry(mesh, &mut l, &mut a, &mut nr, &mut c, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    let (l, a, nr, c) = unsafe {
        (
            std::slice::from_raw_parts(l, 2 * n),
            std::slice::from_raw_parts(a, n),
            std::slice::from_raw_parts(nr, 3 * n),
            std::slice::from_raw_parts(c, 3 * n),
        )
    };
    let mut walls = Walls::new();
    for w in 0..n {
        let v3 = |s: &[f64]| [s[3 * w], s[3 * w + 1], s[3 * w + 2]];
        let previous = walls.insert([l[2 * w], l[2 * w + 1]], (a[w], v3(nr), v3(c)));
        assert!(
            previous.is_none(),
            "wall {:?} listed twice",
            &l[2 * w..2 * w + 2]
        );
    }
    walls
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

fn close3(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| close(a[k], b[k]))
}

#[test]
fn box_tissue_cells_have_exact_volumes_areas_barycenters_and_neighbours() {
    let mesh = c_mesh(&block_mesh(&box_blocks()));
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    let labels = cell_labels(mesh);
    assert_eq!(labels, (2..8).collect::<Vec<u32>>());
    let cells = cell_geometry(mesh);
    let dz = Z[1] - Z[0];
    for j in 0..2 {
        for i in 0..3 {
            let c = labels.iter().position(|&l| l == label(i, j)).unwrap();
            let (dx, dy) = (X[i + 1] - X[i], Y[j + 1] - Y[j]);
            assert!(close(cells.volumes[c], dx * dy * dz), "cell {c} volume");
            let area = 2.0 * (dx * dy + dy * dz + dx * dz);
            assert!(close(cells.areas[c], area), "cell {c} area");
            let centre = [(X[i] + X[i + 1]) / 2.0, (Y[j] + Y[j + 1]) / 2.0, dz / 2.0];
            assert!(close3(
                cells.barycenters[3 * c..3 * c + 3].try_into().unwrap(),
                centre
            ));
            // Neighbours across x (1 or 2) plus the one across y.
            let expected = if i == 1 { 3 } else { 2 };
            assert_eq!(cells.neighbors[c], expected, "cell {}", label(i, j));
        }
    }
    unsafe { dracostem_mesh_free(mesh) };
}

#[test]
fn box_tissue_walls_have_exact_pairs_areas_normals_and_centres() {
    let mesh = c_mesh(&block_mesh(&box_blocks()));
    let walls = wall_geometry(mesh);
    let mut info = dracostem_mesh_summary::default();
    assert_eq!(
        unsafe { dracostem_mesh_info(mesh, &mut info) },
        dracostem_status::Ok
    );
    // 7 cell-cell walls (4 across x, 3 across y) and one outer wall per cell.
    assert_eq!(walls.len() as u64, info.wall_count);
    assert_eq!(walls.len(), 7 + 6);
    let dz = Z[1] - Z[0];
    for j in 0..2 {
        for i in 0..2 {
            let (a, b) = (label(i, j), label(i + 1, j));
            let (area, normal, centre) = walls[&[a, b]];
            assert!(close(area, (Y[j + 1] - Y[j]) * dz));
            assert!(close3(normal, [1.0, 0.0, 0.0]), "{a}|{b} normal {normal:?}");
            let y = (Y[j] + Y[j + 1]) / 2.0;
            assert!(close3(centre, [X[i + 1], y, dz / 2.0]));
        }
    }
    for i in 0..3 {
        let (a, b) = (label(i, 0), label(i, 1));
        let (area, normal, _) = walls[&[a, b]];
        assert!(close(area, (X[i + 1] - X[i]) * dz));
        assert!(close3(normal, [0.0, 1.0, 0.0]), "{a}|{b} normal {normal:?}");
    }
    // The outer wall of the corner cell at the origin: its surface minus its +x and +y
    // faces, so its mean normal points along −(x area + y area).
    let (area, normal, _) = walls[&[label(0, 0), 1]];
    let (ax, ay) = ((Y[1] - Y[0]) * dz, (X[1] - X[0]) * dz);
    assert!(close(
        area,
        2.0 * (ax + ay + (X[1] - X[0]) * (Y[1] - Y[0])) - ax - ay
    ));
    let len = ax.hypot(ay);
    assert!(close3(normal, [-ax / len, -ay / len, 0.0]), "{normal:?}");
    unsafe { dracostem_mesh_free(mesh) };
}

#[test]
fn optional_outputs_null_checks_and_wrong_handles() {
    let mesh = c_mesh(&block_mesh(&box_blocks()));
    unsafe {
        // Only the count and one array wanted.
        let (mut volumes, mut n) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_cell_geometry(
                mesh,
                &mut volumes,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut n
            ),
            dracostem_status::Ok
        );
        assert_eq!(n, 6);
        assert!(!volumes.is_null());
        // The view is cached: the same pointer and values on the next call.
        let (mut second, mut n2) = (ptr::null(), 0usize);
        assert_eq!(
            dracostem_mesh_cell_geometry(
                mesh,
                &mut second,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut n2
            ),
            dracostem_status::Ok
        );
        assert_eq!((second, n2), (volumes, n));
        assert_eq!(
            cell_geometry(mesh).volumes.as_slice(),
            std::slice::from_raw_parts(volumes, n)
        );
        // NULL count: an error and nothing written.
        let mut untouched: *const f64 = ptr::null();
        assert_eq!(
            dracostem_mesh_wall_geometry(
                mesh,
                ptr::null_mut(),
                &mut untouched,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut()
            ),
            dracostem_status::NullArgument
        );
        assert!(untouched.is_null());
        let mut m = 99usize;
        assert_eq!(
            dracostem_mesh_surface_curvature(
                ptr::null(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut m
            ),
            dracostem_status::NullArgument
        );
        assert_eq!(m, 99);
        dracostem_mesh_free(mesh);
        assert_eq!(
            dracostem_mesh_cell_geometry(
                mesh,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut m
            ),
            dracostem_status::InvalidHandle
        );
        assert_eq!(m, 99);
    }
}

#[test]
fn orient_recomputes_the_cached_geometry() {
    // Every triangle reversed: every cell's surface points inward, negative volumes.
    let mut inward = block_mesh(&box_blocks());
    for t in &mut inward.triangles {
        t.swap(1, 2);
    }
    let mesh = c_mesh(&inward);
    let before = cell_geometry(mesh);
    assert!(
        before.volumes.iter().all(|&v| v < 0.0),
        "{:?}",
        before.volumes
    );
    let walls = wall_geometry(mesh);
    assert!(close3(
        walls[&[label(0, 0), label(1, 0)]].1,
        [-1.0, 0.0, 0.0]
    ));
    unsafe {
        assert_eq!(dracostem_mesh_orient(mesh), dracostem_status::Ok);
        assert_eq!(dracostem_mesh_check(mesh), dracostem_status::Ok);
    }
    let after = cell_geometry(mesh);
    for (b, a) in before.volumes.iter().zip(&after.volumes) {
        assert!(close(*a, -*b) && *a > 0.0);
    }
    let walls = wall_geometry(mesh);
    assert!(close3(
        walls[&[label(0, 0), label(1, 0)]].1,
        [1.0, 0.0, 0.0]
    ));
    unsafe { dracostem_mesh_free(mesh) };
}

/// An icosphere (icosahedron subdivided `levels` times) of radius `r` centred at `c`, one
/// cell `cell` against exterior 1, vertex indices starting at `first`.
fn icosphere(r: f64, c: [f64; 3], levels: u32, cell: u32, first: u32) -> TissueMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .to_vec();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let unit = |p: [f64; 3]| {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        p.map(|x| x / n)
    };
    vertices.iter_mut().for_each(|p| *p = unit(*p));
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::new();
        for f in &faces {
            let mut m = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]));
                m[k] = *mid.entry((a, b)).or_insert_with(|| {
                    let (p, q) = (vertices[a as usize], vertices[b as usize]);
                    vertices.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                    vertices.len() as u32 - 1
                });
            }
            next.extend([
                [f[0], m[0], m[2]],
                [f[1], m[1], m[0]],
                [f[2], m[2], m[1]],
                [m[0], m[1], m[2]],
            ]);
        }
        faces = next;
    }
    TissueMesh {
        vertices: vertices
            .iter()
            .map(|p| [0, 1, 2].map(|k| c[k] + r * p[k]))
            .collect(),
        triangle_cells: vec![[cell, 1]; faces.len()],
        triangles: faces.iter().map(|f| f.map(|v| v + first)).collect(),
        exterior: 1,
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[test]
fn two_spheres_have_outer_curvature_one_over_their_radius() {
    // Two disjoint spheres (cells 2 and 3) in one mesh: radius 3 around the origin and
    // radius 1.5 around (10, 0, 0).
    let (r2, r3, c3) = (3.0, 1.5, [10.0, 0.0, 0.0]);
    let small = icosphere(r2, [0.0; 3], 4, 2, 0);
    let first = small.vertices.len() as u32;
    let other = icosphere(r3, c3, 4, 3, first);
    let mut mesh = small.clone();
    mesh.vertices.extend(&other.vertices);
    mesh.triangles.extend(&other.triangles);
    mesh.triangle_cells.extend(&other.triangle_cells);
    let h = c_mesh(&mesh);
    let (mut vertices, mut normals, mut mean, mut gaussian, mut k, mut d, mut n) = (
        ptr::null(),
        ptr::null(),
        ptr::null(),
        ptr::null(),
        ptr::null(),
        ptr::null(),
        0usize,
    );
    let status = unsafe {
        dracostem_mesh_surface_curvature(
            h,
            &mut vertices,
            &mut normals,
            &mut mean,
            &mut gaussian,
            &mut k,
            &mut d,
            &mut n,
        )
    };
    assert_eq!(status, dracostem_status::Ok);
    assert_eq!(
        n,
        mesh.vertices.len(),
        "every vertex is on the outer surface"
    );
    let (vertices, normals, mean, gaussian, k, d) = unsafe {
        (
            std::slice::from_raw_parts(vertices, n),
            std::slice::from_raw_parts(normals, 3 * n),
            std::slice::from_raw_parts(mean, n),
            std::slice::from_raw_parts(gaussian, n),
            std::slice::from_raw_parts(k, 2 * n),
            std::slice::from_raw_parts(d, 6 * n),
        )
    };
    assert!(vertices.windows(2).all(|w| w[0] < w[1]));
    let (mut worst_h, mut worst_k) = (0.0f64, 0.0f64);
    for i in 0..n {
        let v = vertices[i];
        let (r, centre) = if v < first { (r2, [0.0; 3]) } else { (r3, c3) };
        let p = mesh.vertices[v as usize];
        let radial: Vec<f64> = (0..3).map(|a| (p[a] - centre[a]) / r).collect();
        let normal = &normals[3 * i..3 * i + 3];
        assert!(dot(normal, &radial) > 1.0 - 1e-9, "outward normal at {v}");
        worst_h = worst_h.max((mean[i] * r - 1.0).abs());
        worst_k = worst_k.max((gaussian[i] * r * r - 1.0).abs());
        let (k1, k2) = (k[2 * i], k[2 * i + 1]);
        assert!(k1 >= k2 && k2 > 0.0, "convex: positive curvatures at {v}");
        assert!((0.5 * (k1 + k2) - mean[i]).abs() < 1e-12);
        assert!((k1 * k2 - gaussian[i]).abs() < 1e-12);
        let (d1, d2) = (&d[6 * i..6 * i + 3], &d[6 * i + 3..6 * i + 6]);
        for (x, y, want) in [
            (d1, d1, 1.0),
            (d2, d2, 1.0),
            (d1, d2, 0.0),
            (d1, normal, 0.0),
            (d2, normal, 0.0),
        ] {
            assert!((dot(x, y) - want).abs() < 1e-9, "direction frame at {v}");
        }
    }
    assert!(worst_h < 0.02, "mean curvature relative error {worst_h}");
    assert!(
        worst_k < 0.04,
        "Gaussian curvature relative error {worst_k}"
    );
    // The cells themselves: volumes and areas close to the spheres'.
    let cells = cell_geometry(h);
    let pi = std::f64::consts::PI;
    for (c, r) in [(0, r2), (1, r3)] {
        assert!((cells.volumes[c] / (4.0 / 3.0 * pi * r.powi(3)) - 1.0).abs() < 5e-3);
        assert!((cells.areas[c] / (4.0 * pi * r * r) - 1.0).abs() < 5e-3);
        assert_eq!(cells.neighbors[c], 0);
    }
    unsafe { dracostem_mesh_free(h) };
}

#[test]
fn user_cell_values_go_into_vtu_and_ply() {
    let mesh = c_mesh(&block_mesh(&box_blocks()));
    let dir = std::env::temp_dir().join(format!("dracostem-capi-geometry-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The cell volumes from the C API as a user value, cells in label order.
    let labels = cell_labels(mesh);
    let volumes = cell_geometry(mesh).volumes;
    unsafe {
        assert_eq!(
            dracostem_mesh_set_cell_values(
                mesh,
                c"mesh_volume".as_ptr(),
                labels.as_ptr(),
                volumes.as_ptr(),
                labels.len()
            ),
            dracostem_status::Ok
        );
    }
    let vtu = dir.join("box.vtu");
    let ply = dir.join("box.ply");
    for path in [&vtu, &ply] {
        let c_path = CString::new(path.to_str().unwrap()).unwrap();
        assert_eq!(
            unsafe { dracostem_mesh_write(mesh, c_path.as_ptr(), 0) },
            dracostem_status::Ok
        );
    }
    let xml = std::fs::read_to_string(&vtu).unwrap();
    assert!(
        xml.contains("Name=\"cell_mesh_volume\""),
        "per-cell field data"
    );
    assert!(
        xml.contains("Name=\"mesh_volume\""),
        "per-triangle-side cell data"
    );
    let (read, properties) = dracostem::io::ply::read_ply_with_properties(&ply).unwrap();
    assert_eq!(
        read.triangles.len(),
        block_mesh(&box_blocks()).triangles.len()
    );
    for (l, v) in labels.iter().zip(&volumes) {
        assert_eq!(properties.value("mesh_volume", *l), Some(*v), "cell {l}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    unsafe { dracostem_mesh_free(mesh) };
}

#[test]
fn l_shaped_cells_on_a_subdivided_mesh() {
    // Blocks (i, j): cell 2 = (0,0), (1,0), (0,1) (an L), cell 3 = (2,0), cell 4 = (1,1),
    // (2,1); every block face split into 3 × 3 squares.
    let mut b = box_blocks();
    b.labels = vec![2, 2, 3, 2, 4, 4];
    let mesh = dracostem::quality::blocks::block_mesh_subdivided(&b, 3);
    let h = c_mesh(&mesh);
    assert_eq!(unsafe { dracostem_mesh_check(h) }, dracostem_status::Ok);
    assert_eq!(cell_labels(h), [2, 3, 4]);
    let dz = Z[1] - Z[0];
    let dx = |i: usize| X[i + 1] - X[i];
    let dy = |j: usize| Y[j + 1] - Y[j];
    let block = |i: usize, j: usize| dx(i) * dy(j) * dz;
    let cells = cell_geometry(h);
    let volumes = [
        block(0, 0) + block(1, 0) + block(0, 1),
        block(2, 0),
        block(1, 1) + block(2, 1),
    ];
    for (c, volume) in volumes.iter().enumerate() {
        assert!(close(cells.volumes[c], *volume), "cell {c}");
        assert_eq!(cells.neighbors[c], 2);
    }
    // The L's centroid: volume-weighted block centres.
    let centre_x = (block(0, 0) * 0.5 + block(1, 0) * 2.0 + block(0, 1) * 0.5) / volumes[0];
    assert!(close(cells.barycenters[0], centre_x));
    let walls = wall_geometry(h);
    assert_eq!(walls.len(), 3 + 3);
    // The bent wall between 2 and 4: a y face of block (1,0) and an x face of (0,1).
    let (ay, ax) = (dx(1) * dz, dy(1) * dz);
    let (area, normal, _) = walls[&[2, 4]];
    assert!(close(area, ax + ay));
    let len = ax.hypot(ay);
    assert!(close3(normal, [ax / len, ay / len, 0.0]), "{normal:?}");
    // Every cell surface is made of its walls: Σ cell areas = 2 Σ inner + Σ outer walls.
    let inner: f64 = walls
        .iter()
        .filter(|(l, _)| l[1] != 1)
        .map(|(_, w)| w.0)
        .sum();
    let outer: f64 = walls
        .iter()
        .filter(|(l, _)| l[1] == 1)
        .map(|(_, w)| w.0)
        .sum();
    assert!(close(cells.areas.iter().sum::<f64>(), 2.0 * inner + outer));
    unsafe { dracostem_mesh_free(h) };
}

/// Two icospheres of radius 2 whose centres are `gap` apart, as cells 2 and 3.
fn sphere_pair(gap: f64) -> TissueMesh {
    let a = icosphere(2.0, [0.0; 3], 2, 2, 0);
    let b = icosphere(2.0, [gap, 0.0, 0.0], 2, 3, a.vertices.len() as u32);
    let mut mesh = a;
    mesh.vertices.extend(&b.vertices);
    mesh.triangles.extend(&b.triangles);
    mesh.triangle_cells.extend(&b.triangle_cells);
    mesh
}

/// The crossing pairs of `mesh` through the C API.
fn crossing_pairs(mesh: &TissueMesh) -> Vec<[u32; 2]> {
    let h = c_mesh(mesh);
    let (mut pairs, mut n) = (ptr::null(), 0usize);
    unsafe {
        assert_eq!(
            dracostem_mesh_crossing_pairs(h, &mut pairs, &mut n),
            dracostem_status::Ok
        );
        let out: Vec<[u32; 2]> = std::slice::from_raw_parts(pairs, 2 * n)
            .chunks(2)
            .map(|p| [p[0], p[1]])
            .collect();
        dracostem_mesh_free(h);
        out
    }
}

#[test]
fn interpenetrating_cells_have_crossing_pairs_and_separate_ones_none() {
    assert!(crossing_pairs(&sphere_pair(5.0)).is_empty());
    let pairs = crossing_pairs(&sphere_pair(3.0));
    assert!(!pairs.is_empty());
    let first_sphere = sphere_pair(5.0).triangles.len() as u32 / 2;
    for [t, u] in pairs {
        assert!(t < u);
        assert!(
            t < first_sphere && u >= first_sphere,
            "one triangle of each cell"
        );
    }
    let mut count = 7usize;
    unsafe {
        assert_eq!(
            dracostem_mesh_crossing_pairs(ptr::null(), &mut ptr::null(), &mut count),
            dracostem_status::NullArgument
        );
    }
    assert_eq!(count, 7);
}

/// A mesh of triangle (0,0,0), (2,0,0), (0,2,0) (vertices 0–2, cells 2|1) and triangle
/// `second` (cells 3|1) over those and the vertices `extra` (numbered from 3).
fn triangle_and(second: [u32; 3], extra: &[[f64; 3]]) -> TissueMesh {
    let mut vertices = vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
    vertices.extend_from_slice(extra);
    TissueMesh {
        vertices,
        triangles: vec![[0, 1, 2], second],
        triangle_cells: vec![[2, 1], [3, 1]],
        exterior: 1,
    }
}

#[test]
fn crossing_pairs_count_coplanar_overlaps_and_folds_at_shared_vertices_not_touching() {
    // No common vertex, coplanar, interiors overlapping.
    let overlap = triangle_and(
        [3, 4, 5],
        &[[0.5, 0.5, 0.0], [2.5, 0.5, 0.0], [0.5, 2.5, 0.0]],
    );
    assert_eq!(crossing_pairs(&overlap), vec![[0, 1]]);
    // One common vertex (0), the opposite edge through (1, 0.5, 0) inside the first.
    let through = triangle_and([0, 3, 4], &[[1.0, 0.5, -1.0], [1.0, 0.5, 1.0]]);
    assert_eq!(crossing_pairs(&through), vec![[0, 1]]);
    // A common edge (0–1), folded flat onto the first.
    let folded = triangle_and([0, 1, 3], &[[1.0, 0.5, 0.0]]);
    assert_eq!(crossing_pairs(&folded), vec![[0, 1]]);
    // The same common edge, the apex above the plane: a proper dihedral, not counted.
    let hinge = triangle_and([0, 1, 3], &[[1.0, 0.5, 1.0]]);
    assert!(crossing_pairs(&hinge).is_empty());
    // A vertex touching the first's interior, the rest above it: touching, not counted.
    let touching = triangle_and(
        [3, 4, 5],
        &[[0.5, 0.5, 0.0], [3.0, 3.0, 1.0], [3.0, -3.0, 1.0]],
    );
    assert!(crossing_pairs(&touching).is_empty());
}
