//! Carving of the Delaunay adjacency complex (reference §3.2): boundary triangles that cross
//! the tissue surface, have a too long edge or sit on a sliver are removed with their
//! tetrahedron until none is left, then non-manifold boundary edges and vertices are
//! cleaned and cells left in no tetrahedron are dropped.
//!
//! Surface criteria (the reference's 'exterior' samples a shifted mask, a [BUG]; here the
//! mask is indexed correctly and the two criteria are):
//! - [`CarveCriteria::exterior`]: a triangle fails when one of its samples (the vertices,
//!   the points at ¼, ½ and ¾ of each edge and the centroid) is not in the tissue eroded by
//!   a ball of [`CarveOptions::erosion_radius`] (0.6 µm, as the reference);
//! - [`CarveCriteria::surface`]: a triangle fails when one of its edges leaves the tissue
//!   (sampled every half voxel). This replaces the reference's intersection test against a
//!   marching-cubes surface: an edge crosses the tissue surface exactly when it passes
//!   through background voxels.
//!
//! Tiled images (a crop inside the tissue, no background on the box faces, e.g. PlantSeg's;
//! [`TissueMask::box_is_cut`]): the image box is a cut through the tissue, not its surface. The erosion of the exterior
//! criterion ignores the box (see [`super::mask`]), and the distance and sliver criteria
//! skip a boundary triangle that looks onto the box through tissue only (the ray from its
//! centroid along its outward normal leaves the image without meeting background). The
//! hull of the barycenters of cells cut by a box face is flat and coarse there because the
//! cells are cut, not because it bridges a concavity of the tissue, and carving it would
//! eat the cells along the whole box with nothing to stop it; the region between such a
//! triangle and the box is tissue of these very cells. Triangles facing the tissue surface
//! (background before the box) are carved as the reference does.

use std::collections::HashMap;

use super::AdjacencyComplex;
use super::mask::TissueMask;
use crate::analysis::Corner;
use crate::complex::{SimplicialComplex, from_tetrahedra};
use crate::geometry::vec::{
    Vec3, centroid, distance, dot, normalize, scale, sub, tetra_signed_volume, triangle_area,
    triangle_cross,
};
use crate::image::LabelVolume;
use crate::{Error, ErrorKind, Result};

/// Which carving criteria are active (reference default: all four).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CarveCriteria {
    /// Triangle samples outside the eroded tissue.
    pub exterior: bool,
    /// Triangle edges crossing the tissue surface.
    pub surface: bool,
    /// Longest edge above the maximal distance.
    pub distance: bool,
    /// Mean eccentricity of the incident tetrahedra above the maximal eccentricity.
    pub sliver: bool,
}

impl Default for CarveCriteria {
    fn default() -> Self {
        CarveCriteria {
            exterior: true,
            surface: true,
            distance: true,
            sliver: true,
        }
    }
}

/// Parameters of the carving, with the reference defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct CarveOptions {
    /// Active criteria.
    pub criteria: CarveCriteria,
    /// Erosion of the tissue mask for the exterior criterion, µm (0.6).
    pub erosion_radius: f64,
    /// Maximal edge length, µm; `None`: the 99th percentile of the distances between the
    /// cells paired in the image corner 4-tuples (background excluded), 15 µm without corners.
    pub maximal_distance: Option<f64>,
    /// Maximal tetrahedron eccentricity 1 − 216·√3·V²/A³ (0.95).
    pub maximal_eccentricity: f64,
}

impl Default for CarveOptions {
    fn default() -> Self {
        CarveOptions {
            criteria: CarveCriteria::default(),
            erosion_radius: 0.6,
            maximal_distance: None,
            maximal_eccentricity: 0.95,
        }
    }
}

/// Default maximal distance when the image has no corner (reference: 15 µm).
pub const DEFAULT_MAXIMAL_DISTANCE: f64 = 15.0;

