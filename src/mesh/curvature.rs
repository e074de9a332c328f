//! Curvature of the outer tissue surface (the triangles touching the exterior), per vertex:
//! mean and Gaussian curvature and principal curvatures and directions, by the per-face
//! curvature-tensor estimate of Rusinkiewicz ("Estimating curvatures and their derivatives
//! on triangle meshes", 3DPVT 2004):
//!
//! 1. vertex normals with the weights of Max (1999), exact for vertices on a sphere;
//! 2. per face, the second fundamental form in a face frame by least squares on the
//!    normal differences along its three edges;
//! 3. each face tensor re-expressed in the tangent frame of its vertices and averaged with
//!    weights one third of the face area;
//! 4. per vertex, the eigen-decomposition of the averaged tensor.
//!
//! Sign convention: normals point out of the tissue, and a convex region has positive
//! curvatures (a sphere of radius R: k1 = k2 = 1/R, H = 1/R, K = 1/R²).

use crate::geometry::vec::{add, cross, dot, normalize, scale, sub, triangle_area};
use crate::mesh::TissueMesh;
use crate::mesh::topology::Topology;

/// Per-vertex curvature of a surface; all vectors are indexed like `vertices`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceCurvature {
    /// The surface's vertices (mesh indices), ascending.
    pub vertices: Vec<u32>,
    /// Unit outward vertex normals.
    pub normals: Vec<[f64; 3]>,
    /// Maximal principal curvature k1, 1/µm.
    pub k1: Vec<f64>,
    /// Minimal principal curvature k2 ≤ k1, 1/µm.
    pub k2: Vec<f64>,
    /// Unit principal direction of k1 (tangent).
    pub direction1: Vec<[f64; 3]>,
    /// Unit principal direction of k2, `normal × direction1`.
    pub direction2: Vec<[f64; 3]>,
}

impl SurfaceCurvature {
    /// Mean curvature (k1 + k2) / 2 of surface vertex `i`.
    pub fn mean(&self, i: usize) -> f64 {
        0.5 * (self.k1[i] + self.k2[i])
    }

    /// Gaussian curvature k1·k2 of surface vertex `i`.
    pub fn gaussian(&self, i: usize) -> f64 {
        self.k1[i] * self.k2[i]
    }
}

/// Curvature of the outer surface of `mesh` (its epidermal triangles, oriented outward).
pub fn outer_surface_curvature(mesh: &TissueMesh, topo: &Topology) -> SurfaceCurvature {
    let triangles: Vec<[u32; 3]> = topo
        .epidermal_triangles
        .iter()
        .map(|&t| mesh.triangles[t as usize])
        .collect();
    surface_curvature(&mesh.vertices, &triangles)
}

/// A second fundamental form (ku, kuv, kv) in some orthonormal tangent frame.
type Tensor = [f64; 3];

/// Curvature of the surface made of `triangles` (consistently oriented, normals outward).
pub fn surface_curvature(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> SurfaceCurvature {
    let mut local = vec![u32::MAX; positions.len()];
    for tri in triangles {
        for &v in tri {
            local[v as usize] = 0;
        }
    }
    let mut vertices = Vec::new();
    for (v, slot) in local.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = vertices.len() as u32;
            vertices.push(v as u32);
        }
    }
    let faces: Vec<[usize; 3]> = triangles
        .iter()
        .map(|t| t.map(|v| local[v as usize] as usize))
        .collect();
    let points: Vec<[f64; 3]> = vertices.iter().map(|&v| positions[v as usize]).collect();
    let normals = vertex_normals(&points, &faces);
    let frames = tangent_frames(&points, &faces, &normals);
    let mut tensors = vec![[0.0; 3]; points.len()];
    let mut weights = vec![0.0; points.len()];
    for face in &faces {
        let p = face.map(|v| points[v]);
        let Some((fu, fv, tensor)) = face_tensor(p, face.map(|v| normals[v])) else {
            continue;
        };
        let w = triangle_area(p[0], p[1], p[2]) / 3.0;
        for &v in face {
            let projected = project_tensor(fu, fv, tensor, frames[v].0, frames[v].1);
            tensors[v] = add(tensors[v], scale(projected, w));
            weights[v] += w;
        }
    }
    let mut out = SurfaceCurvature {
        vertices,
        normals,
        ..SurfaceCurvature::default()
    };
    for (v, (tensor, w)) in tensors.iter().zip(&weights).enumerate() {
        let t = if *w > 0.0 {
            scale(*tensor, 1.0 / w)
        } else {
            [0.0; 3]
        };
        let (k1, k2, d1) = principal(t, frames[v].0, frames[v].1);
        out.k1.push(k1);
        out.k2.push(k2);
        out.direction1.push(d1);
        out.direction2.push(cross(out.normals[v], d1));
    }
    out
}

