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
//!   label) form an image corner 4-tuple is moved to the image corner position. The corners
//!   are the analysis corners and the box corners (`analysis::box_corners`, given by
//!   `draco::pipeline::anchor_corners`): where the image box cuts the tissue, the exterior
//!   dual vertices of the cut cells go to the box face, so that the cells reach it instead
//!   of closing where the surface push leaves them (p194-t2, cut by its top stack face:
//!   DRACO-Star image accuracy 0.804 → 0.814, crossing triangle pairs 70 → 16).
//!
//! Star centres: every interface is star-triangulated about the mean of its vertices, except
//! the outer wall of a cell that this would turn inside out. The outer wall of cell c is the
//! ring of its boundary-triangle dual points; where the complex boundary is sharply bent
//! around c (typically a cell at an edge or corner of the image box of a fully tiled image,
//! whose boundary fan folds over two faces of the box), that ring is far from planar, its
//! mean falls inside the cell behind the inner dual vertices and the star folds the cell.
//! Such a wall is centred instead on the apex of its fan: c's own position, pushed along the
//! fan's outward normal like the exterior dual vertices. The apex lies on the complex
//! boundary between the wall's vertices, so the wall follows the boundary. The centres are
//! part of the [`DualComplex`] ([`DualComplex::face_centres`]) and the inversion checks below
//! use them, so they see the surfaces the triangulation produces.
//!
//! Untangling (not in the reference; [`DualOptions::untangle`], on by default): the moves
//! above (circumcenters pulled into their tetrahedra, the surface push, the corner
//! constraint) make walls of neighbouring cells cross, so that cells interpenetrate, which
//! FEM meshers refuse. The dual vertices of crossing star triangles (exact test,
//! `mesh::intersections`) go halfway towards their safe positions (tetrahedron /
//! hull-triangle centroids) each round they are involved, all the way after 3 rounds, for
//! up to 10 rounds. Measured: crossing triangle pairs p194-t2 DRACO 864 → 87, seg_2_ok
//! 265 → 0, the hard synthetic dome 755 → 4, with the mean of the ten quality estimators
//! unchanged (p194-t2 0.835 → 0.836) and the image accuracy 1–3 points lower.

use rayon::prelude::*;
use std::collections::HashMap;

use super::AdjacencyComplex;
use super::closed::{ClosedComplex, close_with_exterior, edge_rings};
use super::mask::TissueMask;
use super::triangulate::add_star;
use crate::analysis::Corner;
use crate::complex::{IncidenceComplex, cell_complex};
use crate::geometry::vec::{
    Vec3, add, centroid, distance, dot, norm, normalize, scale, sub, tetra_circumcenter,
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
    /// Untangle the walls: move the dual vertices of crossing wall triangles towards their
    /// safe positions (tetrahedron / hull-triangle centroids), see `untangle` (default
    /// true; false keeps the reference's placement, whose cells often interpenetrate).
    pub untangle: bool,
}

