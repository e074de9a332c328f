//! The measure exports of `src/capi/measures.rs`, through the C API only, against answers
//! worked out by hand: a 1 × 2 × 3 box cell (areas, right-angle corners, edge lengths,
//! valences from its diagonals, hull volume), two boxes sharing a wall (whole-mesh versus
//! per-cell valences, counted here by brute force), cells pinched along an edge or at a
//! vertex and an open cell (closure defects, hull volumes), the NULL / wrong-handle /
//! invalidation conventions, and the label copy of `dracostem_image_copy_labels`.

use dracostem::capi::image::*;
use dracostem::capi::measures::*;
use dracostem::capi::mesh::*;
use dracostem::capi::options::*;
use dracostem::capi::status::*;
use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::{FRAC_PI_2, PI};
use std::ffi::c_void;
use std::ptr;

/// A mesh given by arrays (before handing it to the library).
#[derive(Default, Clone)]
struct Arrays {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    cells: Vec<[u32; 2]>,
}

impl Arrays {
    /// The index of the vertex at `p`, added if new.
    fn vertex(&mut self, p: [f64; 3]) -> u32 {
        match self.vertices.iter().position(|q| *q == p) {
            Some(i) => i as u32,
            None => {
                self.vertices.push(p);
                (self.vertices.len() - 1) as u32
            }
        }
    }

    /// Adds the box [x0, x1]×[y0, y1]×[z0, z1] as cell `cell` (outward triangles, each face
    /// split along the diagonal from its lowest-index corner, in the order the corners are
    /// listed), with `outside(face)` the label beyond each face (−x, +x, −y, +y, −z, +z).
    fn add_box(&mut self, lo: [f64; 3], hi: [f64; 3], cell: u32, outside: [u32; 6]) {
        let p = |i: usize, j: usize, k: usize| {
            [
                if i == 0 { lo[0] } else { hi[0] },
                if j == 0 { lo[1] } else { hi[1] },
                if k == 0 { lo[2] } else { hi[2] },
            ]
        };
        // Each face as 4 corners counter-clockwise seen from outside.
        let faces = [
            [p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0)],
            [p(1, 0, 0), p(1, 1, 0), p(1, 1, 1), p(1, 0, 1)],
            [p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1)],
            [p(0, 1, 0), p(0, 1, 1), p(1, 1, 1), p(1, 1, 0)],
            [p(0, 0, 0), p(0, 1, 0), p(1, 1, 0), p(1, 0, 0)],
            [p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1)],
        ];
        for (f, quad) in faces.iter().enumerate() {
            let [a, b, c, d] = quad.map(|q| self.vertex(q));
            if let Some(t) = self.find_triangle_pair(a, b, c, d) {
                // The wall is already there from the neighbouring box: just label it.
                for tri in t {
                    self.cells[tri][1] = cell;
                }
                continue;
            }
            self.triangles.push([a, b, c]);
            self.triangles.push([a, c, d]);
            self.cells.push([cell, outside[f]]);
            self.cells.push([cell, outside[f]]);
        }
    }

    /// The two triangles already covering the quad a b c d (any orientation), if any.
    fn find_triangle_pair(&self, a: u32, b: u32, c: u32, d: u32) -> Option<[usize; 2]> {
        let quad: BTreeSet<u32> = [a, b, c, d].into();
        let found: Vec<usize> = (0..self.triangles.len())
            .filter(|&t| self.triangles[t].iter().all(|v| quad.contains(v)))
            .collect();
        (found.len() == 2).then(|| [found[0], found[1]])
    }

    fn handle(&self) -> *mut dracostem_mesh {
        let mut out = ptr::null_mut();
        let status = unsafe {
            dracostem_mesh_from_arrays(
                self.vertices.as_flattened().as_ptr(),
                self.vertices.len(),
                self.triangles.as_flattened().as_ptr(),
                self.cells.as_flattened().as_ptr(),
                self.triangles.len(),
                1,
                ptr::null(),
                &mut out,
            )
        };
        assert_eq!(status, dracostem_status::Ok);
        out
    }
}

