//! Geometric properties of a [`TissueMesh`] (issue 4 §4): per cell its volume (divergence
//! theorem over its outward-oriented surface), surface area, volume centroid and number of
//! neighbours; per wall (label pair) its area and area-weighted unit normal. The outer
//! surface curvature is in [`crate::mesh::curvature`].

use crate::geometry::vec::{add, cross, dot, norm, normalize, scale, sub, triangle_cross};
use crate::mesh::TissueMesh;
use crate::mesh::topology::{EXTERIOR_INDEX, Topology};

/// Geometric properties of one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellGeometry {
    /// The cell label.
    pub label: u32,
    /// Enclosed volume, µm³ (signed: negative for an inward-oriented surface).
    pub volume: f64,
    /// Surface area, µm².
    pub area: f64,
    /// Volume centroid, µm.
    pub barycenter: [f64; 3],
    /// Number of neighbouring cells (the exterior excluded).
    pub neighbors: usize,
    /// Whether the cell touches the exterior.
    pub epidermal: bool,
    /// Number of triangles of its surface.
    pub triangles: usize,
}

/// Geometric properties of one wall.
#[derive(Debug, Clone, PartialEq)]
pub struct WallGeometry {
    /// The wall's label pair as in [`Topology::walls`] (`[c, exterior]` or `[a, b]`, a < b).
    pub labels: [u32; 2],
    /// Area, µm².
    pub area: f64,
    /// Area-weighted mean unit normal, pointing from `labels[0]` into `labels[1]`.
    pub normal: [f64; 3],
    /// Area-weighted mean of the triangle centres, µm.
    pub centre: [f64; 3],
    /// Number of triangles.
    pub triangles: usize,
}

/// Signed volume enclosed by `triangles`, the surface of cell `label`: the divergence
/// theorem over the triangles oriented out of the cell (the convention on [`TissueMesh`]),
/// relative to the cell's first vertex for precision. Positive for an outward-oriented
/// closed surface, negative for an inward one. The crate's one cell volume: the invariants,
/// the cell geometry and the quality estimators use it.
pub fn signed_cell_volume(mesh: &TissueMesh, label: u32, triangles: &[u32]) -> f64 {
    let origin = cell_origin(mesh, triangles);
    triangles
        .iter()
        .map(|&t| volume6(outward_points(mesh, t, label, origin)))
        .sum::<f64>()
        / 6.0
}

/// The first vertex of the first triangle (the origin of a cell's volume sums).
fn cell_origin(mesh: &TissueMesh, triangles: &[u32]) -> [f64; 3] {
    triangles.first().map_or([0.0; 3], |&t| {
        mesh.vertices[mesh.triangles[t as usize][0] as usize]
    })
}

/// The points of triangle `t` oriented out of `label`, relative to `origin`.
fn outward_points(mesh: &TissueMesh, t: u32, label: u32, origin: [f64; 3]) -> [[f64; 3]; 3] {
    mesh.triangle_outward_from(t as usize, label)
        .map(|v| sub(mesh.vertices[v as usize], origin))
}

/// Six times the signed volume of the tetrahedron of the origin and triangle pqr.
fn volume6([p, q, r]: [[f64; 3]; 3]) -> f64 {
    dot(p, cross(q, r))
}

/// Properties of every cell, in the order of [`Topology::cell_labels`].
pub fn cell_geometry(mesh: &TissueMesh, topo: &Topology) -> Vec<CellGeometry> {
    topo.cell_triangles
        .rows()
        .enumerate()
        .map(|(i, triangles)| {
            let label = topo.cell_labels[i];
            let origin = cell_origin(mesh, triangles);
            let volume = signed_cell_volume(mesh, label, triangles);
            let (mut area, mut moment) = (0.0, [0.0; 3]);
            let mut epidermal = false;
            for &t in triangles {
                let [p, q, r] = outward_points(mesh, t, label, origin);
                moment = add(moment, scale(add(add(p, q), r), volume6([p, q, r]) / 24.0));
                area += 0.5 * norm(triangle_cross(p, q, r));
                epidermal |= topo.triangle_cell_indices[t as usize][1] == EXTERIOR_INDEX;
            }
            let barycenter = if volume != 0.0 {
                add(origin, scale(moment, 1.0 / volume))
            } else {
                origin
            };
            CellGeometry {
                label,
                volume,
                area,
                barycenter,
                neighbors: topo.cell_neighbors(i).len(),
                epidermal,
                triangles: triangles.len(),
            }
        })
        .collect()
}