impl Default for DualOptions {
    fn default() -> Self {
        DualOptions {
            cell_corner_constraint: true,
            surface_push: true,
            surface_search: 10.0,
            push_sigmoid_center: 5.0,
            boundary_shrink: 0.1,
            untangle: true,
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
    /// Dual vertices left at their computed position although they match an image corner,
    /// because the corner would flatten one of their interfaces.
    pub released_corners: usize,
    /// Dual vertices moved to their safe position (tetrahedron or hull-triangle centroid)
    /// because a cell around them came out inside out.
    pub repaired_vertices: usize,
    /// Star centre of each interface, µm: the mean of its vertices, or for a bent outer wall
    /// its apex (see the module comment).
    pub face_centres: Vec<Vec3>,
    /// Whether each interface is an outer wall centred on its apex instead of its vertex
    /// mean (such walls are always star-triangulated).
    pub apex_centred: Vec<bool>,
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
        .par_iter()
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
            push_to_surface(mask, x, n, options)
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
    let mask = TissueMask::new(volume, 0.0);
    let free = dual_positions(&closed, &complex.positions, &mask, options);
    let vertex_cells = vertex_labels(&closed, &complex.labels, exterior_label);
    let (positions, moved) = if options.cell_corner_constraint {
        let mut positions = free.clone();
        let moved = apply_corner_constraint(
            &mut positions,
            &vertex_cells,
            corners,
            options.boundary_shrink,
        );
        (positions, moved)
    } else {
        (free.clone(), vec![false; free.len()])
    };
    let placement = DualPlacement {
        positions,
        free,
        moved,
        constrained: options.cell_corner_constraint,
        safe: safe_positions(&closed, &complex.positions),
        apexes: wall_apexes(&closed, &complex.positions, &mask, options),
        edge_centres: Vec::new(),
    };
    dualize_closed(&closed, &complex.labels, exterior_label, placement, options)
}

/// The sorted labels of the 4 vertices of every tetrahedron of `closed` (the exterior
/// vertices as `exterior_label`).
pub(crate) fn vertex_labels(
    closed: &ClosedComplex,
    labels: &[u32],
    exterior_label: u32,
) -> Vec<[u32; 4]> {
    closed
        .tetrahedra
        .par_iter()
        .map(|t| {
            let mut l = t.map(|v| {
                if closed.is_exterior(v) {
                    exterior_label
                } else {
                    labels[v as usize]
                }
            });
            l.sort_unstable();
            l
        })
        .collect()
}

/// Where the dual vertices of a closed complex go: one entry per tetrahedron.
#[derive(Debug, Clone)]
pub(crate) struct DualPlacement {
    /// Positions with the image constraints applied (µm).
    pub positions: Vec<Vec3>,
    /// Positions before the constraints: where a constrained vertex goes back when its
    /// constraint flattens an interface or turns a cell inside out.
    pub free: Vec<Vec3>,
    /// Which vertices the constraints moved.
    pub moved: Vec<bool>,
    /// Whether constraints were applied (then the constrained vertices that flatten an
    /// interface or invert a cell are released).
    pub constrained: bool,
    /// Fallback positions of the repairs and of the untangling.
    pub safe: Vec<Vec3>,
    /// Apex of the outer wall of each cell (see the module comment), `None` for none.
    pub apexes: Vec<Option<Vec3>>,
    /// Star centres proposed for the interfaces of some complex edges (sorted vertex
    /// pairs): kept when they lie on the outer side of their polygon (a bulging wall) and
    /// keep the star non-degenerate, else the vertex mean is used.
    pub edge_centres: Vec<([u32; 2], Vec3)>,
}

/// Dualizes the closed complex `closed` over the cells `labels` (the exterior vertices as
/// `exterior_label`) with its dual vertices at `placement`: releases the constraints that
/// flatten interfaces or invert cells, repairs inverted cells, untangles crossing walls
/// (`options.untangle`) and builds the cell complex.
pub(crate) fn dualize_closed(
    closed: &ClosedComplex,
    labels: &[u32],
    exterior_label: u32,
    placement: DualPlacement,
    options: &DualOptions,
) -> Result<DualComplex> {
    let DualPlacement {
        mut positions,
        free,
        moved,
        constrained,
        safe,
        apexes,
        edge_centres,
    } = placement;
    let rings = edge_rings(closed)?;
    let label = |v: u32| {
        if closed.is_exterior(v) {
            exterior_label
        } else {
            labels[v as usize]
        }
    };
    let vertex_cells = vertex_labels(closed, labels, exterior_label);
    let faces: Vec<Vec<u32>> = rings.iter().map(|r| r.tetrahedra.clone()).collect();
    let face_edges: Vec<[u32; 2]> = rings.iter().map(|r| r.edge).collect();
    let mut shape = DualShape {
        faces: &faces,
        face_edges: &face_edges,
        exterior: closed.exterior,
        apex: vec![None; faces.len()],
    };
    shape.set_bulging_centres(&positions, &edge_centres);
    shape.centre_bent_walls(&free, &apexes);
    let mut released_corners = 0;
    if constrained {
        released_corners = release_degenerate_corners(&mut positions, &free, &moved, &shape);
        shape.centre_bent_walls(&positions, &apexes);
    }
    let mut repaired_vertices = repair_inverted_cells(&mut positions, &safe, &shape);
    if options.untangle {
        repaired_vertices += untangle(&mut positions, &safe, &mut shape, &apexes);
        repaired_vertices += repair_inverted_cells(&mut positions, &safe, &shape);
    }
    let face_cells: Vec<[u32; 2]> = rings.iter().map(|r| r.edge.map(label)).collect();
    let cell_count = labels.len() + 1;
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); cell_count];
    for (f, r) in rings.iter().enumerate() {
        for v in r.edge {
            cells[(v as usize).min(labels.len())].push(f as u32);
        }
    }
    let mut cell_complex = cell_complex(positions.len(), &faces, &cells)?;
    let mut ids = labels.to_vec();
    ids.push(exterior_label);
    cell_complex.set_ids(3, ids)?;
    check_distinct_positions(&positions)?;
    let face_centres: Vec<Vec3> = (0..faces.len())
        .into_par_iter()
        .map(|f| shape.centre(&positions, f))
        .collect();
    let apex_centred = shape.apex.iter().map(Option::is_some).collect();
    Ok(DualComplex {
        complex: cell_complex,
        positions,
        face_cells,
        vertex_cells,
        exterior: exterior_label,
        released_corners,
        repaired_vertices,
        face_centres,
        apex_centred,
    })
}