/// Vertex normals with Max's weights: Σ over corners of (a × b) / (|a|²·|b|²).
fn vertex_normals(points: &[[f64; 3]], faces: &[[usize; 3]]) -> Vec<[f64; 3]> {
    let mut normals = vec![[0.0; 3]; points.len()];
    for f in faces {
        for k in 0..3 {
            let a = sub(points[f[(k + 1) % 3]], points[f[k]]);
            let b = sub(points[f[(k + 2) % 3]], points[f[k]]);
            let d = dot(a, a) * dot(b, b);
            if d > 0.0 {
                normals[f[k]] = add(normals[f[k]], scale(cross(a, b), 1.0 / d));
            }
        }
    }
    normals.into_iter().map(normalize).collect()
}

/// An orthonormal tangent frame (u, v) per vertex with u × v = normal.
fn tangent_frames(
    points: &[[f64; 3]],
    faces: &[[usize; 3]],
    normals: &[[f64; 3]],
) -> Vec<([f64; 3], [f64; 3])> {
    let mut frames = vec![([0.0; 3], [0.0; 3]); points.len()];
    for f in faces {
        for k in 0..3 {
            let v = f[k];
            if frames[v].0 == [0.0; 3] {
                let n = normals[v];
                let e = sub(points[f[(k + 1) % 3]], points[v]);
                let u = normalize(sub(e, scale(n, dot(e, n))));
                frames[v] = (u, cross(n, u));
            }
        }
    }
    frames
}

/// The second fundamental form of a face in its frame (u along edge 0, v = n × u), by
/// least squares on the normal differences along its edges; `None` when degenerate.
fn face_tensor(p: [[f64; 3]; 3], n: [[f64; 3]; 3]) -> Option<([f64; 3], [f64; 3], Tensor)> {
    let edges = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])];
    let dn = [sub(n[2], n[1]), sub(n[0], n[2]), sub(n[1], n[0])];
    let u = normalize(edges[0]);
    let face_normal = cross(edges[0], edges[1]);
    let v = normalize(cross(face_normal, u));
    if u == [0.0; 3] || v == [0.0; 3] {
        return None;
    }
    let (mut m, mut w) = ([0.0; 3], [[0.0; 3]; 3]);
    for (e, d) in edges.iter().zip(&dn) {
        let (eu, ev) = (dot(*e, u), dot(*e, v));
        let (du, dv) = (dot(*d, u), dot(*d, v));
        w[0][0] += eu * eu;
        w[0][1] += eu * ev;
        w[2][2] += ev * ev;
        m[0] += du * eu;
        m[1] += du * ev + dv * eu;
        m[2] += dv * ev;
    }
    w[1][1] = w[0][0] + w[2][2];
    w[1][0] = w[0][1];
    w[1][2] = w[0][1];
    w[2][1] = w[0][1];
    solve3(w, m).map(|x| (u, v, x))
}

/// Solves the 3×3 system `a·x = b` by Cramer's rule; `None` when singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = dot(a[0], cross(a[1], a[2]));
    let scale_ref = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
    if det.abs() <= 1e-14 * scale_ref.powi(3) || det == 0.0 {
        return None;
    }
    let col = |k: usize, m: [[f64; 3]; 3]| -> [[f64; 3]; 3] {
        let mut r = m;
        for (row, bi) in r.iter_mut().zip(b) {
            row[k] = bi;
        }
        r
    };
    let d = |m: [[f64; 3]; 3]| dot(m[0], cross(m[1], m[2]));
    Some([d(col(0, a)) / det, d(col(1, a)) / det, d(col(2, a)) / det])
}

