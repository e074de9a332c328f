//! The sheet reconstruction: tissues that are one cell thick, as epidermis-only
//! segmentations (one curved shell of cells over an unlabelled interior), a flat sheet of
//! cells, or a few cells (1 to 3, or a row). The reference reconstructs the L1 this way
//! (§3.5 and the "2D complex" of §4): a triangle complex over the cells, each triangle
//! closed by the exterior on both sides, dualized into closed cells whose outer and inner
//! walls face the background.
//!
//! Steps:
//! 1. the triangle complex K over every cell ([`grow_sheet`], [`attach_cells`]): grown from the image
//!    walls (DRACO and layers, [`crate::draco::layers::triangle_complex_over`]) or from
//!    the Delaunay edges of the barycenters that stay in the tissue (Voronoi, geometric
//!    weights only); oriented, cleaned ([`SheetComplex::clean`]); cells in no triangle
//!    are attached as an ear on a boundary edge of two of their neighbours, else by a
//!    link (a sheet edge in no triangle) to their neighbour of largest wall;
//! 2. DRACO only ([`optimize_sheet`]): simulated annealing of edge flips against the image's L1 corners (3
//!    cells and the background; `optimize`);
//! 3. the closure by the exterior (`closure`) and the dualization ([`dualize_sheet`]):
//!    each dual vertex is anchored at the extreme image feature of its labels in its
//!    direction (`features`): a triangle's outer / inner dual vertex at the outer / inner
//!    end of the junction of its three cells (the L1 corner of 3 cells and the
//!    background), a rim vertex at the corner of a wall or a cell; its fallback is a
//!    layout position (the cells' barycenters offset along the sheet normal by the cell's
//!    half thickness and towards the ghosts by its radius), used when the feature is
//!    missing, faces the wrong way, or flattens an interface or inverts a cell.
//!
//! [`is_sheet`] tells when an image is such a tissue: fewer than 4 cells, coplanar
//! barycenters, or an epidermis-only image (at least 90 % of the cells touch the
//! background and the corners of 4 cells are fewer than half of those of 3 cells and the
//! background: a 3D tissue has more inner corners than surface corners).

mod closure;
mod features;
mod optimize;

use std::collections::{BTreeMap, BTreeSet, HashSet};

use closure::{SheetClosure, close_sheet};
use features::{FeatureQuery, extreme_features, label_set};

use super::dual::{DualComplex, DualOptions, DualPlacement, dualize_closed};
use super::layers::{LayerOptions, triangle_complex_over};
use super::mask::TissueMask;
use super::optimize::OptimizeOptions;
use crate::analysis::{CellStats, Corner, Wall};
use crate::geometry::vec::{
    Vec3, add, centroid, distance, dot, norm, normalize, scale, sub, triangle_cross,
};
use crate::image::LabelVolume;
use crate::{Error, ErrorKind, Result};

pub use optimize::SheetOptimizeReport;

/// A triangle complex over the cells of a one-cell-thick tissue.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SheetComplex {
    /// Cell label of each vertex (every cell of the tissue, ascending).
    pub labels: Vec<u32>,
    /// Position (µm, barycenter) of each vertex.
    pub positions: Vec<Vec3>,
    /// Triangles, consistently oriented within each connected component.
    pub triangles: Vec<[u32; 3]>,
    /// Links: sorted vertex pairs in no triangle, attaching the cells that are in none.
    pub links: Vec<[u32; 2]>,
}

/// Counts of the construction of a sheet complex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SheetReport {
    /// Triangles grown (before cleaning).
    pub grown_triangles: usize,
    /// Triangles removed to orient the complex and make every cell's fans compatible.
    pub removed_triangles: usize,
    /// Cells attached as an ear (a triangle on a boundary edge of two neighbours).
    pub ear_cells: usize,
    /// Links made (cells attached by an edge only).
    pub links: usize,
    /// Cells in no triangle and no link (each closed on its own).
    pub lone_cells: usize,
    /// The image's L1 corners (3 cells of the sheet and the background).
    pub corners: usize,
    /// L1 corners matched by a triangle when grown and at the end (after the
    /// optimization and the attachment of the cells in no triangle).
    pub matched_corners: (usize, usize),
}