/// Moves each dual vertex whose 4 labels are an image corner to the corner position. Several
/// 4-tuples of one ambiguous (5+ label) cube share one position: when several dual vertices
/// target the same position, each stops at corner + `shrink`·(own − corner) so that they
/// stay distinct.
/// Returns which vertices were moved.
fn apply_corner_constraint(
    positions: &mut [Vec3],
    vertex_cells: &[[u32; 4]],
    corners: &[Corner],
    shrink: f64,
) -> Vec<bool> {
    let mut moved = vec![false; positions.len()];
    let image: HashMap<[u32; 4], Vec3> = corners.iter().map(|c| (c.labels, c.position)).collect();
    let mut targets: HashMap<[u64; 3], Vec<usize>> = HashMap::new();
    for (v, key) in vertex_cells.iter().enumerate() {
        if let Some(corner) = image.get(key) {
            targets.entry(corner.map(f64::to_bits)).or_default().push(v);
        }
    }
    for (bits, group) in targets {
        let corner = bits.map(f64::from_bits);
        for v in &group {
            moved[*v] = true;
            positions[*v] = if group.len() == 1 {
                corner
            } else {
                add(corner, scale(sub(positions[*v], corner), shrink))
            };
        }
    }
    moved
}

/// Whether the star triangulation of the polygon `cycle` about `centre` has a (nearly)
/// zero-area triangle: 2·area ≤ 1e-10·(longest edge)², safely above the mesh invariant's
/// 1e-12.
pub(crate) fn star_is_degenerate(positions: &[Vec3], cycle: &[u32], centre: Vec3) -> bool {
    (0..cycle.len()).any(|k| {
        let (a, b) = (
            positions[cycle[k] as usize],
            positions[cycle[(k + 1) % cycle.len()] as usize],
        );
        let longest = [distance(centre, a), distance(a, b), distance(b, centre)]
            .into_iter()
            .fold(0.0, f64::max);
        norm(triangle_cross(centre, a, b)) <= 1e-10 * longest * longest
    })
}

/// The interfaces of a dual complex before it is built: vertex cycles and, for each, the
/// two complex vertices (cells) of its dual edge, the cycle turning counter-clockwise
/// about the normal out of the first into the second.
/// `apex[f]` is the star centre of an apex-centred outer wall `f` (`None`: the vertex mean).
struct DualShape<'a> {
    faces: &'a [Vec<u32>],
    face_edges: &'a [[u32; 2]],
    exterior: u32,
    apex: Vec<Option<Vec3>>,
}