/// Properties of every wall, in the order of [`Topology::walls`].
pub fn wall_geometry(mesh: &TissueMesh, topo: &Topology) -> Vec<WallGeometry> {
    topo.wall_triangles
        .rows()
        .zip(&topo.walls)
        .map(|(triangles, &labels)| {
            let (mut area, mut normal_sum, mut centre) = (0.0, [0.0; 3], [0.0; 3]);
            for &t in triangles {
                let [p, q, r] = mesh.triangle_points(t as usize);
                let c = triangle_cross(p, q, r);
                let a = 0.5 * norm(c);
                let sign = if mesh.triangle_cells[t as usize][0] == labels[0] {
                    1.0
                } else {
                    -1.0
                };
                normal_sum = add(normal_sum, scale(c, sign));
                area += a;
                centre = add(centre, scale(add(add(p, q), r), a / 3.0));
            }
            WallGeometry {
                labels,
                area,
                normal: normalize(normal_sum),
                centre: if area > 0.0 {
                    scale(centre, 1.0 / area)
                } else {
                    centre
                },
                triangles: triangles.len(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_meshes::{capped_cylinder, icosphere, two_cubes};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn two_cubes_volumes_areas_centroids_and_walls() {
        let mesh = two_cubes();
        let topo = mesh.topology();
        let cells = cell_geometry(&mesh, &topo);
        assert_eq!(cells.len(), 2);
        for (c, x) in cells.iter().zip([0.5, 1.5]) {
            assert!(close(c.volume, 1.0, 1e-12) && close(c.area, 6.0, 1e-12));
            assert!(close(c.barycenter[0], x, 1e-12) && close(c.barycenter[1], 0.5, 1e-12));
            assert!(close(c.barycenter[2], 0.5, 1e-12));
            assert_eq!((c.neighbors, c.epidermal, c.triangles), (1, true, 12));
        }
        let walls = wall_geometry(&mesh, &topo);
        let shared = walls.iter().find(|w| w.labels == [2, 3]).unwrap();
        assert!(close(shared.area, 1.0, 1e-12));
        assert!(close(shared.normal[0], 1.0, 1e-12));
        assert!(close(shared.centre[0], 1.0, 1e-12) && close(shared.centre[2], 0.5, 1e-12));
        let outer = walls.iter().find(|w| w.labels == [2, 1]).unwrap();
        assert!(close(outer.area, 5.0, 1e-12));
        // The outer wall of cube 2 is its surface minus the +x face: mean normal −x.
        assert!(close(outer.normal[0], -1.0, 1e-12));
    }

    #[test]
    fn sphere_and_cylinder_converge_to_analytic_values() {
        let r = 3.0;
        let sphere = icosphere(r, [1.0, -2.0, 4.0], 4, 9);
        let cell = &cell_geometry(&sphere, &sphere.topology())[0];
        let pi = std::f64::consts::PI;
        assert!(
            close(cell.volume, 4.0 / 3.0 * pi * r * r * r, 5e-3),
            "{}",
            cell.volume
        );
        assert!(close(cell.area, 4.0 * pi * r * r, 5e-3), "{}", cell.area);
        for (k, c) in [1.0, -2.0, 4.0].iter().enumerate() {
            assert!((cell.barycenter[k] - c).abs() < 1e-9);
        }
        let (radius, height, n) = (2.0, 5.0, 64u32);
        let cyl = capped_cylinder(radius, height, n, 10);
        let cell = &cell_geometry(&cyl, &cyl.topology())[0];
        // Inscribed regular n-gon prism: exact volume (n/2)·r²·sin(2π/n)·h.
        let polygon = 0.5 * f64::from(n) * radius * radius * (2.0 * pi / f64::from(n)).sin();
        assert!(close(cell.volume, polygon * height, 1e-12));
        assert!(close(cell.barycenter[2], height / 2.0, 1e-12));
    }
}