/// How the triangles are grown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SheetGrowth {
    /// From the image walls (reference layer aggregation; DRACO and layers).
    Walls,
    /// From the Delaunay edges of the barycenters that stay in the tissue, with geometric
    /// weights only (Voronoi).
    Geometry,
}

/// Whether the tissue of `cells` (background excluded), `walls` and `corners` is
/// reconstructed as a sheet (see the module comment).
pub fn is_sheet(cells: &[CellStats], walls: &[Wall], corners: &[Corner], background: u32) -> bool {
    let cells: Vec<&CellStats> = cells.iter().filter(|c| c.label != background).collect();
    if cells.len() < 4 {
        return true;
    }
    let positions: Vec<Vec3> = cells.iter().map(|c| c.barycenter).collect();
    if !crate::draco::pipeline::spans_3d(&positions) {
        return true;
    }
    let touching = walls
        .iter()
        .filter(|w| w.labels.contains(&background) && w.labels[0] != w.labels[1])
        .count();
    let surface = corners
        .iter()
        .filter(|c| c.labels.contains(&background))
        .count();
    let inner = corners.len() - surface;
    10 * touching >= 9 * cells.len() && 2 * inner < surface
}

/// The vertex of cell `label` in a sheet's `labels` (ascending, as
/// [`SheetComplex::labels`]).
fn vertex_of(labels: &[u32], label: u32) -> Option<u32> {
    debug_assert!(labels.windows(2).all(|w| w[0] < w[1]));
    labels.binary_search(&label).ok().map(|i| i as u32)
}

/// The L1 corners of `corners` over the sheet's cells: sorted vertex triples of the 3
/// cells meeting the background.
fn l1_corners(labels: &[u32], corners: &[Corner], background: u32) -> HashSet<[u32; 3]> {
    corners
        .iter()
        .filter(|c| c.labels.contains(&background))
        .filter_map(|c| {
            let mut t = [0u32; 3];
            let mut k = 0;
            for &l in &c.labels {
                if l == background {
                    continue;
                }
                t[k] = vertex_of(labels, l)?;
                k += 1;
            }
            (k == 3).then(|| {
                t.sort_unstable();
                t
            })
        })
        .collect()
}

fn sorted3(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}

impl SheetComplex {
    /// Number of triangles matching an L1 corner of `corners`.
    fn matched(&self, corners: &HashSet<[u32; 3]>) -> usize {
        self.triangles
            .iter()
            .filter(|t| corners.contains(&sorted3(**t)))
            .count()
    }

    /// Orients the triangles consistently (component by component, from the first
    /// triangle; a triangle that cannot be is removed, as are the third and further
    /// triangles of an edge), then removes at each cell the triangles of every fan but
    /// the largest when one of them is closed (the cell's link would not be a cycle).
    /// Drops the links. Returns the number of triangles removed.
    pub fn clean(&mut self) -> usize {
        let before = self.triangles.len();
        self.links.clear();
        loop {
            self.orient();
            if !self.remove_closed_fan_conflicts() {
                break;
            }
        }
        before - self.triangles.len()
    }

