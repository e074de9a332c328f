//! Dualization of the closed adjacency complex (reference §4) into a polyhedral cell
//! complex: one dual vertex per tetrahedron, one dual edge per triangle, one polygonal
//! interface per edge (edges (c, E) give the outer wall of c), one cell per vertex.
//!
//! Dual vertex positions:
//! - inner tetrahedron: its circumcenter when inside; otherwise, on the face opposite the
//!   most negative barycentric weight (the reference uses a fixed face, a [BUG]), the face's
//!   circumcenter when inside the face, else the midpoint of the edge opposite its obtuse
//!   angle. A point so placed on the boundary is then moved a fraction
//!   [`DualOptions::boundary_shrink`] towards the tetrahedron's centroid, so that the dual
//!   vertices of distinct tetrahedra (disjoint interiors) never coincide;
//! - exterior tetrahedron (p, q, r, E): the circumcenter of pqr (same fallback, shrunk
//!   towards pqr's centroid), pushed along the outward normal onto the tissue surface: the
//!   distance d to the first background sample along the normal is measured on the image
//!   (every half voxel, up to [`DualOptions::surface_search`]) and the point moves by
//!   ½·(1 − tanh(2·(d − 5)))·d, the reference's sigmoid around 5 µm (here measured on the
//!   image instead of a marching-cubes surface);
//! - cell-corner constraint: a dual vertex whose cells (the exterior as the background
//!   label) form an image corner 4-tuple is moved to the image corner position.

use std::collections::HashMap;

use super::AdjacencyComplex;
use super::closed::{ClosedComplex, close_with_exterior, edge_rings};
use super::mask::TissueMask;
use crate::analysis::Corner;
use crate::complex::{IncidenceComplex, cell_complex};
use crate::geometry::vec::{
    Vec3, add, centroid, distance, dot, normalize, scale, sub, tetra_circumcenter,
    tetra_signed_volume, triangle_cross,
};
use crate::image::LabelVolume;
use crate::{Error, ErrorKind, Result};

/// Parameters of the dualization.
#[derive(Debug, Clone, PartialEq)]
pub struct DualOptions {
    /// Move dual vertices matching an image corner 4-tuple to the corner (reference: true).
    pub cell_corner_constraint: bool,
    /// Push exterior dual vertices onto the tissue surface (reference: true).
    pub surface_push: bool,
    /// How far (µm) to look for the tissue surface along the outward normal (10).
    pub surface_search: f64,
    /// Centre (µm) of the sigmoid damping the push (reference: 5).
    pub push_sigmoid_center: f64,
    /// Fraction of the way towards the centroid a dual vertex placed on its simplex's
    /// boundary is moved (0.1).
    pub boundary_shrink: f64,
}

impl Default for DualOptions {
    fn default() -> Self {
        DualOptions {
            cell_corner_constraint: true,
            surface_push: true,
            surface_search: 10.0,
            push_sigmoid_center: 5.0,
            boundary_shrink: 0.1,
        }
    }
}

/// The polyhedral dual of an adjacency complex.
#[derive(Debug, Clone, PartialEq)]
pub struct DualComplex {
    /// Cell complex: degree 0 the dual vertices, 1 the junction edges, 2 the interfaces,
    /// 3 the cells (ids = labels; the last one is the exterior, id = background label).
    pub complex: IncidenceComplex,
    /// Dual vertex positions, µm.
    pub positions: Vec<Vec3>,
    /// Labels [a, b] of each interface: its vertex cycle turns counter-clockwise about the
    /// normal pointing out of a into b; b may be the exterior label, a never is.
    pub face_cells: Vec<[u32; 2]>,
    /// The sorted labels of the 4 cells (exterior included) meeting at each dual vertex.
    pub vertex_cells: Vec<[u32; 4]>,
    /// The exterior (background) label.
    pub exterior: u32,
}

impl DualComplex {
    /// Vertex cycle of interface `face`.
    pub fn face_cycle(&self, face: u32) -> Vec<u32> {
        self.complex.face_vertex_cycle(face)
    }
}

/// Barycentric weights of p in triangle abc, ∝ sin 2α at each vertex for the circumcenter.
fn triangle_circumcenter_inside(a: Vec3, b: Vec3, c: Vec3) -> Option<Vec3> {
    let angle = |p: Vec3, q: Vec3, r: Vec3| {
        let (u, v) = (normalize(sub(q, p)), normalize(sub(r, p)));
        dot(u, v).clamp(-1.0, 1.0).acos()
    };
    let w = [angle(a, b, c), angle(b, c, a), angle(c, a, b)].map(|x| (2.0 * x).sin());
    let total: f64 = w.iter().sum();
    if w.iter().all(|&x| x > 0.0) && total > 0.0 {
        Some(scale(
            add(add(scale(a, w[0]), scale(b, w[1])), scale(c, w[2])),
            1.0 / total,
        ))
    } else {
        None
    }
}

/// Circumcenter of abc if inside, else the midpoint of the edge opposite the obtuse angle;
/// a point not strictly inside is shrunk towards the centroid by `shrink`.
fn triangle_dual_point(a: Vec3, b: Vec3, c: Vec3, shrink: f64) -> Vec3 {
    if let Some(p) = triangle_circumcenter_inside(a, b, c) {
        return p;
    }
    let angle_cos = |p: Vec3, q: Vec3, r: Vec3| dot(sub(q, p), sub(r, p));
    let mid = if angle_cos(a, b, c) <= 0.0 {
        scale(add(b, c), 0.5)
    } else if angle_cos(b, c, a) <= 0.0 {
        scale(add(c, a), 0.5)
    } else {
        scale(add(a, b), 0.5)
    };
    let g = centroid([a, b, c]);
    add(mid, scale(sub(g, mid), shrink))
}