/// Eccentricity of tetrahedron abcd: 1 − 216·√3·V²/A³ with A its total face area; 0 for a
/// regular tetrahedron, 1 for a flat one.
pub fn eccentricity(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> f64 {
    let v = tetra_signed_volume(a, b, c, d);
    let area = triangle_area(b, c, d)
        + triangle_area(a, c, d)
        + triangle_area(a, b, d)
        + triangle_area(a, b, c);
    if area <= 0.0 {
        return 1.0;
    }
    1.0 - 216.0 * 3f64.sqrt() * v * v / (area * area * area)
}

/// The 99th percentile (linear interpolation) of the distances between the cells paired in
/// the corner 4-tuples, background excluded; [`DEFAULT_MAXIMAL_DISTANCE`] when no pair.
pub fn corner_pair_distance_percentile(
    complex: &AdjacencyComplex,
    corners: &[Corner],
    background: u32,
) -> f64 {
    let index: HashMap<u32, usize> = complex
        .labels
        .iter()
        .enumerate()
        .map(|(i, &l)| (l, i))
        .collect();
    let mut pairs: Vec<[u32; 2]> = corners
        .iter()
        .flat_map(|c| {
            let l = c.labels;
            (0..4).flat_map(move |i| (i + 1..4).map(move |j| [l[i], l[j]]))
        })
        .filter(|p| p[0] != background && p[1] != background && p[0] != p[1])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut lengths: Vec<f64> = pairs
        .iter()
        .filter_map(|p| {
            Some(distance(
                complex.positions[*index.get(&p[0])?],
                complex.positions[*index.get(&p[1])?],
            ))
        })
        .collect();
    if lengths.is_empty() {
        return DEFAULT_MAXIMAL_DISTANCE;
    }
    lengths.sort_by(f64::total_cmp);
    let rank = 0.99 * (lengths.len() - 1) as f64;
    let (lo, hi) = (rank.floor() as usize, rank.ceil() as usize);
    lengths[lo] + (rank - lo as f64) * (lengths[hi] - lengths[lo])
}

/// Counts of the carving.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CarveReport {
    /// Tetrahedra removed by the criteria.
    pub carved_tetrahedra: usize,
    /// Tetrahedra removed to clean non-manifold boundary edges and vertices.
    pub cleaned_tetrahedra: usize,
    /// Cells dropped because they are in no tetrahedron any more.
    pub dropped_cells: usize,
    /// Cells left out (dropped here or before) and attached back onto the boundary by
    /// the pipeline step (`draco::attach`).
    pub attached_cells: usize,
}

/// The carving state: the complex of the input tetrahedra and which are still present.
struct Carver<'a> {
    complex: SimplicialComplex,
    positions: &'a [Vec3],
    alive: Vec<bool>,
    alive_count: Vec<u8>,
}

impl Carver<'_> {
    fn alive_tetrahedra_of(&self, triangle: u32) -> impl Iterator<Item = u32> + '_ {
        self.complex
            .complex
            .coboundary(2, triangle)
            .iter()
            .copied()
            .filter(|&t| self.alive[t as usize])
    }

    fn is_boundary(&self, triangle: u32) -> bool {
        self.alive_count[triangle as usize] == 1
    }

    fn remove(&mut self, tets: &mut Vec<u32>) -> usize {
        tets.sort_unstable();
        tets.dedup();
        for &t in tets.iter() {
            self.alive[t as usize] = false;
            for &f in self.complex.complex.boundary(3, t) {
                self.alive_count[f as usize] -= 1;
            }
        }
        tets.len()
    }

    fn point(&self, v: u32) -> Vec3 {
        self.positions[v as usize]
    }
}

impl<'a> Carver<'a> {
    fn new(complex: &'a AdjacencyComplex) -> Result<Self> {
        if complex.labels.len() != complex.positions.len() {
            return Err(Error::invalid(
                "adjacency complex labels and positions differ in length",
            ));
        }
        let simplicial = from_tetrahedra(&complex.tetrahedra, complex.positions.len())?;
        let alive_count = (0..simplicial.triangles.len())
            .map(|t| simplicial.complex.coboundary(2, t as u32).len() as u8)
            .collect();
        Ok(Carver {
            alive: vec![true; simplicial.tetrahedra.len()],
            complex: simplicial,
            positions: &complex.positions,
            alive_count,
        })
    }
}