/// Rotates the frame (u, v) about u × v × `normal` so that its normal becomes `normal`.
fn rotate_frame(u: [f64; 3], v: [f64; 3], normal: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let old = cross(u, v);
    let ndot = dot(old, normal);
    if ndot <= -1.0 {
        return (scale(u, -1.0), scale(v, -1.0));
    }
    let perp = sub(normal, scale(old, ndot));
    let dperp = scale(add(old, normal), 1.0 / (1.0 + ndot));
    (
        sub(u, scale(dperp, dot(perp, u))),
        sub(v, scale(dperp, dot(perp, v))),
    )
}

/// Re-expresses `tensor` given in frame (ou, ov) in the frame (nu, nv).
fn project_tensor(
    ou: [f64; 3],
    ov: [f64; 3],
    tensor: Tensor,
    nu: [f64; 3],
    nv: [f64; 3],
) -> Tensor {
    let (ru, rv) = rotate_frame(nu, nv, cross(ou, ov));
    let (u1, v1, u2, v2) = (dot(ru, ou), dot(ru, ov), dot(rv, ou), dot(rv, ov));
    let [ku, kuv, kv] = tensor;
    [
        ku * u1 * u1 + 2.0 * kuv * u1 * v1 + kv * v1 * v1,
        ku * u1 * u2 + kuv * (u1 * v2 + u2 * v1) + kv * v1 * v2,
        ku * u2 * u2 + 2.0 * kuv * u2 * v2 + kv * v2 * v2,
    ]
}

/// Eigenvalues k1 ≥ k2 of `tensor` in frame (u, v) and the unit direction of k1.
fn principal(tensor: Tensor, u: [f64; 3], v: [f64; 3]) -> (f64, f64, [f64; 3]) {
    let [ku, kuv, kv] = tensor;
    let mean = 0.5 * (ku + kv);
    let half_diff = 0.5 * (ku - kv);
    let radius = half_diff.hypot(kuv);
    let (k1, k2) = (mean + radius, mean - radius);
    let (x, y) = if kuv.abs() > 1e-14 * radius.max(f64::MIN_POSITIVE) {
        (kuv, k1 - ku)
    } else if ku >= kv {
        (1.0, 0.0)
    } else {
        (0.0, 1.0)
    };
    (k1, k2, normalize(add(scale(u, x), scale(v, y))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_meshes::{capped_cylinder, icosphere};

    #[test]
    fn sphere_has_constant_curvature_one_over_r() {
        let r = 3.0;
        let mesh = icosphere(r, [2.0, 1.0, -1.0], 4, 5);
        let c = outer_surface_curvature(&mesh, &mesh.topology());
        assert_eq!(c.vertices.len(), mesh.vertices.len());
        let (mut worst_h, mut worst_k) = (0.0f64, 0.0f64);
        for i in 0..c.vertices.len() {
            worst_h = worst_h.max((c.mean(i) * r - 1.0).abs());
            worst_k = worst_k.max((c.gaussian(i) * r * r - 1.0).abs());
            let p = sub(mesh.vertices[c.vertices[i] as usize], [2.0, 1.0, -1.0]);
            assert!(dot(c.normals[i], normalize(p)) > 1.0 - 1e-9);
        }
        assert!(worst_h < 0.02, "mean curvature relative error {worst_h}");
        assert!(
            worst_k < 0.04,
            "Gaussian curvature relative error {worst_k}"
        );
    }

    #[test]
    fn cylinder_has_principal_curvatures_one_over_r_and_zero() {
        let (r, around, rings) = (2.0, 48, 10);
        let mesh = capped_cylinder(r, 6.0, around, rings);
        let c = outer_surface_curvature(&mesh, &mesh.topology());
        let mut checked = 0;
        for i in 0..c.vertices.len() {
            let v = c.vertices[i];
            let ring = v / around;
            // Away from the caps (their rims are creases).
            if v >= around * (rings + 1) || !(2..=rings - 2).contains(&ring) {
                continue;
            }
            assert!((c.k1[i] - 1.0 / r).abs() < 1e-6, "k1 {}", c.k1[i]);
            assert!(c.k2[i].abs() < 1e-6, "k2 {}", c.k2[i]);
            assert!((c.mean(i) - 0.5 / r).abs() < 1e-6 && c.gaussian(i).abs() < 1e-6);
            assert!(
                c.direction1[i][2].abs() < 1e-6,
                "k1 direction is circumferential"
            );
            assert!(
                c.direction2[i][2].abs() > 1.0 - 1e-6,
                "k2 direction is axial"
            );
            checked += 1;
        }
        assert_eq!(checked, 7 * around as usize);
    }
}
