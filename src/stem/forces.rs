//! The force terms of the STEM optimization (reference §5), one function per term, and
//! their weighted sum per vertex.
//!
//! Every term reads the current positions only, so the forces of all vertices are computed
//! in parallel and do not depend on the thread count. Terms respect the feature skeleton
//! ([`super::skeleton`]): corners do not move, junction-line vertices are smoothed along
//! their line only, wall vertices within their wall. Departures from the reference, which
//! smooths every vertex with all its neighbours:
//! - Taubin smoothing of a junction vertex uses its two line neighbours, so smoothing does
//!   not drag junction lines into the walls (the reference relies on the junction
//!   Laplacian to pull them back);
//! - planarization adds one pull per wall a vertex belongs to (the reference adds one per
//!   incident triangle, which makes its weight grow with the valence), and fits the wall
//!   plane by the area-weighted covariance of the wall (nalgebra eigen decomposition)
//!   instead of the mean triangle normal;
//! - regularization pulls each wall vertex towards the apex that would make each of its
//!   triangles equilateral (same fixed point as the reference's gradient of Σ sin α);
//! - image attachment (new): wall vertices towards the image boundary of the same two
//!   labels, junction vertices towards the image junction line of the same three labels.

use super::skeleton::{Skeleton, VertexKind};
use crate::geometry::vec::{Vec3, add, cross, dot, norm, normalize, scale, sub, triangle_area};
use crate::mesh::{TissueMesh, Topology};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rayon::prelude::*;

/// The weights of the force terms (reference keys in parentheses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceWeights {
    /// Taubin smoothing (`taubin_smoothing`).
    pub taubin: f64,
    /// Laplacian along junction lines (`laplacian`).
    pub laplacian: f64,
    /// Planarization of the walls between two cells (`planarization`).
    pub planarization: f64,
    /// Planarization of each cell's outer wall (`epidermis_planarization`).
    pub epidermis_planarization: f64,
    /// Convexity of the outer surface (`convexity`).
    pub convexity: f64,
    /// Triangle regularization (`regularization`; ramped from 0 to this value).
    pub regularization: f64,
    /// Attachment to the image boundaries (new; default 1: image accuracy after STEM
    /// seg_2_ok 0.925 → 0.930, p194-t2 0.895 → 0.901 against 0.5, the mean of the ten
    /// estimators within 0.002, the convexity 0.014 lower).
    pub image: f64,
}

/// Where the image says a vertex should be: implemented by the image boundary index
/// ([`super::image_target::ImageBoundary`]) and by analytic shapes in tests.
pub trait AttachTargets: Sync {
    /// The target of a wall vertex between labels `pair` at `x`, if any within
    /// `max_distance`.
    fn wall(&self, pair: [u32; 2], x: Vec3, max_distance: f64) -> Option<Vec3>;
    /// The target of a junction vertex of labels `triple` at `x`, if any within
    /// `max_distance`.
    fn junction(&self, triple: [u32; 3], x: Vec3, max_distance: f64) -> Option<Vec3>;
    /// The target of an outer-wall vertex of `cell` at `x` with outward unit normal `n`:
    /// where the ray along `n` (or against it, when `x` is outside the tissue) meets the
    /// boundary of `cell` with the background. Default: none (the nearest-point
    /// [`AttachTargets::wall`] target serves).
    fn outer_wall(&self, _cell: u32, _x: Vec3, _n: Vec3) -> Option<Vec3> {
        None
    }
}

/// A fitted plane: a point and a unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point of the plane (the area-weighted centroid).
    pub origin: Vec3,
    /// Unit normal (any orientation).
    pub normal: Vec3,
}

