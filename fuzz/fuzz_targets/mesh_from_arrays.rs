//! `dracostem_mesh_from_arrays` on meshes decoded from the fuzzer's bytes (up to 16
//! vertices on a small grid, with NaN / infinite coordinates, up to 32 triangles whose
//! indices may be out of range, labels 0–4 and an exterior 0–3); an accepted mesh then goes
//! through the C queries a caller runs on an external mesh. No call may panic (status
//! `DRACOSTEM_STATUS_PANIC`), and from_arrays may only fail with INVALID_ARGUMENT.
#![no_main]

use std::ptr;

use dracostem::capi::measures::*;
use dracostem::capi::mesh::*;
use dracostem::capi::status::dracostem_status;
use libfuzzer_sys::fuzz_target;

/// The mesh arrays decoded from the fuzzer's bytes.
struct Arrays {
    xyz: Vec<f64>,
    triangles: Vec<u32>,
    cells: Vec<u32>,
    exterior: u32,
}

fn decode(data: &[u8]) -> Option<Arrays> {
    let (&[nv, nt, exterior], rest) = data.split_first_chunk::<3>()?;
    let (nv, nt) = (usize::from(nv % 17), usize::from(nt % 33));
    let mut bytes = rest.iter().copied().chain(std::iter::repeat(0));
    let xyz = (0..3 * nv)
        .map(|_| match bytes.next().unwrap() {
            255 => f64::NAN,
            254 => f64::INFINITY,
            b => f64::from(b as i8) * 0.5,
        })
        .collect();
    let triangles = (0..3 * nt)
        .map(|_| u32::from(bytes.next().unwrap()) % (nv as u32 + 1))
        .collect();
    let cells = (0..2 * nt)
        .map(|_| u32::from(bytes.next().unwrap() % 5))
        .collect();
    Some(Arrays {
        xyz,
        triangles,
        cells,
        exterior: u32::from(exterior % 4),
    })
}

/// Whether a triangle has two corners at the same position. Reported bug, skipped here so
/// that fuzzing goes on past it: `dracostem_mesh_crossing_pairs` then hangs (the spatial
/// grid of `mesh::intersections` sizes its cells by the mean length of the triangles'
/// first edges, and a zero one makes a triangle's box span ~(2e6)^3 cells); see the
/// ignored reproducer in tests/hostile_input.rs.
fn has_zero_length_edge(a: &Arrays) -> bool {
    let p = |v: u32| &a.xyz[3 * v as usize..3 * v as usize + 3];
    a.triangles
        .chunks_exact(3)
        .any(|t| p(t[0]) == p(t[1]) || p(t[1]) == p(t[2]) || p(t[0]) == p(t[2]))
}

fn ok_or_error(status: dracostem_status, call: &str) {
    assert_ne!(status, dracostem_status::Panic, "{call} panicked");
}

/// The C queries of an external mesh; each must answer without a panic.
unsafe fn query(mesh: *mut dracostem_mesh, a: &Arrays) {
    unsafe {
        let mut count = 0usize;
        let (mut d1, mut d2, mut d3) = (ptr::null(), ptr::null(), ptr::null());
        let (mut u1, mut u2, mut u3) = (ptr::null(), ptr::null(), ptr::null());
        ok_or_error(dracostem_mesh_check(mesh), "check");
        if !has_zero_length_edge(a) {
            ok_or_error(
                dracostem_mesh_crossing_pairs(mesh, &mut u1, &mut count),
                "crossing_pairs",
            );
        }
        ok_or_error(
            dracostem_mesh_cell_measures(mesh, &mut d1, &mut u1, &mut u2, &mut u3, &mut count),
            "cell_measures",
        );
        ok_or_error(
            dracostem_mesh_cell_geometry(mesh, &mut d1, &mut d2, &mut d3, &mut u1, &mut count),
            "cell_geometry",
        );
        let mut d4 = ptr::null();
        ok_or_error(
            dracostem_mesh_wall_geometry(mesh, &mut u1, &mut d1, &mut d2, &mut d3, &mut count),
            "wall_geometry",
        );
        ok_or_error(
            dracostem_mesh_triangle_measures(mesh, &mut d1, &mut d2, &mut count),
            "triangle_measures",
        );
        ok_or_error(
            dracostem_mesh_edge_measures(mesh, &mut u1, &mut d1, &mut u2, &mut count),
            "edge_measures",
        );
        ok_or_error(
            dracostem_mesh_vertex_valences(mesh, &mut u1, &mut count),
            "vertex_valences",
        );
        let mut d5 = ptr::null();
        ok_or_error(
            dracostem_mesh_surface_curvature(
                mesh, &mut u1, &mut d1, &mut d2, &mut d3, &mut d4, &mut d5, &mut count,
            ),
            "surface_curvature",
        );
        ok_or_error(dracostem_mesh_orient(mesh), "orient");
        ok_or_error(dracostem_mesh_check(mesh), "check after orient");
    }
}

fuzz_target!(|data: &[u8]| {
    let Some(a) = decode(data) else {
        return;
    };
    let mut mesh = ptr::null_mut();
    let status = unsafe {
        dracostem_mesh_from_arrays(
            a.xyz.as_ptr(),
            a.xyz.len() / 3,
            a.triangles.as_ptr(),
            a.cells.as_ptr(),
            a.triangles.len() / 3,
            a.exterior,
            ptr::null(),
            &mut mesh,
        )
    };
    if status != dracostem_status::Ok {
        assert_eq!(status, dracostem_status::InvalidArgument);
        assert!(mesh.is_null());
        return;
    }
    unsafe {
        query(mesh, &a);
        assert_eq!(dracostem_mesh_free(mesh), dracostem_status::Ok);
    }
});