    /// Orients consistently, removing what cannot be (see [`SheetComplex::clean`]).
    fn orient(&mut self) {
        let mut by_edge: BTreeMap<[u32; 2], Vec<usize>> = BTreeMap::new();
        for (i, t) in self.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                by_edge.entry([a.min(b), a.max(b)]).or_default().push(i);
            }
        }
        let mut keep = vec![true; self.triangles.len()];
        for list in by_edge.values() {
            for &i in list.iter().skip(2) {
                keep[i] = false;
            }
        }
        let mut state: Vec<Option<[u32; 3]>> = vec![None; self.triangles.len()];
        for start in 0..self.triangles.len() {
            if !keep[start] || state[start].is_some() {
                continue;
            }
            state[start] = Some(self.triangles[start]);
            let mut queue = std::collections::VecDeque::from([start]);
            while let Some(i) = queue.pop_front() {
                let Some(t) = state[i] else { continue };
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    for &j in &by_edge[&[a.min(b), a.max(b)]] {
                        if j == i || !keep[j] {
                            continue;
                        }
                        let u = self.triangles[j];
                        // j must traverse the edge as b → a.
                        let forward = (0..3).any(|m| u[m] == a && u[(m + 1) % 3] == b);
                        let oriented = if forward { [u[1], u[0], u[2]] } else { u };
                        match state[j] {
                            None => {
                                state[j] = Some(oriented);
                                queue.push_back(j);
                            }
                            Some(existing) if existing != oriented => keep[j] = false,
                            Some(_) => {}
                        }
                    }
                }
            }
        }
        self.triangles = state
            .into_iter()
            .zip(keep)
            .filter_map(|(t, k)| if k { t } else { None })
            .collect();
    }

    /// Removes the triangles of the smaller fans at cells where a closed fan meets another
    /// fan; returns whether it removed any.
    fn remove_closed_fan_conflicts(&mut self) -> bool {
        let n = self.labels.len();
        let mut around: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, t) in self.triangles.iter().enumerate() {
            for &v in t {
                around[v as usize].push(i);
            }
        }
        let mut doomed: BTreeSet<usize> = BTreeSet::new();
        for a in 0..n as u32 {
            let fans = self.fans(a, &around[a as usize]);
            if fans.len() < 2 || !fans.iter().any(|f| f.1) {
                continue;
            }
            let largest = (0..fans.len())
                .max_by_key(|&i| (fans[i].0.len(), std::cmp::Reverse(i)))
                .unwrap_or(0);
            for (i, fan) in fans.iter().enumerate() {
                if i != largest {
                    doomed.extend(&fan.0);
                }
            }
        }
        if doomed.is_empty() {
            return false;
        }
        let mut i = 0;
        self.triangles.retain(|_| {
            i += 1;
            !doomed.contains(&(i - 1))
        });
        true
    }

    /// The fans of the triangles `around` cell `a`: (triangle indices, closed).
    fn fans(&self, a: u32, around: &[usize]) -> Vec<(Vec<usize>, bool)> {
        let mut out: Vec<(Vec<usize>, bool)> = Vec::new();
        let mut done = vec![false; around.len()];
        let opposite = |t: [u32; 3]| -> [u32; 2] {
            let k = (0..3).find(|&k| t[k] == a).expect("a in t");
            [t[(k + 1) % 3], t[(k + 2) % 3]]
        };
        for s in 0..around.len() {
            if done[s] {
                continue;
            }
            let mut fan = vec![around[s]];
            done[s] = true;
            let mut grew = true;
            while grew {
                grew = false;
                for k in 0..around.len() {
                    if done[k] {
                        continue;
                    }
                    let [x, y] = opposite(self.triangles[around[k]]);
                    let touches = fan.iter().any(|&f| {
                        let [p, q] = opposite(self.triangles[f]);
                        p == y || q == x
                    });
                    if touches {
                        fan.push(around[k]);
                        done[k] = true;
                        grew = true;
                    }
                }
            }
            // Closed when every neighbour of a in the fan is in two of its triangles.
            let mut count: BTreeMap<u32, usize> = BTreeMap::new();
            for &f in &fan {
                for v in opposite(self.triangles[f]) {
                    *count.entry(v).or_default() += 1;
                }
            }
            let closed = count.values().all(|&c| c == 2);
            out.push((fan, closed));
        }
        out
    }

    /// Vertex indices that are in a triangle.
    fn in_triangles(&self) -> Vec<bool> {
        let mut used = vec![false; self.labels.len()];
        for t in &self.triangles {
            for &v in t {
                used[v as usize] = true;
            }
        }
        used
    }

    /// The boundary edges (in one triangle), directed as their triangle traverses them.
    fn boundary_edges(&self) -> BTreeMap<[u32; 2], [u32; 3]> {
        let mut count: BTreeMap<[u32; 2], (usize, [u32; 3])> = BTreeMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let e = count.entry([a.min(b), a.max(b)]).or_insert((0, *t));
                e.0 += 1;
            }
        }
        count
            .into_iter()
            .filter(|(_, (c, _))| *c == 1)
            .map(|(e, (_, t))| (e, t))
            .collect()
    }

    /// Attaches the cells in no triangle (see the module comment): ears first, then links
    /// along a spanning forest of the walls (largest first). `walls` are the image walls
    /// (vertex pairs with areas), `corners` the L1 corners. Returns (ears, links).
    fn attach(&mut self, walls: &[([u32; 2], f64)], corners: &HashSet<[u32; 3]>) -> (usize, usize) {
        let n = self.labels.len();
        let mut wall_area: BTreeMap<[u32; 2], f64> = BTreeMap::new();
        for &(e, a) in walls {
            wall_area.insert(e, a);
        }
        let area = |a: u32, b: u32| wall_area.get(&[a.min(b), a.max(b)]).copied();
        let mut ears = 0;
        let used = self.in_triangles();
        for x in (0..n as u32).filter(|&x| !used[x as usize]) {
            let boundary = self.boundary_edges();
            let mut best: Option<((bool, f64), [u32; 3])> = None;
            for (&[p, q], &t) in &boundary {
                let (Some(ap), Some(aq)) = (area(x, p), area(x, q)) else {
                    continue;
                };
                // t traverses the edge as u → v; the ear is (v, u, x).
                let k = (0..3)
                    .find(|&k| {
                        let (u, v) = (t[k], t[(k + 1) % 3]);
                        [u.min(v), u.max(v)] == [p, q]
                    })
                    .expect("edge of t");
                let (u, v, w) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                if !self.ear_fits(u, v, w, x) {
                    continue;
                }
                let score = (corners.contains(&sorted3([p, q, x])), ap.min(aq));
                if best
                    .as_ref()
                    .is_none_or(|(s, _)| (score.0, score.1) > (s.0, s.1))
                {
                    best = Some((score, [v, u, x]));
                }
            }
            if let Some((_, ear)) = best {
                self.triangles.push(ear);
                ears += 1;
            }
        }
        // Links: Kruskal over the walls touching a cell still in no triangle.
        let used = self.in_triangles();
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for t in &self.triangles {
            for k in 1..3 {
                let (r0, rk) = (
                    root(&mut parent, t[0] as usize),
                    root(&mut parent, t[k] as usize),
                );
                parent[r0.max(rk)] = r0.min(rk);
            }
        }
        let interior = self.interior_cells();
        let mut candidates: Vec<([u32; 2], f64)> = walls
            .iter()
            .filter(|(e, _)| e.iter().any(|&v| !used[v as usize]))
            .filter(|(e, _)| e.iter().all(|&v| !interior[v as usize]))
            .copied()
            .collect();
        candidates.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut links = Vec::new();
        for ([a, b], _) in candidates {
            let (ra, rb) = (root(&mut parent, a as usize), root(&mut parent, b as usize));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
                links.push([a, b]);
            }
        }
        links.sort_unstable();
        let made = links.len();
        self.links = links;
        (ears, made)
    }

    /// Cells whose triangles form one closed fan (interior to the sheet).
    fn interior_cells(&self) -> Vec<bool> {
        let n = self.labels.len();
        let mut around: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, t) in self.triangles.iter().enumerate() {
            for &v in t {
                around[v as usize].push(i);
            }
        }
        (0..n as u32)
            .map(|a| {
                let fans = self.fans(a, &around[a as usize]);
                fans.len() == 1 && fans[0].1
            })
            .collect()
    }

    /// Whether the ear (v, u, x) on the boundary edge u → v of triangle (u, v, w) lies on
    /// the other side of the edge than w (in the plane of (u, v, w)).
    fn ear_fits(&self, u: u32, v: u32, w: u32, x: u32) -> bool {
        let p = |i: u32| self.positions[i as usize];
        let axis = sub(p(v), p(u));
        let normal = triangle_cross(p(u), p(v), p(w));
        let across = crate::geometry::vec::cross(normal, axis);
        let side = |i: u32| dot(sub(p(i), p(u)), across);
        side(w) * side(x) < 0.0
    }
}