/// The least-squares plane of a set of triangles (area-weighted covariance of the
/// triangles as surfaces, smallest eigenvector); None when the area is zero.
pub fn fit_plane(triangles: impl Iterator<Item = [Vec3; 3]> + Clone) -> Option<Plane> {
    let mut area = 0.0;
    let mut centroid = [0.0; 3];
    for [a, b, c] in triangles.clone() {
        let w = triangle_area(a, b, c);
        area += w;
        for k in 0..3 {
            centroid[k] += w * (a[k] + b[k] + c[k]) / 3.0;
        }
    }
    if area.is_nan() || area <= 0.0 {
        return None;
    }
    let origin = scale(centroid, 1.0 / area);
    let mut cov = Matrix3::<f64>::zeros();
    for [a, b, c] in triangles {
        let w = triangle_area(a, b, c);
        let g = scale(add(add(a, b), c), 1.0 / 3.0);
        // Second moment of a uniform triangle about its centroid: (1/12) Σ (x_i − g)(x_i − g)ᵀ.
        for p in [a, b, c] {
            let d = Vector3::from(sub(p, g));
            cov += d * d.transpose() * (w / 12.0);
        }
        let d = Vector3::from(sub(g, origin));
        cov += d * d.transpose() * w;
    }
    let eigen = SymmetricEigen::new(cov);
    let k = eigen.eigenvalues.imin();
    let n = eigen.eigenvectors.column(k);
    let normal = normalize([n[0], n[1], n[2]]);
    normal
        .iter()
        .all(|c| c.is_finite())
        .then_some(Plane { origin, normal })
}

/// The image targets of one pass: for each vertex, its position and its target (`None`:
/// no image target within reach, or a corner).
///
/// A query costs a few thousand instructions (nearest boundary sample, weighted plane or line
/// fit around it), 70 % of the forces' time on p194-t2, so the optimization queries every
/// vertex only every few passes ([`crate::stem::optimize::OptimizeOptions::attach_every`])
/// and in between slides each wall vertex's last target along with the vertex: the
/// target t₀ found from x₀ is the orthogonal projection of x₀ onto the fitted plane, whose
/// normal is therefore n = (t₀ − x₀)/|t₀ − x₀|, and the target of x is t₀ plus the part of
/// x − x₀ along that plane — the fitted plane's own projection of x (exactly so for a plane
/// fit; a line or centroid fallback slides as if it were one). Junction vertices are
/// queried every pass (a line's direction is not in its offset).
#[derive(Debug, Clone, Default)]
pub struct Attachment {
    found: Vec<Option<(Vec3, Vec3)>>,
}

/// The target of `x` on the plane through `t0` orthogonal to `t0 − x0` (`t0` itself moved
/// by `x − x0` when `x0` is on the target already).
fn slide(x0: Vec3, t0: Vec3, x: Vec3) -> Vec3 {
    let offset = sub(t0, x0);
    let d = sub(x, x0);
    let length = norm(offset);
    if length <= 1e-12 {
        return add(t0, d);
    }
    let n = scale(offset, 1.0 / length);
    add(t0, sub(d, scale(n, dot(d, n))))
}

/// `v` shortened to at most `limit` long.
fn clip(v: Vec3, limit: f64) -> Vec3 {
    let n = norm(v);
    if n > limit { scale(v, limit / n) } else { v }
}

/// The geometry shared by the terms in one iteration: topology, skeleton, fitted planes,
/// cell barycenters.
pub struct ForceField<'a> {
    mesh: &'a TissueMesh,
    topo: &'a Topology,
    skeleton: &'a Skeleton,
    /// The plane of each wall (index as in `Topology::walls`), inner and outer walls.
    planes: Vec<Option<Plane>>,
    /// Barycenter of each cell's vertices (cell index as in `Topology::cell_labels`).
    cell_centres: Vec<Vec3>,
}