/// Dual point of an inner tetrahedron (see the module comment).
fn tetra_dual_point(p: [Vec3; 4], shrink: f64) -> Vec3 {
    let g = centroid(p);
    let Some(c) = tetra_circumcenter(p[0], p[1], p[2], p[3]) else {
        return g;
    };
    let volume = tetra_signed_volume(p[0], p[1], p[2], p[3]);
    let weights: Vec<f64> = (0..4)
        .map(|i| {
            let mut q = p;
            q[i] = c;
            tetra_signed_volume(q[0], q[1], q[2], q[3]) / volume
        })
        .collect();
    let (worst, &lowest) = weights
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))
        .expect("four weights");
    if lowest > 0.0 {
        return c;
    }
    let face: Vec<Vec3> = (0..4).filter(|&i| i != worst).map(|i| p[i]).collect();
    let on_face = triangle_dual_point(face[0], face[1], face[2], 0.0);
    add(on_face, scale(sub(g, on_face), shrink))
}

/// Distance along `n` from `x` to the first non-tissue sample (0 when x is not in the
/// tissue), or `None` within `search` µm.
fn distance_to_surface(mask: &TissueMask, x: Vec3, n: Vec3, search: f64) -> Option<f64> {
    if !mask.is_tissue(x) {
        return Some(0.0);
    }
    let step = 0.5 * mask.min_voxel_size();
    let mut d = step;
    while d <= search {
        if !mask.is_tissue(add(x, scale(n, d))) {
            return Some(d - 0.5 * step);
        }
        d += step;
    }
    None
}

/// Positions of the dual vertices of every tetrahedron of `closed`.
fn dual_positions(
    closed: &ClosedComplex,
    positions: &[Vec3],
    mask: &TissueMask,
    options: &DualOptions,
) -> Vec<Vec3> {
    closed
        .tetrahedra
        .iter()
        .map(|t| {
            if t[3] != closed.exterior {
                return tetra_dual_point(t.map(|v| positions[v as usize]), options.boundary_shrink);
            }
            let [a, b, c] = [t[0], t[1], t[2]].map(|v| positions[v as usize]);
            let x = triangle_dual_point(a, b, c, options.boundary_shrink);
            if !options.surface_push {
                return x;
            }
            let n = normalize(triangle_cross(a, b, c));
            match distance_to_surface(mask, x, n, options.surface_search) {
                Some(d) => {
                    let s = 0.5 * (1.0 - (2.0 * (d - options.push_sigmoid_center)).tanh());
                    add(x, scale(n, s * d))
                }
                None => x,
            }
        })
        .collect()
}

/// Dualizes `complex` (inner tetrahedra of the cells) into a polyhedral cell complex, using
/// the tissue of `volume` for the exterior push and the image `corners` for the cell-corner
/// constraint.
pub fn dualize(
    complex: &AdjacencyComplex,
    volume: &LabelVolume,
    corners: &[Corner],
    options: &DualOptions,
) -> Result<DualComplex> {
    if complex.tetrahedra.is_empty() {
        return Err(super::carve::no_tetrahedra_error("nothing to dualize"));
    }
    let exterior_label = volume.background();
    let closed = close_with_exterior(complex)?;
    let rings = edge_rings(&closed)?;
    let mask = TissueMask::new(volume, 0.0);
    let mut positions = dual_positions(&closed, &complex.positions, &mask, options);
    let label = |v: u32| {
        if v == closed.exterior {
            exterior_label
        } else {
            complex.labels[v as usize]
        }
    };
    let vertex_cells: Vec<[u32; 4]> = closed
        .tetrahedra
        .iter()
        .map(|t| {
            let mut l = t.map(label);
            l.sort_unstable();
            l
        })
        .collect();
    if options.cell_corner_constraint {
        let image: HashMap<[u32; 4], Vec3> =
            corners.iter().map(|c| (c.labels, c.position)).collect();
        for (p, key) in positions.iter_mut().zip(&vertex_cells) {
            if let Some(&corner) = image.get(key) {
                *p = corner;
            }
        }
    }
    let faces: Vec<Vec<u32>> = rings.iter().map(|r| r.tetrahedra.clone()).collect();
    let face_cells: Vec<[u32; 2]> = rings.iter().map(|r| r.edge.map(label)).collect();
    let cell_count = complex.positions.len() + 1;
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); cell_count];
    for (f, r) in rings.iter().enumerate() {
        for v in r.edge {
            cells[v as usize].push(f as u32);
        }
    }
    let mut cell_complex = cell_complex(positions.len(), &faces, &cells)?;
    let mut ids = complex.labels.clone();
    ids.push(exterior_label);
    cell_complex.set_ids(3, ids)?;
    check_distinct_positions(&positions)?;
    Ok(DualComplex {
        complex: cell_complex,
        positions,
        face_cells,
        vertex_cells,
        exterior: exterior_label,
    })
}

/// Fails when two positions coincide exactly or one is not finite.
pub fn check_distinct_positions(positions: &[Vec3]) -> Result<()> {
    if let Some(p) = positions.iter().find(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(Error::new(
            ErrorKind::Algorithm,
            format!("vertex at non-finite position {p:?}"),
        ));
    }
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (positions[i], positions[j]);
        a[0].total_cmp(&b[0])
            .then(a[1].total_cmp(&b[1]))
            .then(a[2].total_cmp(&b[2]))
    });
    for w in order.windows(2) {
        if distance(positions[w[0]], positions[w[1]]) == 0.0 {
            return Err(Error::new(
                ErrorKind::Algorithm,
                format!(
                    "vertices {} and {} share position {:?}",
                    w[0], w[1], positions[w[0]]
                ),
            ));
        }
    }
    Ok(())
}