/// Carves `complex` (the Delaunay complex of the cell barycenters) against the tissue of
/// `volume` and the image `corners`, cleans the non-manifold boundary and drops the cells
/// left in no tetrahedron.
pub fn carve(
    complex: &AdjacencyComplex,
    volume: &LabelVolume,
    corners: &[Corner],
    options: &CarveOptions,
) -> Result<(AdjacencyComplex, CarveReport)> {
    let mut carver = Carver::new(complex)?;
    let maximal_distance = options
        .maximal_distance
        .unwrap_or_else(|| corner_pair_distance_percentile(complex, corners, volume.background()));
    let mask = TissueMask::new(volume, options.erosion_radius);
    let mut report = CarveReport {
        carved_tetrahedra: carve_by_criteria(&mut carver, &mask, options, maximal_distance),
        ..CarveReport::default()
    };
    report.cleaned_tetrahedra = clean_non_manifold_boundary(&mut carver);
    let (carved, dropped) = compact(complex, &carver);
    report.dropped_cells = dropped;
    Ok((carved, report))
}

/// Only the cleaning part of [`carve`]: removes the tetrahedra making the boundary
/// non-manifold (edges with more than 2 boundary triangles, pinched vertices) and drops the
/// cells left in no tetrahedron. Makes any complex (e.g. an optimized one) dualizable.
pub fn clean_boundary(complex: &AdjacencyComplex) -> Result<(AdjacencyComplex, CarveReport)> {
    let mut carver = Carver::new(complex)?;
    let cleaned_tetrahedra = clean_non_manifold_boundary(&mut carver);
    let (cleaned, dropped_cells) = compact(complex, &carver);
    Ok((
        cleaned,
        CarveReport {
            carved_tetrahedra: 0,
            cleaned_tetrahedra,
            dropped_cells,
            attached_cells: 0,
        },
    ))
}

/// Repeats: remove every boundary triangle failing a criterion with its tetrahedron.
fn carve_by_criteria(
    carver: &mut Carver,
    mask: &TissueMask,
    options: &CarveOptions,
    maximal_distance: f64,
) -> usize {
    let mut verdicts: HashMap<u32, bool> = HashMap::new();
    let mut removed = 0;
    loop {
        let mut doomed = Vec::new();
        for t in 0..carver.complex.triangles.len() as u32 {
            if !carver.is_boundary(t) {
                continue;
            }
            let tet = carver
                .alive_tetrahedra_of(t)
                .next()
                .expect("boundary triangle");
            let fails = *verdicts
                .entry(t)
                .or_insert_with(|| triangle_fails(carver, t, tet, mask, options, maximal_distance));
            if fails {
                doomed.push(tet);
            }
        }
        if doomed.is_empty() {
            return removed;
        }
        removed += carver.remove(&mut doomed);
    }
}

/// Whether boundary triangle `t` (on tetrahedron `tet`) fails an active criterion. Valid to
/// cache: a boundary triangle keeps its single tetrahedron until it disappears.
fn triangle_fails(
    carver: &Carver,
    t: u32,
    tet: u32,
    mask: &TissueMask,
    options: &CarveOptions,
    maximal_distance: f64,
) -> bool {
    let [a, b, c] = carver.complex.triangles[t as usize].map(|v| carver.point(v));
    let criteria = options.criteria;
    let on_cut = on_box_cut(carver, t, tet, mask);
    if criteria.distance
        && !on_cut
        && [distance(a, b), distance(b, c), distance(a, c)]
            .iter()
            .any(|&d| d > maximal_distance)
    {
        return true;
    }
    if criteria.sliver && !on_cut {
        let [p, q, r, s] = carver.complex.tetrahedra[tet as usize].map(|v| carver.point(v));
        if eccentricity(p, q, r, s) > options.maximal_eccentricity {
            return true;
        }
    }
    if criteria.exterior
        && !triangle_samples(a, b, c)
            .iter()
            .all(|&p| mask.is_deep_tissue(p))
    {
        return true;
    }
    criteria.surface
        && !(mask.segment_in_tissue(a, b)
            && mask.segment_in_tissue(b, c)
            && mask.segment_in_tissue(a, c))
}