impl<'a> ForceField<'a> {
    /// Fits the wall planes and cell centres of `mesh` at its current positions.
    pub fn new(mesh: &'a TissueMesh, topo: &'a Topology, skeleton: &'a Skeleton) -> Self {
        let planes = (0..topo.walls.len())
            .into_par_iter()
            .map(|w| {
                fit_plane(
                    topo.wall_triangles
                        .row(w)
                        .iter()
                        .map(|&t| mesh.triangle_points(t as usize)),
                )
            })
            .collect();
        let cell_centres = (0..topo.cell_labels.len())
            .into_par_iter()
            .map(|c| {
                let tris = topo.cell_triangles.row(c);
                let mut sum = [0.0; 3];
                let mut area = 0.0;
                for &t in tris {
                    let [a, b, x] = mesh.triangle_points(t as usize);
                    let w = triangle_area(a, b, x);
                    sum = add(sum, scale(add(add(a, b), x), w / 3.0));
                    area += w;
                }
                if area > 0.0 {
                    scale(sum, 1.0 / area)
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        ForceField {
            mesh,
            topo,
            skeleton,
            planes,
            cell_centres,
        }
    }

    /// The smoothing neighbours of `v`: every neighbour for a wall vertex, the two line
    /// neighbours for a junction vertex, none for a corner.
    fn smoothing_neighbors(&self, v: usize) -> &[u32] {
        match self.skeleton.kind(v) {
            VertexKind::Wall => self.topo.vertex_neighbors.row(v),
            VertexKind::Junction => self.skeleton.line_neighbors.row(v),
            VertexKind::Corner => &[],
        }
    }

    /// The Gaussian-weighted umbrella operator at `v` over positions `x` (σ = `sigma`).
    fn umbrella(&self, x: &[Vec3], v: usize, sigma: f64) -> Vec3 {
        let nbrs = self.smoothing_neighbors(v);
        let mut sum = [0.0; 3];
        let mut weights = 0.0;
        for &j in nbrs {
            let d = sub(x[j as usize], x[v]);
            let w = (-dot(d, d) / (sigma * sigma)).exp();
            sum = add(sum, scale(d, w));
            weights += w;
        }
        if weights > 0.0 {
            scale(sum, 1.0 / weights)
        } else {
            [0.0; 3]
        }
    }

    /// Taubin smoothing of every vertex (reference: λ = 0.33 then μ = −0.34 on the
    /// displaced positions, Gaussian weights of σ = 10 µm).
    pub fn taubin(&self, sigma: f64) -> Vec<Vec3> {
        let x = &self.mesh.vertices;
        let first: Vec<Vec3> = (0..x.len())
            .into_par_iter()
            .map(|v| scale(self.umbrella(x, v, sigma), 0.33))
            .collect();
        let shifted: Vec<Vec3> = x.iter().zip(&first).map(|(&p, &u)| add(p, u)).collect();
        (0..x.len())
            .into_par_iter()
            .map(|v| add(first[v], scale(self.umbrella(&shifted, v, sigma), -0.34)))
            .collect()
    }

    /// Laplacian along the junction lines: a junction vertex towards the mean of its line
    /// neighbours; an unfixed corner towards the mean of its junction neighbours.
    fn junction_laplacian(&self, v: usize, fixed: bool) -> Vec3 {
        let nbrs = match self.skeleton.kind(v) {
            VertexKind::Wall => return [0.0; 3],
            VertexKind::Junction => self.skeleton.line_neighbors.row(v),
            VertexKind::Corner if fixed => return [0.0; 3],
            VertexKind::Corner => self.skeleton.junction_neighbors.row(v),
        };
        if nbrs.is_empty() {
            return [0.0; 3];
        }
        let x = &self.mesh.vertices;
        let mean = scale(
            nbrs.iter().fold([0.0; 3], |s, &j| add(s, x[j as usize])),
            1.0 / nbrs.len() as f64,
        );
        sub(mean, x[v])
    }

    /// The walls of vertex `v` (indices, ascending, unique).
    fn vertex_walls(&self, v: usize) -> Vec<u32> {
        let mut walls: Vec<u32> = self
            .topo
            .vertex_triangles
            .row(v)
            .iter()
            .map(|&t| self.topo.triangle_walls[t as usize])
            .collect();
        walls.sort_unstable();
        walls.dedup();
        walls
    }

    /// Planarization: towards the plane of each inner wall (`outer` false) or each outer
    /// wall (`outer` true) of `v`, each pull clipped to 1 µm.
    fn planarization(&self, v: usize, walls: &[u32], outer: bool) -> Vec3 {
        let x = self.mesh.vertices[v];
        let mut f = [0.0; 3];
        for &w in walls {
            let is_outer = self.topo.walls[w as usize][1] == self.topo.exterior;
            if is_outer != outer {
                continue;
            }
            if let Some(p) = self.planes[w as usize] {
                let h = dot(sub(x, p.origin), p.normal);
                f = add(f, clip(scale(p.normal, -h), 1.0));
            }
        }
        f
    }

    /// Convexity: for each outer triangle of `v`, if `v` lies below the triangle's centre
    /// seen from its cell's centre, a push outwards (clipped to 1 µm).
    fn convexity(&self, v: usize) -> Vec3 {
        let x = self.mesh.vertices[v];
        let mut f = [0.0; 3];
        for &t in self.topo.vertex_triangles.row(v) {
            let t = t as usize;
            if self.mesh.triangle_cells[t][1] != self.mesh.exterior {
                continue;
            }
            let cell = self.topo.triangle_cell_indices[t][0] as usize;
            let [a, b, c] = self.mesh.triangle_points(t);
            let g = scale(add(add(a, b), c), 1.0 / 3.0);
            let n = normalize(sub(g, self.cell_centres[cell]));
            let p = dot(sub(x, g), n);
            if p < 0.0 {
                f = add(f, clip(scale(n, -p), 1.0));
            }
        }
        f
    }

    /// Regularization of a wall vertex: the mean pull towards the apex that makes each of
    /// its triangles equilateral on the opposite edge.
    fn regularization(&self, v: usize) -> Vec3 {
        if self.skeleton.kind(v) != VertexKind::Wall {
            return [0.0; 3];
        }
        let tris = self.topo.vertex_triangles.row(v);
        let mut f = [0.0; 3];
        for &t in tris {
            let tri = self.mesh.triangles[t as usize];
            let k = tri.iter().position(|&u| u as usize == v).unwrap_or(0);
            let a = self.mesh.vertices[v];
            let b = self.mesh.vertices[tri[(k + 1) % 3] as usize];
            let c = self.mesh.vertices[tri[(k + 2) % 3] as usize];
            let m = scale(add(b, c), 0.5);
            let e = sub(c, b);
            let n = cross(sub(b, a), sub(c, a));
            let d = normalize(cross(n, e));
            if !d.iter().all(|x| x.is_finite()) || norm(d) == 0.0 {
                continue;
            }
            let d = if dot(d, sub(a, m)) < 0.0 {
                scale(d, -1.0)
            } else {
                d
            };
            let apex = add(m, scale(d, 0.5 * 3f64.sqrt() * norm(e)));
            f = add(f, sub(apex, a));
        }
        if tris.is_empty() {
            f
        } else {
            scale(f, 1.0 / tris.len() as f64)
        }
    }

    /// The image target of `v`: on the image boundary of its two labels (wall vertex) or
    /// the image junction line of its three labels (junction vertex).
    fn image_target(
        &self,
        v: usize,
        targets: &dyn AttachTargets,
        max_distance: f64,
    ) -> Option<Vec3> {
        let x = self.mesh.vertices[v];
        let labels = self.topo.vertex_labels.row(v);
        match (self.skeleton.kind(v), labels) {
            (VertexKind::Wall, &[a, b]) if a == self.mesh.exterior || b == self.mesh.exterior => {
                let cell = if a == self.mesh.exterior { b } else { a };
                let n = super::surface::outward_normal(self.mesh, self.topo, v);
                targets
                    .outer_wall(cell, x, n)
                    .or_else(|| targets.wall([a, b], x, max_distance))
            }
            (VertexKind::Wall, &[a, b]) => targets.wall([a, b], x, max_distance),
            (VertexKind::Junction, &[a, b, c]) => targets.junction([a, b, c], x, max_distance),
            _ => None,
        }
    }

    /// The image targets of every vertex for [`ForceField::total`]: queried afresh for
    /// every vertex when `previous` is `None` or for junction vertices, otherwise, for a
    /// wall vertex, the previous target slid along with the vertex (see [`Attachment`]).
    pub fn attachment(
        &self,
        targets: &dyn AttachTargets,
        max_distance: f64,
        previous: Option<&Attachment>,
    ) -> Attachment {
        let x = &self.mesh.vertices;
        let found = (0..x.len())
            .into_par_iter()
            .map(|v| {
                let reuse = previous.filter(|_| self.skeleton.kind(v) == VertexKind::Wall);
                match reuse {
                    Some(p) => p.found[v].map(|(x0, t0)| (x[v], slide(x0, t0, x[v]))),
                    None => self
                        .image_target(v, targets, max_distance)
                        .map(|t| (x[v], t)),
                }
            })
            .collect();
        Attachment { found }
    }

    /// The weighted sum of the terms at every vertex, `taubin` being [`ForceField::taubin`]
    /// and `fixed[v]` marking vertices that must not move (their force is zero).
    pub fn total(
        &self,
        weights: &ForceWeights,
        taubin: &[Vec3],
        fixed: &[bool],
        attachment: Option<&Attachment>,
    ) -> Vec<Vec3> {
        (0..self.mesh.vertices.len())
            .into_par_iter()
            .map(|v| {
                if fixed[v] {
                    return [0.0; 3];
                }
                let walls = self.vertex_walls(v);
                let mut f = scale(taubin[v], weights.taubin);
                let terms = [
                    (weights.laplacian, self.junction_laplacian(v, false)),
                    (weights.planarization, self.planarization(v, &walls, false)),
                    (
                        weights.epidermis_planarization,
                        self.planarization(v, &walls, true),
                    ),
                    (weights.convexity, self.convexity(v)),
                    (weights.regularization, self.regularization(v)),
                ];
                for (w, term) in terms {
                    if w != 0.0 {
                        f = add(f, scale(term, w));
                    }
                }
                if let Some(Some((x, t))) = attachment.map(|a| a.found[v]) {
                    if weights.image != 0.0 {
                        f = add(f, scale(sub(t, x), weights.image));
                    }
                }
                f
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec::distance;

    #[test]
    fn plane_fit_recovers_a_tilted_plane() {
        let n = normalize([1.0, 2.0, 3.0]);
        let u = normalize(cross(n, [1.0, 0.0, 0.0]));
        let w = cross(n, u);
        let o = [1.0, -2.0, 0.5];
        let p = |s: f64, t: f64| add(o, add(scale(u, s), scale(w, t)));
        let tris = [
            [p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)],
            [p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
            [p(2.0, 0.0), p(3.0, 0.5), p(2.5, 2.0)],
        ];
        let plane = fit_plane(tris.iter().copied()).unwrap();
        assert!((dot(plane.normal, n).abs() - 1.0).abs() < 1e-12);
        assert!(dot(sub(plane.origin, o), n).abs() < 1e-12);
    }

    #[test]
    fn a_slid_target_is_the_projection_onto_the_plane_of_the_first() {
        // x0 above the plane z = 1 projects to t0; any x slides to its own projection.
        let (x0, t0) = ([0.3, -0.2, 1.7], [0.3, -0.2, 1.0]);
        let x = [1.1, 0.4, 1.25];
        let t = slide(x0, t0, x);
        assert!(distance(t, [1.1, 0.4, 1.0]) < 1e-12, "{t:?}");
        // A vertex already on its target moves its target with it.
        assert!(distance(slide(t0, t0, x), x) < 1e-12);
    }

    #[test]
    fn a_degenerate_wall_has_no_plane() {
        let z = [0.0; 3];
        assert!(fit_plane([[z, z, z]].into_iter()).is_none());
    }
}