/// The sheet cells of `cells` (background excluded), sorted by label.
fn sheet_cells(cells: &[CellStats], background: u32) -> Vec<CellStats> {
    let mut out: Vec<CellStats> = cells
        .iter()
        .filter(|c| c.label != background)
        .cloned()
        .collect();
    out.sort_by_key(|c| c.label);
    out
}

/// The cell-cell walls of `walls` over the sheet's vertices, with their areas.
fn vertex_walls(labels: &[u32], walls: &[Wall]) -> Vec<([u32; 2], f64)> {
    walls
        .iter()
        .filter_map(|w| {
            let a = vertex_of(labels, w.labels[0])?;
            let b = vertex_of(labels, w.labels[1])?;
            (a != b).then_some(([a.min(b), a.max(b)], w.area))
        })
        .collect()
}

/// Pseudo-walls of zero area along the Delaunay edges of the barycenters that stay in
/// the tissue and are at most `maximal_distance` long (3D Delaunay; 2D in the best-fit
/// plane when the barycenters are coplanar).
fn delaunay_walls(cells: &[CellStats], volume: &LabelVolume, maximal_distance: f64) -> Vec<Wall> {
    let positions: Vec<Vec3> = cells.iter().map(|c| c.barycenter).collect();
    let mut edges: BTreeSet<[u32; 2]> = BTreeSet::new();
    if positions.len() >= 4 && crate::draco::pipeline::spans_3d(&positions) {
        if let Ok(d) = crate::geometry::delaunay::delaunay_3d(&positions) {
            for t in d.tetrahedra {
                for i in 0..4 {
                    for j in i + 1..4 {
                        edges.insert([t[i].min(t[j]), t[i].max(t[j])]);
                    }
                }
            }
        }
    } else if positions.len() >= 3 {
        edges.extend(planar_delaunay_edges(&positions));
    }
    let mask = TissueMask::new(volume, 0.0);
    edges
        .into_iter()
        .filter(|&[a, b]| {
            let (p, q) = (positions[a as usize], positions[b as usize]);
            distance(p, q) <= maximal_distance && mask.segment_in_tissue(p, q)
        })
        .map(|[a, b]| Wall {
            labels: [cells[a as usize].label, cells[b as usize].label],
            face_counts: [0; 3],
            area: 0.0,
        })
        .collect()
}