/// Whether boundary triangle `t` of tetrahedron `tet` looks onto a cut of the tissue by
/// the image box: the ray from its centroid along its outward normal (away from the
/// tetrahedron's fourth vertex) leaves the image through tissue only.
fn on_box_cut(carver: &Carver, t: u32, tet: u32, mask: &TissueMask) -> bool {
    if !mask.box_is_cut() {
        return false;
    }
    let tri = carver.complex.triangles[t as usize];
    let [a, b, c] = tri.map(|v| carver.point(v));
    let Some(&apex) = carver.complex.tetrahedra[tet as usize]
        .iter()
        .find(|v| !tri.contains(v))
    else {
        return false;
    };
    let g = centroid([a, b, c]);
    let mut n = normalize(triangle_cross(a, b, c));
    if dot(n, sub(carver.point(apex), g)) > 0.0 {
        n = scale(n, -1.0);
    }
    mask.sees_box_through_tissue(g, n)
}

/// The vertices, the points at ¼, ½, ¾ of each edge and the centroid of triangle abc.
fn triangle_samples(a: Vec3, b: Vec3, c: Vec3) -> Vec<Vec3> {
    let lerp = |p: Vec3, q: Vec3, t: f64| [0, 1, 2].map(|k| p[k] + t * (q[k] - p[k]));
    let mut samples = vec![a, b, c, [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)];
    for (p, q) in [(a, b), (b, c), (c, a)] {
        for t in [0.25, 0.5, 0.75] {
            samples.push(lerp(p, q, t));
        }
    }
    samples
}

/// Removes, until none is left, the tetrahedra of the boundary triangles on an edge that
/// carries more than 2 boundary triangles (reference `clean_tetrahedrization`), and of the
/// boundary triangles around a vertex whose boundary triangles form several fans (a pinched
/// vertex; all fans but the largest are removed). Both make the dual cell surfaces
/// non-manifold.
fn clean_non_manifold_boundary(carver: &mut Carver) -> usize {
    let mut removed = 0;
    loop {
        let mut doomed = non_manifold_edge_tetrahedra(carver);
        if doomed.is_empty() {
            doomed = pinched_vertex_tetrahedra(carver);
        }
        if doomed.is_empty() {
            return removed;
        }
        removed += carver.remove(&mut doomed);
    }
}

fn boundary_triangles_of_edge(carver: &Carver, edge: u32) -> Vec<u32> {
    carver
        .complex
        .complex
        .coboundary(1, edge)
        .iter()
        .copied()
        .filter(|&t| carver.is_boundary(t))
        .collect()
}

fn non_manifold_edge_tetrahedra(carver: &Carver) -> Vec<u32> {
    let mut doomed = Vec::new();
    for e in 0..carver.complex.edges.len() as u32 {
        let triangles = boundary_triangles_of_edge(carver, e);
        if triangles.len() > 2 {
            doomed.extend(
                triangles
                    .iter()
                    .flat_map(|&t| carver.alive_tetrahedra_of(t)),
            );
        }
    }
    doomed
}

fn pinched_vertex_tetrahedra(carver: &Carver) -> Vec<u32> {
    let c = &carver.complex.complex;
    let mut doomed = Vec::new();
    for v in 0..c.count(0) as u32 {
        // Boundary triangles around v, grouped into fans connected through boundary edges of v.
        let edges = c.coboundary(0, v);
        let mut triangles: Vec<u32> = edges
            .iter()
            .flat_map(|&e| boundary_triangles_of_edge(carver, e))
            .collect();
        triangles.sort_unstable();
        triangles.dedup();
        if triangles.len() < 2 {
            continue;
        }
        let fans = fans_around(carver, v, &triangles);
        if fans.len() > 1 {
            let largest = (0..fans.len())
                .max_by_key(|&i| (fans[i].len(), std::cmp::Reverse(i)))
                .unwrap_or(0);
            for (i, fan) in fans.iter().enumerate() {
                if i != largest {
                    doomed.extend(fan.iter().flat_map(|&t| carver.alive_tetrahedra_of(t)));
                }
            }
        }
    }
    doomed
}