impl DualShape<'_> {
    /// Star centre of interface `f`.
    fn centre(&self, positions: &[Vec3], f: usize) -> Vec3 {
        self.apex[f]
            .unwrap_or_else(|| centroid(self.faces[f].iter().map(|&v| positions[v as usize])))
    }

    /// Signed volume (× 6) of every cell (complex vertex), by star triangulation of its
    /// interfaces; the exterior's entry is meaningless.
    fn cell_volumes(&self, positions: &[Vec3]) -> Vec<f64> {
        let cells = self.face_edges.iter().flatten().max().map_or(0, |&m| m + 1);
        // Per interface in parallel, summed per cell in interface order (deterministic).
        let per_face: Vec<f64> = (0..self.faces.len())
            .into_par_iter()
            .map(|f| {
                let (cycle, centre) = (&self.faces[f], self.centre(positions, f));
                (0..cycle.len())
                    .map(|k| {
                        let p = positions[cycle[k] as usize];
                        let q = positions[cycle[(k + 1) % cycle.len()] as usize];
                        dot(centre, triangle_cross([0.0; 3], p, q))
                    })
                    .fold(0.0, |sum, x| sum + x)
            })
            .collect();
        let mut volumes = vec![0.0; cells as usize];
        for (&six_v, &[a, b]) in per_face.iter().zip(self.face_edges) {
            volumes[a as usize] += six_v;
            volumes[b as usize] -= six_v;
        }
        volumes
    }

    /// Indices of the interfaces that bound an inner cell of non-positive volume.
    fn faces_of_inverted_cells(&self, positions: &[Vec3]) -> Vec<usize> {
        let volumes = self.cell_volumes(positions);
        let inverted = |c: u32| c < self.exterior && volumes[c as usize] <= 0.0;
        (0..self.faces.len())
            .filter(|&f| self.face_edges[f].iter().any(|&c| inverted(c)))
            .collect()
    }

    /// Whether the star triangulation of interface `f` has a (nearly) zero-area triangle.
    fn is_degenerate(&self, positions: &[Vec3], f: usize) -> bool {
        star_is_degenerate(positions, &self.faces[f], self.centre(positions, f))
    }

    /// Sets the star centre of the interface of each edge of `centres` to its proposed
    /// point when that point lies on the outer side of the polygon (the side its normal,
    /// out of the edge's first vertex, points to) and the star about it is not degenerate.
    fn set_bulging_centres(&mut self, positions: &[Vec3], centres: &[([u32; 2], Vec3)]) {
        if centres.is_empty() {
            return;
        }
        let proposed: HashMap<[u32; 2], Vec3> = centres.iter().copied().collect();
        let mut taken: std::collections::HashSet<[u64; 3]> =
            positions.iter().map(|p| p.map(f64::to_bits)).collect();
        for f in 0..self.faces.len() {
            let Some(&apex) = proposed.get(&self.face_edges[f]) else {
                continue;
            };
            let cycle = &self.faces[f];
            let points: Vec<Vec3> = cycle.iter().map(|&v| positions[v as usize]).collect();
            let mean = centroid(points.iter().copied());
            let mut normal = [0.0; 3];
            for k in 0..points.len() {
                normal = add(
                    normal,
                    triangle_cross(mean, points[k], points[(k + 1) % points.len()]),
                );
            }
            let size = points
                .iter()
                .map(|&p| distance(p, mean))
                .fold(0.0, f64::max);
            let apart = points.iter().all(|&p| distance(p, apex) > 1e-3 * size);
            if apart
                && dot(sub(apex, mean), normal) >= 0.0
                && !star_is_degenerate(positions, cycle, apex)
                && taken.insert(apex.map(f64::to_bits))
            {
                self.apex[f] = Some(apex);
            }
        }
    }

    /// Centres the outer walls of the inverted cells on their apex (`apexes[c]` for cell c,
    /// see the module comment); returns how many walls changed.
    fn centre_bent_walls(&mut self, positions: &[Vec3], apexes: &[Option<Vec3>]) -> usize {
        let mut changed = 0;
        for f in self.faces_of_inverted_cells(positions) {
            let [c, e] = self.face_edges[f];
            if e < self.exterior || self.apex[f].is_some() {
                continue;
            }
            if let Some(apex) = apexes[c as usize] {
                self.apex[f] = Some(apex);
                changed += 1;
            }
        }
        changed
    }
}