/// Edges of the 2D Delaunay triangulation of coplanar `points` in their plane.
fn planar_delaunay_edges(points: &[Vec3]) -> Vec<[u32; 2]> {
    use spade::{DelaunayTriangulation, Point2, Triangulation};
    let c = centroid(points.iter().copied());
    let n = closure_plane_normal(points);
    let axis = (0..3)
        .min_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(0);
    let mut e = [0.0; 3];
    e[axis] = 1.0;
    let u = normalize(sub(e, scale(n, dot(e, n))));
    let v = crate::geometry::vec::cross(n, u);
    let mut dt: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
    let mut handle_of = BTreeMap::new();
    for (i, &p) in points.iter().enumerate() {
        let d = sub(p, c);
        if let Ok(h) = dt.insert(Point2::new(dot(d, u), dot(d, v))) {
            handle_of.insert(h.index(), i as u32);
        }
    }
    dt.undirected_edges()
        .filter_map(|e| {
            let [a, b] = e
                .vertices()
                .map(|h| handle_of.get(&h.fix().index()).copied());
            let (a, b) = (a?, b?);
            (a != b).then_some([a.min(b), a.max(b)])
        })
        .collect()
}

/// The normal of the best-fit plane of `points` (z when undefined).
fn closure_plane_normal(points: &[Vec3]) -> Vec3 {
    let c = centroid(points.iter().copied());
    let mut best = [0.0; 3];
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            let n = triangle_cross(c, points[i], points[j]);
            if norm(n) > norm(best) {
                best = n;
            }
        }
    }
    if norm(best) > 0.0 {
        normalize(best)
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Grows the sheet complex of the tissue (step 1 of the module comment, before the
/// attachment of the cells in no triangle): triangles grown as `growth` says
/// (`layer_options` weights; `maximal_distance` bounds the Delaunay edges of the geometric
/// growth), oriented and cleaned. Fails with `NoCells` when the image has no cell.
pub fn grow_sheet(
    cells: &[CellStats],
    walls: &[Wall],
    corners: &[Corner],
    volume: &LabelVolume,
    growth: SheetGrowth,
    layer_options: &LayerOptions,
    maximal_distance: f64,
) -> Result<(SheetComplex, SheetReport)> {
    let background = volume.background();
    let cells = sheet_cells(cells, background);
    if cells.is_empty() {
        return Err(Error::new(ErrorKind::NoCells, "the image has no cell"));
    }
    let grown = match growth {
        SheetGrowth::Walls => triangle_complex_over(&cells, walls, corners, layer_options),
        SheetGrowth::Geometry => {
            let pseudo = delaunay_walls(&cells, volume, maximal_distance);
            let weights = LayerOptions {
                omega_wall_surface: 0.0,
                ..layer_options.clone()
            };
            triangle_complex_over(&cells, &pseudo, &[], &weights)
        }
    };
    let mut sheet = SheetComplex {
        labels: grown.labels,
        positions: grown.positions,
        triangles: grown.triangles,
        links: Vec::new(),
    };
    let mut report = SheetReport {
        grown_triangles: sheet.triangles.len(),
        corners: l1_corners(&sheet.labels, corners, background).len(),
        ..SheetReport::default()
    };
    report.removed_triangles = sheet.clean();
    let matched = sheet.matched(&l1_corners(&sheet.labels, corners, background));
    report.matched_corners = (matched, matched);
    Ok((sheet, report))
}

/// DRACO on a sheet (step 2): anneals the edge flips of `sheet` against the image's L1
/// corners of `corners` and its `walls` (seed and schedule of `options`).
pub fn optimize_sheet(
    sheet: &mut SheetComplex,
    walls: &[Wall],
    corners: &[Corner],
    background: u32,
    options: &OptimizeOptions,
) -> SheetOptimizeReport {
    let l1 = l1_corners(&sheet.labels, corners, background);
    let wall_set: HashSet<[u32; 2]> = vertex_walls(&sheet.labels, walls)
        .iter()
        .map(|w| w.0)
        .collect();
    let before = sheet.matched(&l1);
    let mut report = optimize::optimize_flips(sheet, &l1, &wall_set, options);
    report.matched_corners = (before, sheet.matched(&l1));
    report
}

/// Attaches the cells of `sheet` in no triangle (step 1, last part): as ears on boundary
/// edges of two of their neighbours, else by links along the largest walls; updates the
/// attachment counts and the matched corners of `report`.
pub fn attach_cells(
    sheet: &mut SheetComplex,
    walls: &[Wall],
    corners: &[Corner],
    background: u32,
    report: &mut SheetReport,
) {
    let l1 = l1_corners(&sheet.labels, corners, background);
    let (ears, links) = sheet.attach(&vertex_walls(&sheet.labels, walls), &l1);
    report.ear_cells = ears;
    report.links = links;
    let used = sheet.in_triangles();
    let mut linked = vec![false; sheet.labels.len()];
    for l in &sheet.links {
        linked[l[0] as usize] = true;
        linked[l[1] as usize] = true;
    }
    report.lone_cells = (0..used.len()).filter(|&i| !used[i] && !linked[i]).count();
    report.matched_corners.1 = sheet.matched(&l1);
}

/// Per-cell lengths of the layout positions: radius (3V/4π)^⅓ and half thickness
/// V / A_background (clamped to [0.2, 1]·radius; half the radius without background).
fn cell_lengths(
    labels: &[u32],
    cells: &[CellStats],
    walls: &[Wall],
    background: u32,
) -> Vec<(f64, f64)> {
    let volume_of: BTreeMap<u32, f64> = cells.iter().map(|c| (c.label, c.volume)).collect();
    let mut outer: BTreeMap<u32, f64> = BTreeMap::new();
    for w in walls {
        if w.labels[0] == background && w.labels[1] != background {
            *outer.entry(w.labels[1]).or_default() += w.area;
        } else if w.labels[1] == background && w.labels[0] != background {
            *outer.entry(w.labels[0]).or_default() += w.area;
        }
    }
    labels
        .iter()
        .map(|l| {
            let v = volume_of.get(l).copied().unwrap_or(1.0).max(1e-12);
            let r = (3.0 * v / (4.0 * std::f64::consts::PI)).cbrt();
            let h = match outer.get(l) {
                Some(&a) if a > 0.0 => (v / a).clamp(0.2 * r, r),
                _ => 0.5 * r,
            };
            (r, h)
        })
        .collect()
}

/// Where the dual vertices of the closed sheet go (see the module comment).
fn placement(
    closure: &SheetClosure,
    sheet: &SheetComplex,
    lengths: &[(f64, f64)],
    volume: &LabelVolume,
    options: &DualOptions,
) -> DualPlacement {
    let n = closure.cells;
    let background = volume.background();
    let p = |v: u32| sheet.positions[v as usize];
    let mut free = Vec::with_capacity(closure.closed.tetrahedra.len());
    let mut queries: Vec<(usize, FeatureQuery, Option<FeatureQuery>)> = Vec::new();
    for (i, t) in closure.closed.tetrahedra.iter().enumerate() {
        let triangle = closure.triangles[i / 2];
        let side = if t[3] == closure.outside() { 1.0 } else { -1.0 };
        let cells: Vec<u32> = triangle.iter().copied().filter(|&v| v < n).collect();
        let ghosts: Vec<u32> = triangle
            .iter()
            .copied()
            .filter(|&v| closure.is_ghost(v))
            .collect();
        let normal = if ghosts.is_empty() {
            normalize(triangle_cross(
                p(triangle[0]),
                p(triangle[1]),
                p(triangle[2]),
            ))
        } else {
            normalize(
                cells
                    .iter()
                    .map(|&c| closure.normals[c as usize])
                    .fold([0.0; 3], add),
            )
        };
        let normal = if norm(normal) > 0.0 {
            normal
        } else {
            closure.normals[cells[0] as usize]
        };
        let radius = cells.iter().map(|&c| lengths[c as usize].0).sum::<f64>() / cells.len() as f64;
        let half = cells.iter().map(|&c| lengths[c as usize].1).sum::<f64>() / cells.len() as f64;
        let outward = ghosts
            .iter()
            .map(|&g| closure.ghost_direction(g))
            .fold([0.0; 3], add);
        let base = add(
            centroid(cells.iter().map(|&c| p(c))),
            scale(outward, radius),
        );
        free.push(add(base, scale(normal, side * half)));
        let mut labels: Vec<u32> = cells.iter().map(|&c| sheet.labels[c as usize]).collect();
        let junction = (cells.len() == 3).then(|| FeatureQuery {
            labels: label_set(&labels),
            direction: scale(normal, side),
        });
        labels.push(background);
        queries.push((
            i,
            FeatureQuery {
                labels: label_set(&labels),
                direction: normalize(add(scale(normal, side), outward)),
            },
            junction,
        ));
    }
    let mut positions = free.clone();
    let mut moved = vec![false; free.len()];
    let mut edge_centres = Vec::new();
    if options.cell_corner_constraint {
        let (wall_edges, wall_queries) = wall_centre_queries(closure, sheet, background);
        let mut all: Vec<FeatureQuery> = queries.iter().map(|q| q.1).collect();
        all.extend(queries.iter().filter_map(|q| q.2));
        let junctions = all.len() - queries.len();
        all.extend(&wall_queries);
        let answers = extreme_features(volume, &all);
        let (primary, rest) = answers.split_at(queries.len());
        let (fallback, wall_answers) = rest.split_at(junctions);
        let mut fallback = fallback.iter();
        let mask = TissueMask::new(volume, 0.0);
        let step = 2.0 * mask.min_voxel_size();
        let accept = |x: Vec3, q: &FeatureQuery, i: usize, limit: f64| {
            !mask.is_tissue(add(x, scale(q.direction, step))) && distance(x, free[i]) <= limit
        };
        let mut targets: BTreeMap<[u64; 3], Vec<usize>> = BTreeMap::new();
        for (k, (i, q, junction)) in queries.iter().enumerate() {
            let alternative = junction
                .as_ref()
                .map(|j| (j, fallback.next().copied().flatten()));
            let triangle = closure.triangles[i / 2];
            let limit = 2.5
                * triangle
                    .iter()
                    .filter(|&&v| v < n)
                    .map(|&c| lengths[c as usize].0)
                    .fold(0.0, f64::max);
            let found = primary[k]
                .filter(|&x| accept(x, q, *i, limit))
                .or_else(|| alternative.and_then(|(j, x)| x.filter(|&x| accept(x, j, *i, limit))));
            if let Some(x) = found {
                targets.entry(x.map(f64::to_bits)).or_default().push(*i);
            }
        }
        for (bits, group) in targets {
            let target = bits.map(f64::from_bits);
            for &v in &group {
                moved[v] = true;
                positions[v] = if group.len() == 1 {
                    target
                } else {
                    add(target, scale(sub(free[v], target), options.boundary_shrink))
                };
            }
        }
        edge_centres = wall_edges
            .iter()
            .zip(wall_queries.iter().zip(wall_answers))
            .filter_map(|(&edge, (q, x))| {
                let x = (*x)?;
                let a = edge[0] as usize;
                let faces = !mask.is_tissue(add(x, scale(q.direction, step)));
                (faces && distance(x, sheet.positions[a]) <= 2.0 * lengths[a].0)
                    .then_some((edge, x))
            })
            .collect();
    }
    DualPlacement {
        positions,
        safe: free.clone(),
        free,
        moved,
        constrained: options.cell_corner_constraint,
        apexes: vec![None; sheet.labels.len()],
        edge_centres,
    }
}

/// The queries of the proposed star centres of the outer and inner walls of every cell:
/// its extreme surface point (labels: the cell and the background) along the sheet normal
/// for the outer wall and against it for the inner wall, so that a bulging epidermis wall
/// keeps its bulge (points further than 2 cell radii from the barycenter or not facing
/// their direction are left out by the caller). Returns the complex edges (cell, E_out or
/// E_in) with their queries.
fn wall_centre_queries(
    closure: &SheetClosure,
    sheet: &SheetComplex,
    background: u32,
) -> (Vec<[u32; 2]>, Vec<FeatureQuery>) {
    let mut edges = Vec::new();
    let mut queries = Vec::new();
    for a in 0..closure.cells {
        for (side, x) in [(1.0, closure.outside()), (-1.0, closure.outside() + 1)] {
            edges.push([a, x]);
            queries.push(FeatureQuery {
                labels: label_set(&[sheet.labels[a as usize], background]),
                direction: scale(closure.normals[a as usize], side),
            });
        }
    }
    (edges, queries)
}

/// Dualizes `sheet` (cleaned, every cell attached or lone) against the image: closure by
/// the exterior on both sides and along the rim, dual vertices at the extreme image
/// features of their labels (see the module comment), then the releases, repairs and
/// untangling of [`crate::draco::dual`].
pub fn dualize_sheet(
    sheet: &SheetComplex,
    cells: &[CellStats],
    walls: &[Wall],
    volume: &LabelVolume,
    options: &DualOptions,
) -> Result<DualComplex> {
    if sheet.labels.is_empty() {
        return Err(Error::new(ErrorKind::NoCells, "the sheet has no cell"));
    }
    let closure = close_sheet(sheet)?;
    let lengths = cell_lengths(&sheet.labels, cells, walls, volume.background());
    let placement = placement(&closure, sheet, &lengths, volume, options);
    dualize_closed(
        &closure.closed,
        &sheet.labels,
        volume.background(),
        placement,
        options,
    )
}