const EXT: u32 = 1;

/// The 1 × 2 × 3 box as cell 2.
fn box_123() -> Arrays {
    let mut m = Arrays::default();
    m.add_box([0.0; 3], [1.0, 2.0, 3.0], 2, [EXT; 6]);
    m
}

fn slice<'a, T>(p: *const T, n: usize) -> &'a [T] {
    assert!(!p.is_null());
    unsafe { std::slice::from_raw_parts(p, n) }
}

struct Triangles {
    areas: Vec<f64>,
    angles: Vec<f64>,
}

fn triangles(mesh: *const dracostem_mesh) -> Triangles {
    let (mut a, mut g, mut n) = (ptr::null(), ptr::null(), 0usize);
    let status = unsafe { dracostem_mesh_triangle_measures(mesh, &mut a, &mut g, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    Triangles {
        areas: slice(a, n).to_vec(),
        angles: slice(g, 3 * n).to_vec(),
    }
}

struct Edges {
    pairs: Vec<[u32; 2]>,
    lengths: Vec<f64>,
    counts: Vec<u32>,
}

fn edges(mesh: *const dracostem_mesh) -> Edges {
    let (mut e, mut l, mut c, mut n) = (ptr::null(), ptr::null(), ptr::null(), 0usize);
    let status = unsafe { dracostem_mesh_edge_measures(mesh, &mut e, &mut l, &mut c, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    Edges {
        pairs: slice(e, 2 * n)
            .chunks_exact(2)
            .map(|p| [p[0], p[1]])
            .collect(),
        lengths: slice(l, n).to_vec(),
        counts: slice(c, n).to_vec(),
    }
}

fn valences(mesh: *const dracostem_mesh) -> Vec<u32> {
    let (mut v, mut n) = (ptr::null(), 0usize);
    let status = unsafe { dracostem_mesh_vertex_valences(mesh, &mut v, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    slice(v, n).to_vec()
}

/// Per cell: its (vertex, valence) list.
fn surfaces(mesh: *const dracostem_mesh) -> Vec<Vec<(u32, u32)>> {
    let (mut o, mut v, mut k, mut n) = (ptr::null(), ptr::null(), ptr::null(), 0usize);
    let status = unsafe { dracostem_mesh_cell_surfaces(mesh, &mut o, &mut v, &mut k, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    let offsets = slice(o, n + 1);
    let total = offsets[n] as usize;
    let (vertices, valence) = (slice(v, total), slice(k, total));
    (0..n)
        .map(|c| {
            (offsets[c] as usize..offsets[c + 1] as usize)
                .map(|i| (vertices[i], valence[i]))
                .collect()
        })
        .collect()
}

#[derive(Debug, PartialEq)]
struct Cells {
    hull: Vec<f64>,
    open: Vec<u32>,
    pinched_edges: Vec<u32>,
    pinched_vertices: Vec<u32>,
}

fn cells(mesh: *const dracostem_mesh) -> Cells {
    let (mut h, mut o, mut pe, mut pv, mut n) =
        (ptr::null(), ptr::null(), ptr::null(), ptr::null(), 0usize);
    let status =
        unsafe { dracostem_mesh_cell_measures(mesh, &mut h, &mut o, &mut pe, &mut pv, &mut n) };
    assert_eq!(status, dracostem_status::Ok);
    Cells {
        hull: slice(h, n).to_vec(),
        open: slice(o, n).to_vec(),
        pinched_edges: slice(pe, n).to_vec(),
        pinched_vertices: slice(pv, n).to_vec(),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

/// Brute-force neighbour sets of the vertices over `triangles`.
fn neighbours(m: &Arrays, keep: impl Fn(usize) -> bool) -> BTreeMap<u32, BTreeSet<u32>> {
    let mut out: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    for (t, tri) in m.triangles.iter().enumerate() {
        if !keep(t) {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            out.entry(a).or_default().insert(b);
            out.entry(b).or_default().insert(a);
        }
    }
    out
}

#[test]
fn box_cell_has_exact_areas_angles_lengths_valences_and_hull() {
    let m = box_123();
    let mesh = m.handle();
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    let t = triangles(mesh);
    assert_eq!(t.areas.len(), 12);
    // Faces in add_box order, two triangles each: the x faces (2×3), the y faces (1×3),
    // the z faces (1×2).
    let face_area = [6.0, 3.0, 2.0];
    for (i, a) in t.areas.iter().enumerate() {
        assert!(close(*a, face_area[i / 4] / 2.0), "triangle {i}: {a}");
    }
    // Quad a b c d is split into [a, b, c] and [a, c, d] along the diagonal a c: the right
    // angle is at b (second corner) in the first, at d (third corner) in the second.
    let sides: [(f64, f64); 3] = [(2.0, 3.0), (1.0, 3.0), (1.0, 2.0)];
    for tri in 0..12 {
        let g = &t.angles[3 * tri..3 * tri + 3];
        assert!(close(g.iter().sum::<f64>(), PI), "triangle {tri}: {g:?}");
        let right = if tri % 2 == 0 { 1 } else { 2 };
        assert!(close(g[right], FRAC_PI_2), "triangle {tri}: {g:?}");
        let (u, v) = sides[tri / 4];
        let small = (u.min(v) / u.max(v)).atan();
        let mut acute = [g[0], g[3 - right]];
        acute.sort_by(f64::total_cmp);
        assert!(close(acute[0], small) && close(acute[1], FRAC_PI_2 - small));
    }
    let e = edges(mesh);
    assert_eq!(e.pairs.len(), 18, "12 box edges and 6 diagonals");
    assert!(e.pairs.windows(2).all(|w| w[0] < w[1]));
    for (k, &[a, b]) in e.pairs.iter().enumerate() {
        assert!(a < b);
        let (p, q) = (m.vertices[a as usize], m.vertices[b as usize]);
        let d: f64 = (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt();
        assert!(close(e.lengths[k], d));
        assert!(
            [1.0, 2.0, 3.0, 5f64.sqrt(), 10f64.sqrt(), 13f64.sqrt()]
                .iter()
                .any(|&x| close(d, x))
        );
        assert_eq!(e.counts[k], 2);
    }
    // Valence: 3 box edges plus the diagonals ending at the vertex.
    let v = valences(mesh);
    let mut diagonals = [0u32; 8];
    for tri in m.triangles.iter().step_by(2) {
        diagonals[tri[0] as usize] += 1;
        diagonals[tri[2] as usize] += 1;
    }
    for i in 0..8 {
        assert_eq!(v[i], 3 + diagonals[i], "vertex {i}");
    }
    assert_eq!(v.iter().sum::<u32>(), 2 * 18);
    let s = surfaces(mesh);
    assert_eq!(s.len(), 1);
    assert_eq!(s[0], (0..8).map(|i| (i, v[i as usize])).collect::<Vec<_>>());
    let c = cells(mesh);
    assert_eq!(
        c,
        Cells {
            hull: vec![6.0],
            open: vec![0],
            pinched_edges: vec![0],
            pinched_vertices: vec![0],
        }
    );
    unsafe { dracostem_mesh_free(mesh) };
}

#[test]
fn shared_wall_vertices_have_a_larger_valence_in_the_mesh_than_in_each_cell() {
    let mut m = Arrays::default();
    m.add_box([0.0; 3], [1.0; 3], 2, [EXT; 6]);
    m.add_box([1.0, 0.0, 0.0], [2.0, 1.0, 1.0], 3, [EXT; 6]);
    let mesh = m.handle();
    assert_eq!(unsafe { dracostem_mesh_orient(mesh) }, dracostem_status::Ok);
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    let v = valences(mesh);
    let all = neighbours(&m, |_| true);
    for (vertex, set) in &all {
        assert_eq!(v[*vertex as usize] as usize, set.len(), "vertex {vertex}");
    }
    let s = surfaces(mesh);
    assert_eq!(s.len(), 2);
    let mut larger = 0;
    for (c, label) in [2u32, 3].iter().enumerate() {
        let own = neighbours(&m, |t| m.cells[t].contains(label));
        let expected: Vec<(u32, u32)> = own.iter().map(|(v, s)| (*v, s.len() as u32)).collect();
        assert_eq!(s[c], expected, "cell {label}");
        larger += s[c]
            .iter()
            .filter(|(vertex, n)| v[*vertex as usize] > *n)
            .count();
    }
    // The 4 corners of the shared wall (x = 1) gain neighbours from the other cell.
    assert!(larger >= 4, "{larger}");
    let c = cells(mesh);
    assert!(c.hull.iter().all(|&h| close(h, 1.0)), "{:?}", c.hull);
    assert_eq!(c.open, vec![0, 0]);
    let e = edges(mesh);
    let junction = e.counts.iter().filter(|&&n| n == 3).count();
    assert_eq!(junction, 4, "the 4 edges around the shared wall");
    unsafe { dracostem_mesh_free(mesh) };
}

/// The unit tetrahedron (origin, e1, e2, e3) as cell `cell`, outward, scaled by `s` (−1:
/// mirrored through the origin, still outward).
fn add_tetra(m: &mut Arrays, cell: u32, s: [f64; 3]) {
    let o = m.vertex([0.0; 3]);
    let x = m.vertex([s[0], 0.0, 0.0]);
    let y = m.vertex([0.0, s[1], 0.0]);
    let z = m.vertex([0.0, 0.0, s[2]]);
    let mut faces = [[o, y, x], [o, x, z], [x, y, z], [o, z, y]];
    if s[0] * s[1] * s[2] < 0.0 {
        for f in &mut faces {
            f.swap(1, 2);
        }
    }
    for f in faces {
        m.triangles.push(f);
        m.cells.push([cell, EXT]);
    }
}

#[test]
fn pinched_edge_pinched_vertex_and_open_cells_are_counted() {
    // Cell 4: two tetrahedra sharing the edge (origin, e1).
    let mut edge = Arrays::default();
    add_tetra(&mut edge, 4, [1.0, 1.0, 1.0]);
    add_tetra(&mut edge, 4, [1.0, -1.0, -1.0]);
    let mesh = edge.handle();
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    let c = cells(mesh);
    assert_eq!(
        (c.open[0], c.pinched_edges[0], c.pinched_vertices[0]),
        (0, 1, 0)
    );
    // Hull: the pyramid over the square (0, ±1, 0), (0, 0, ±1) with apex e1: 2 · 1 / 3.
    assert!(close(c.hull[0], 2.0 / 3.0), "{}", c.hull[0]);
    unsafe { dracostem_mesh_free(mesh) };

    // Cell 4: two tetrahedra sharing only the origin.
    let mut vertex = Arrays::default();
    add_tetra(&mut vertex, 4, [1.0, 1.0, 1.0]);
    add_tetra(&mut vertex, 4, [-1.0, -1.0, -1.0]);
    let mesh = vertex.handle();
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    let c = cells(mesh);
    assert_eq!(
        (c.open[0], c.pinched_edges[0], c.pinched_vertices[0]),
        (0, 0, 1)
    );
    // Hull: the octahedron |x| + |y| + |z| ≤ 1.
    assert!(close(c.hull[0], 4.0 / 3.0), "{}", c.hull[0]);
    unsafe { dracostem_mesh_free(mesh) };

    // Cell 4 without its face x y z: 3 open edges; cell 5 (a closed tetra) has none.
    let mut open = Arrays::default();
    add_tetra(&mut open, 4, [1.0, 1.0, 1.0]);
    open.triangles.remove(2);
    open.cells.remove(2);
    for p in &mut open.vertices {
        p[0] += 5.0;
    }
    add_tetra(&mut open, 5, [1.0, 1.0, 1.0]);
    let mesh = open.handle();
    assert_eq!(
        unsafe { dracostem_mesh_check(mesh) },
        dracostem_status::Algorithm
    );
    let c = cells(mesh);
    assert_eq!(c.open, vec![3, 0]);
    assert_eq!(c.pinched_edges, vec![0, 0]);
    assert_eq!(c.pinched_vertices, vec![0, 0]);
    assert!(close(c.hull[0], 1.0 / 6.0) && close(c.hull[1], 1.0 / 6.0));
    let e = edges(mesh);
    assert_eq!(e.counts.iter().filter(|&&n| n == 1).count(), 3);
    unsafe { dracostem_mesh_free(mesh) };
}

#[test]
fn optional_outputs_null_counts_wrong_handles_and_invalidation() {
    let m = box_123();
    let mesh = m.handle();
    unsafe {
        let mut n = 0usize;
        // Every array may be omitted.
        assert_eq!(
            dracostem_mesh_triangle_measures(mesh, ptr::null_mut(), ptr::null_mut(), &mut n),
            dracostem_status::Ok
        );
        assert_eq!(n, 12);
        assert_eq!(
            dracostem_mesh_edge_measures(
                mesh,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut n
            ),
            dracostem_status::Ok
        );
        assert_eq!(n, 18);
        assert_eq!(
            dracostem_mesh_cell_surfaces(
                mesh,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut n
            ),
            dracostem_status::Ok
        );
        assert_eq!(n, 1);
        assert_eq!(
            dracostem_mesh_cell_measures(
                mesh,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut n
            ),
            dracostem_status::Ok
        );
        assert_eq!(n, 1);
        // The count may not be omitted; nothing else is written then.
        let mut areas: *const f64 = ptr::null();
        assert_eq!(
            dracostem_mesh_triangle_measures(mesh, &mut areas, ptr::null_mut(), ptr::null_mut()),
            dracostem_status::NullArgument
        );
        assert!(areas.is_null());
        let mut valences: *const u32 = ptr::null();
        assert_eq!(
            dracostem_mesh_vertex_valences(mesh, &mut valences, ptr::null_mut()),
            dracostem_status::NullArgument
        );
        let message = std::ffi::CStr::from_ptr(dracostem_mesh_last_error(mesh));
        assert!(message.to_str().unwrap().contains("count"), "{message:?}");
        // Wrong handle type: an options handle.
        let mut options = ptr::null_mut();
        assert_eq!(dracostem_options_new(&mut options), dracostem_status::Ok);
        assert_eq!(
            dracostem_mesh_vertex_valences(options.cast(), &mut valences, &mut n),
            dracostem_status::InvalidHandle
        );
        dracostem_options_free(options);
        // Orienting recomputes the arrays (the box is already oriented: same values).
        let before = triangles(mesh).areas;
        assert_eq!(dracostem_mesh_orient(mesh), dracostem_status::Ok);
        assert_eq!(triangles(mesh).areas, before);
        dracostem_mesh_free(mesh);
        assert_eq!(
            dracostem_mesh_cell_measures(
                mesh,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut n
            ),
            dracostem_status::InvalidHandle
        );
    }
}

#[test]
fn orienting_a_reversed_mesh_keeps_each_triangles_angles() {
    // The box with every triangle reversed: orient restores the outward orientation; each
    // triangle keeps its three angles (in whatever corner order orient leaves).
    let mut m = box_123();
    for t in &mut m.triangles {
        t.swap(1, 2);
    }
    let mesh = m.handle();
    let sorted = |angles: Vec<f64>| -> Vec<[f64; 3]> {
        angles
            .chunks_exact(3)
            .map(|g| {
                let mut g = [g[0], g[1], g[2]];
                g.sort_by(f64::total_cmp);
                g
            })
            .collect()
    };
    let before = sorted(triangles(mesh).angles);
    assert_eq!(unsafe { dracostem_mesh_orient(mesh) }, dracostem_status::Ok);
    assert_eq!(unsafe { dracostem_mesh_check(mesh) }, dracostem_status::Ok);
    assert_eq!(sorted(triangles(mesh).angles), before);
    unsafe { dracostem_mesh_free(mesh) };
}

fn image(labels: &[u16], shape: [usize; 3]) -> *mut dracostem_image {
    let mut out = ptr::null_mut();
    let status = unsafe {
        dracostem_image_from_buffer(
            labels.as_ptr().cast::<c_void>(),
            dracostem_sample_type::U16 as u32,
            shape[0],
            shape[1],
            shape[2],
            0.5,
            0.5,
            0.5,
            ptr::null(),
            &mut out,
        )
    };
    assert_eq!(status, dracostem_status::Ok);
    out
}

#[test]
fn image_labels_are_copied_in_any_width_with_size_query_and_checks() {
    // 3 × 2 × 2, x fastest; label 0 is merged into the default background 1.
    let labels: [u16; 12] = [1, 0, 2, 3, 3, 2, 300, 1, 2, 2, 0, 3];
    let merged: Vec<u32> = labels.iter().map(|&l| u32::from(l.max(1))).collect();
    let img = image(&labels, [3, 2, 2]);
    unsafe {
        let mut n = 0usize;
        assert_eq!(
            dracostem_image_copy_labels(img, 4, ptr::null_mut(), 0, &mut n),
            dracostem_status::Ok
        );
        assert_eq!(n, 12);
        let mut wide = [7u32; 13];
        n = 0;
        assert_eq!(
            dracostem_image_copy_labels(img, 4, wide.as_mut_ptr().cast(), 13, &mut n),
            dracostem_status::Ok
        );
        assert_eq!((&wide[..12], wide[12], n), (&merged[..], 7, 12));
        let mut same = [0u16; 12];
        assert_eq!(
            dracostem_image_copy_labels(img, 2, same.as_mut_ptr().cast(), 12, ptr::null_mut()),
            dracostem_status::Ok
        );
        assert!(same.iter().zip(&merged).all(|(a, b)| u32::from(*a) == *b));
        // Label 300 does not fit in a byte: refused, buffer untouched.
        let mut narrow = [9u8; 12];
        assert_eq!(
            dracostem_image_copy_labels(img, 1, narrow.as_mut_ptr().cast(), 12, &mut n),
            dracostem_status::InvalidArgument
        );
        assert_eq!(narrow, [9; 12]);
        let message = std::ffi::CStr::from_ptr(dracostem_image_last_error(img));
        assert!(message.to_str().unwrap().contains("300"), "{message:?}");
        // Too small: the size is reported, the buffer untouched.
        let mut small = [5u32; 11];
        n = 0;
        assert_eq!(
            dracostem_image_copy_labels(img, 4, small.as_mut_ptr().cast(), 11, &mut n),
            dracostem_status::BufferTooSmall
        );
        assert_eq!((small, n), ([5; 11], 12));
        // Bad sample type, misaligned buffer, NULL buffer with a capacity.
        assert_eq!(
            dracostem_image_copy_labels(img, 3, wide.as_mut_ptr().cast(), 13, &mut n),
            dracostem_status::UnsupportedSampleType
        );
        let mut bytes = [0u8; 64];
        let odd = bytes.as_mut_ptr().add(1 + (bytes.as_ptr() as usize & 1));
        assert_eq!(
            dracostem_image_copy_labels(img, 2, odd.cast(), 12, &mut n),
            dracostem_status::InvalidArgument
        );
        assert_eq!(
            dracostem_image_copy_labels(img, 4, ptr::null_mut(), 12, &mut n),
            dracostem_status::NullArgument
        );
        dracostem_image_free(img);
    }
}