/// The corner constraint can flatten an interface (e.g. two cells touching along a voxel
/// line only: its dual vertices land on collinear image corners) or turn a small cell
/// inside out (its corners lie in another order than its dual vertices). The constrained
/// vertices of such interfaces and cells go back to their unconstrained positions, until
/// no interface is degenerate and no cell inverted (or nothing is left to release).
/// Returns the number of vertices released.
fn release_degenerate_corners(
    positions: &mut [Vec3],
    free: &[Vec3],
    moved: &[bool],
    shape: &DualShape,
) -> usize {
    let suspects = |positions: &[Vec3]| {
        let mut faces: Vec<usize> = (0..shape.faces.len())
            .into_par_iter()
            .filter(|&f| shape.is_degenerate(positions, f))
            .collect();
        faces.extend(shape.faces_of_inverted_cells(positions));
        faces
    };
    move_face_vertices_until_stable(positions, free, |v| moved[v], shape, suspects)
}

/// Moves every vertex of the interfaces `suspects` reports that is `eligible` and not yet
/// moved to its `target`, and asks again, until no such vertex is left. Returns the number
/// of vertices moved.
fn move_face_vertices_until_stable(
    positions: &mut [Vec3],
    targets: &[Vec3],
    eligible: impl Fn(usize) -> bool,
    shape: &DualShape,
    suspects: impl Fn(&[Vec3]) -> Vec<usize>,
) -> usize {
    let mut done = vec![false; positions.len()];
    loop {
        let mut changed = false;
        for f in suspects(positions) {
            for &v in &shape.faces[f] {
                let v = v as usize;
                if eligible(v) && !done[v] {
                    done[v] = true;
                    positions[v] = targets[v];
                    changed = true;
                }
            }
        }
        if !changed {
            return done.iter().filter(|&&d| d).count();
        }
    }
}

/// The apex of the outer wall of every boundary cell (`None` for inner cells): the cell's
/// position pushed along the outward normal of its boundary fan (the sum of its boundary
/// triangles' area vectors) as [`dual_positions`] pushes the exterior dual vertices.
fn wall_apexes(
    closed: &ClosedComplex,
    positions: &[Vec3],
    mask: &TissueMask,
    options: &DualOptions,
) -> Vec<Option<Vec3>> {
    let mut normals: Vec<Option<Vec3>> = vec![None; positions.len()];
    for t in closed.tetrahedra.iter().filter(|t| t[3] == closed.exterior) {
        let n = triangle_cross(
            positions[t[0] as usize],
            positions[t[1] as usize],
            positions[t[2] as usize],
        );
        for &c in &t[..3] {
            let sum = normals[c as usize].get_or_insert([0.0; 3]);
            *sum = add(*sum, n);
        }
    }
    normals
        .par_iter()
        .zip(positions)
        .map(|(n, &x)| {
            let n = normalize((*n)?);
            if !options.surface_push || !n.iter().all(|v| v.is_finite()) {
                return Some(x);
            }
            Some(push_to_surface(mask, x, n, options))
        })
        .collect()
}

/// `x` moved along unit `n` by ½·(1 − tanh(2·(d − centre)))·d, d the distance to the tissue
/// surface (unmoved when no surface is found within the search distance).
fn push_to_surface(mask: &TissueMask, x: Vec3, n: Vec3, options: &DualOptions) -> Vec3 {
    match distance_to_surface(mask, x, n, options.surface_search) {
        Some(d) => {
            let s = 0.5 * (1.0 - (2.0 * (d - options.push_sigmoid_center)).tanh());
            add(x, scale(n, s * d))
        }
        None => x,
    }
}