/// Connected groups of `triangles` (all containing `v`) linked through shared edges of v.
fn fans_around(carver: &Carver, v: u32, triangles: &[u32]) -> Vec<Vec<u32>> {
    let mut group: Vec<usize> = (0..triangles.len()).collect();
    fn root(group: &mut [usize], mut i: usize) -> usize {
        while group[i] != i {
            group[i] = group[group[i]];
            i = group[i];
        }
        i
    }
    let mut by_edge: HashMap<u32, usize> = HashMap::new();
    for (i, &t) in triangles.iter().enumerate() {
        let tri = carver.complex.triangles[t as usize];
        for w in tri.into_iter().filter(|&w| w != v) {
            let e = carver
                .complex
                .edge_index([v, w])
                .expect("edge of a triangle");
            if let Some(&j) = by_edge.get(&e) {
                let (ri, rj) = (root(&mut group, i), root(&mut group, j));
                group[ri.max(rj)] = ri.min(rj);
            } else {
                by_edge.insert(e, i);
            }
        }
    }
    let mut fans: Vec<Vec<u32>> = Vec::new();
    let mut fan_of_root: HashMap<usize, usize> = HashMap::new();
    for (i, &triangle) in triangles.iter().enumerate() {
        let r = root(&mut group, i);
        let f = *fan_of_root.entry(r).or_insert_with(|| {
            fans.push(Vec::new());
            fans.len() - 1
        });
        fans[f].push(triangle);
    }
    fans
}

/// The remaining tetrahedra over the cells that are still in one, re-indexed.
fn compact(input: &AdjacencyComplex, carver: &Carver) -> (AdjacencyComplex, usize) {
    let n = input.positions.len();
    let mut used = vec![false; n];
    let kept: Vec<[u32; 4]> = carver
        .complex
        .tetrahedra
        .iter()
        .zip(&carver.alive)
        .filter(|(_, a)| **a)
        .map(|(t, _)| *t)
        .collect();
    for t in &kept {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut new_index = vec![u32::MAX; n];
    let mut out = AdjacencyComplex::default();
    for v in 0..n {
        if used[v] {
            new_index[v] = out.labels.len() as u32;
            out.labels.push(input.labels[v]);
            out.positions.push(input.positions[v]);
        }
    }
    out.tetrahedra = kept
        .iter()
        .map(|t| {
            let mut s = t.map(|v| new_index[v as usize]);
            s.sort_unstable();
            s
        })
        .collect();
    out.tetrahedra.sort_unstable();
    let dropped = n - out.labels.len();
    (out, dropped)
}

/// Error for a complex with no tetrahedron (fewer than 4 cells, all coplanar, or all carved).
pub fn no_tetrahedra_error(what: &str) -> Error {
    Error::new(
        ErrorKind::NoCells,
        format!(
            "the adjacency complex has no tetrahedron ({what}): at least 4 non-coplanar cells are needed"
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eccentricity_is_zero_for_a_regular_tetrahedron_and_near_one_for_a_sliver() {
        let s = 1.0 / 2f64.sqrt();
        let regular = [
            [1.0, 0.0, -s],
            [-1.0, 0.0, -s],
            [0.0, 1.0, s],
            [0.0, -1.0, s],
        ];
        assert!(eccentricity(regular[0], regular[1], regular[2], regular[3]).abs() < 1e-12);
        let sliver = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.01],
        ];
        assert!(eccentricity(sliver[0], sliver[1], sliver[2], sliver[3]) > 0.95);
    }

    #[test]
    fn distance_percentile_uses_cell_pairs_of_corners_only() {
        let complex = AdjacencyComplex {
            labels: vec![2, 3, 4, 5],
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]],
            tetrahedra: vec![[0, 1, 2, 3]],
        };
        let corner = |labels| Corner {
            labels,
            position: [0.0; 3],
            cubes: 1,
        };
        // Only pairs among 2, 3, 4 (5 appears with the background only).
        let d = corner_pair_distance_percentile(&complex, &[corner([1, 2, 3, 4])], 1);
        let expected = [1.0, 2.0, 5f64.sqrt()];
        let rank = 0.99 * 2.0;
        let want = expected[1] + (rank - 1.0) * (expected[2] - expected[1]);
        assert!((d - want).abs() < 1e-12);
        assert_eq!(
            corner_pair_distance_percentile(&complex, &[], 1),
            DEFAULT_MAXIMAL_DISTANCE
        );
    }
}
