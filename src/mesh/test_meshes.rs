//! Small hand-built meshes for the unit tests of `mesh` and `io`.

use crate::mesh::TissueMesh;
use std::collections::HashMap;

/// Appends the two triangles of quad `q` (counter-clockwise seen from its normal).
fn push_quad(mesh: &mut TissueMesh, q: [u32; 4], cells: [u32; 2]) {
    mesh.triangles.push([q[0], q[1], q[2]]);
    mesh.triangles.push([q[0], q[2], q[3]]);
    mesh.triangle_cells.extend([cells, cells]);
}

/// Two unit cubes, cell 2 on [0,1]³ and cell 3 on [1,2]×[0,1]², sharing the square x = 1;
/// exterior 1. Each square is split into 2 triangles (22 triangles).
pub fn two_cubes() -> TissueMesh {
    let v = |x: u32, y: u32, z: u32| x + 3 * (y + 2 * z);
    let mut mesh = TissueMesh {
        exterior: 1,
        ..TissueMesh::default()
    };
    for z in 0..2 {
        for y in 0..2 {
            for x in 0..3 {
                mesh.vertices
                    .push([f64::from(x), f64::from(y), f64::from(z)]);
            }
        }
    }
    for (ox, cell) in [(0u32, 2u32), (1, 3)] {
        let (a, b) = (ox, ox + 1);
        if ox == 0 {
            push_quad(
                &mut mesh,
                [v(a, 0, 0), v(a, 0, 1), v(a, 1, 1), v(a, 1, 0)],
                [cell, 1],
            );
            push_quad(
                &mut mesh,
                [v(b, 0, 0), v(b, 1, 0), v(b, 1, 1), v(b, 0, 1)],
                [cell, 3],
            );
        } else {
            push_quad(
                &mut mesh,
                [v(b, 0, 0), v(b, 1, 0), v(b, 1, 1), v(b, 0, 1)],
                [cell, 1],
            );
        }
        push_quad(
            &mut mesh,
            [v(a, 0, 0), v(b, 0, 0), v(b, 0, 1), v(a, 0, 1)],
            [cell, 1],
        );
        push_quad(
            &mut mesh,
            [v(a, 1, 0), v(a, 1, 1), v(b, 1, 1), v(b, 1, 0)],
            [cell, 1],
        );
        push_quad(
            &mut mesh,
            [v(a, 0, 0), v(a, 1, 0), v(b, 1, 0), v(b, 0, 0)],
            [cell, 1],
        );
        push_quad(
            &mut mesh,
            [v(a, 0, 1), v(b, 0, 1), v(b, 1, 1), v(a, 1, 1)],
            [cell, 1],
        );
    }
    mesh
}

/// An icosphere of radius `radius` centred at `centre` (the icosahedron subdivided
/// `levels` times, vertices projected on the sphere), one cell `cell` against exterior 1.
pub fn icosphere(radius: f64, centre: [f64; 3], levels: u32, cell: u32) -> TissueMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<[f64; 3]> = vec![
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
    ];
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
        [p[0] / n, p[1] / n, p[2] / n]
    };
    for p in &mut vertices {
        *p = unit(*p);
    }
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(faces.len() * 4);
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
    let n = faces.len();
    TissueMesh {
        vertices: vertices
            .iter()
            .map(|p| [0, 1, 2].map(|k| centre[k] + radius * p[k]))
            .collect(),
        triangles: faces,
        triangle_cells: vec![[cell, 1]; n],
        exterior: 1,
    }
}

/// A closed cylinder of radius `radius` along z from 0 to `height`, `around` vertices per
/// ring and `rings + 1` rings, capped by triangle fans; one cell 2 against exterior 1.
/// Vertex `i + around·j` is at angle 2πi/around on ring j.
pub fn capped_cylinder(radius: f64, height: f64, around: u32, rings: u32) -> TissueMesh {
    let mut mesh = TissueMesh {
        exterior: 1,
        ..TissueMesh::default()
    };
    for j in 0..=rings {
        for i in 0..around {
            let a = 2.0 * std::f64::consts::PI * f64::from(i) / f64::from(around);
            let z = height * f64::from(j) / f64::from(rings);
            mesh.vertices.push([radius * a.cos(), radius * a.sin(), z]);
        }
    }
    let v = |i: u32, j: u32| (i % around) + around * j;
    for j in 0..rings {
        for i in 0..around {
            push_quad(
                &mut mesh,
                [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)],
                [2, 1],
            );
        }
    }
    let bottom = mesh.vertices.len() as u32;
    mesh.vertices.push([0.0, 0.0, 0.0]);
    let top = bottom + 1;
    mesh.vertices.push([0.0, 0.0, height]);
    for i in 0..around {
        mesh.triangles.push([bottom, v(i + 1, 0), v(i, 0)]);
        mesh.triangles.push([top, v(i, rings), v(i + 1, rings)]);
        mesh.triangle_cells.extend([[2, 1], [2, 1]]);
    }
    mesh
}

#[test]
fn test_meshes_satisfy_the_invariants() {
    crate::mesh::invariants::check(&two_cubes()).unwrap();
    crate::mesh::invariants::check(&icosphere(3.0, [1.0, 2.0, 3.0], 2, 7)).unwrap();
    crate::mesh::invariants::check(&capped_cylinder(2.0, 5.0, 24, 6)).unwrap();
}