/// Moves the dual vertices of crossing star triangles (see `mesh::intersections`) towards
/// their safe positions: halfway each round they are involved in a crossing, all the way
/// after [`UNTANGLE_HALVINGS`] rounds, for at most [`UNTANGLE_ROUNDS`] rounds. Returns the
/// number of vertices moved.
///
/// Each round checks the star soup ([`star_soup`]: every interface star-triangulated about
/// its current centre) for crossing triangle pairs: the first round the whole soup, each
/// later round only the triangles with a vertex moved since the round before (a dual
/// vertex moved, or the star centre of its interface: the vertex mean of a polygon with a
/// moved vertex, or an apex newly set by [`DualShape::centre_bent_walls`]) against all the
/// others; the crossings between unmoved triangles are kept, the exact test depending on
/// the positions only ([`updated_crossings`]), so each round sees the same crossings as a
/// check of the whole soup.
fn untangle(
    positions: &mut [Vec3],
    safe: &[Vec3],
    shape: &mut DualShape,
    apexes: &[Option<Vec3>],
) -> usize {
    let mut moves = vec![0u8; positions.len()];
    let mut soup = star_soup(positions, shape);
    let mut crossings = crate::mesh::intersections::crossing_triangle_pairs(&soup);
    for round in 0..UNTANGLE_ROUNDS {
        if round > 0 {
            let next = star_soup(positions, shape);
            crossings = updated_crossings(&soup, &next, &crossings);
            soup = next;
        }
        let involved = untangle_candidates(&soup, &crossings, positions, safe);
        if involved.is_empty() {
            break;
        }
        for v in involved {
            moves[v] += 1;
            positions[v] = if moves[v] >= UNTANGLE_HALVINGS {
                safe[v]
            } else {
                scale(add(positions[v], safe[v]), 0.5)
            };
        }
        shape.centre_bent_walls(positions, apexes);
    }
    moves.iter().filter(|&&m| m > 0).count()
}

/// The dual vertices (sorted, unique) of the triangles of `crossings` in `soup` that are
/// not yet at their safe position (the star centres, after the dual vertices, left out).
fn untangle_candidates(
    soup: &crate::mesh::TissueMesh,
    crossings: &[[u32; 2]],
    positions: &[Vec3],
    safe: &[Vec3],
) -> Vec<usize> {
    let mut involved: Vec<usize> = crossings
        .iter()
        .flatten()
        .flat_map(|&t| soup.triangles[t as usize])
        .map(|v| v as usize)
        .filter(|&v| v < positions.len() && positions[v] != safe[v])
        .collect();
    involved.sort_unstable();
    involved.dedup();
    involved
}

/// The crossing triangle pairs of soup `next` (sorted), given those of soup `old`, the
/// same triangles at other vertex positions: the old pairs of two triangles whose vertices
/// kept their positions, and the pairs involving the others, checked again (the exact
/// test depends on the positions only, so this is the whole check's result).
fn updated_crossings(
    old: &crate::mesh::TissueMesh,
    next: &crate::mesh::TissueMesh,
    crossings: &[[u32; 2]],
) -> Vec<[u32; 2]> {
    let moved: Vec<bool> = old
        .vertices
        .par_iter()
        .zip(&next.vertices)
        .map(|(p, q)| p.map(f64::to_bits) != q.map(f64::to_bits))
        .collect();
    let changed: Vec<bool> = next
        .triangles
        .par_iter()
        .map(|t| t.iter().any(|&v| moved[v as usize]))
        .collect();
    let touched: Vec<u32> = (0..next.triangles.len() as u32)
        .filter(|&t| changed[t as usize])
        .collect();
    let mut pairs: Vec<[u32; 2]> = crossings
        .iter()
        .copied()
        .filter(|p| p.iter().all(|&t| !changed[t as usize]))
        .collect();
    pairs.extend(crate::mesh::intersections::crossings_involving(
        next, &touched,
    ));
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// Rounds of [`untangle`].
const UNTANGLE_ROUNDS: usize = 10;
/// Rounds a vertex is moved halfway before it goes to its safe position.
const UNTANGLE_HALVINGS: u8 = 3;

/// The star triangles of every interface (centres appended after the dual vertices), as a
/// mesh for the crossing test (cells unused).
fn star_soup(positions: &[Vec3], shape: &DualShape) -> crate::mesh::TissueMesh {
    let mut soup = crate::mesh::TissueMesh {
        vertices: positions.to_vec(),
        triangles: Vec::new(),
        triangle_cells: Vec::new(),
        exterior: 1,
    };
    for (f, cycle) in shape.faces.iter().enumerate() {
        add_star(&mut soup, cycle, [0, 1], shape.centre(positions, f));
    }
    soup
}

/// The fallback position of each dual vertex: the centroid of its tetrahedron, or of its
/// hull triangle for an exterior tetrahedron. Inside its tetrahedron, every dual vertex
/// lies in the wedge of its tetrahedron around each of its edges, which keeps the cells
/// around it right side out in all but degenerate configurations.
fn safe_positions(closed: &ClosedComplex, positions: &[Vec3]) -> Vec<Vec3> {
    closed
        .tetrahedra
        .par_iter()
        .map(|t| {
            let corners = t.iter().filter(|&&v| v != closed.exterior);
            centroid(corners.map(|&v| positions[v as usize]))
        })
        .collect()
}

/// Moves the dual vertices of inner cells that came out inside out (non-positive volume:
/// a barycenter far outside its cell, a multi-component label, the exterior placement on a
/// concave surface) to their safe positions, until no cell is inverted or nothing is left
/// to move. Returns the number of vertices moved; a cell still inverted after that is left
/// for the mesh invariant check to report.
fn repair_inverted_cells(positions: &mut [Vec3], safe: &[Vec3], shape: &DualShape) -> usize {
    move_face_vertices_until_stable(
        positions,
        safe,
        |_| true,
        shape,
        |positions| shape.faces_of_inverted_cells(positions),
    )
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

#[cfg(test)]
mod tests {
    use super::*;

    fn inside(p: [Vec3; 4], x: Vec3) -> bool {
        let v = tetra_signed_volume(p[0], p[1], p[2], p[3]);
        (0..4).all(|i| {
            let mut q = p;
            q[i] = x;
            tetra_signed_volume(q[0], q[1], q[2], q[3]) / v > 0.0
        })
    }

    #[test]
    fn well_shaped_tetrahedron_keeps_its_circumcenter() {
        let p = [
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-0.5, -1.0, 1.0],
        ];
        let c = tetra_circumcenter(p[0], p[1], p[2], p[3]).unwrap();
        assert!(inside(p, c));
        assert!(distance(tetra_dual_point(p, 0.1), c) < 1e-12);
    }

    #[test]
    fn obtuse_tetrahedron_uses_the_face_opposite_the_negative_weight() {
        // The circumcenter lies far beyond face (0, 1, 2) (opposite vertex 3, the flat apex),
        // not beyond the face opposite vertex 0 that the reference would use.
        let p = [
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [0.0, 4.0, 0.0],
            [1.0, 1.0, 0.3],
        ];
        let c = tetra_circumcenter(p[0], p[1], p[2], p[3]).unwrap();
        assert!(!inside(p, c));
        let x = tetra_dual_point(p, 0.1);
        assert!(inside(p, x), "{x:?} not inside");
        // Circumcenter of face 012 is (2, 2, 0); shrunk 10 % towards the centroid.
        let g = centroid(p);
        let expected = add([2.0, 2.0, 0.0], scale(sub(g, [2.0, 2.0, 0.0]), 0.1));
        assert!(distance(x, expected) < 1e-9, "{x:?} vs {expected:?}");
    }

    #[test]
    fn obtuse_triangle_falls_back_to_the_long_edge_midpoint() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]);
        assert!(triangle_circumcenter_inside(a, b, c).is_none());
        assert!(distance(triangle_dual_point(a, b, c, 0.0), [2.0, 0.0, 0.0]) < 1e-12);
        let acute = triangle_circumcenter_inside(a, b, [2.0, 3.0, 0.0]).unwrap();
        assert!((distance(acute, a) - distance(acute, [2.0, 3.0, 0.0])).abs() < 1e-12);
    }
}
