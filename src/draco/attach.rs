//! Every cell meshed: the cells the carving or the cleaning left out of the adjacency
//! complex (small cells, cells cut by the image box, cells whose few tetrahedra were
//! slivers) are attached back onto its boundary. A cell c is attached as the cone from c
//! over a disk D of boundary triangles that face it (c strictly on their outer side): one
//! tetrahedron (c, t) per triangle t of D. D is seeded by the facing triangle of an image
//! corner of c, else by the one with the most image neighbours of c (a wall or a common
//! corner) among its three cells, at least 2 (a cell touching only two cells and the
//! background has no 4 neighbours to form a tetrahedron with: it borrows a neighbour of
//! theirs), and grows across the edges of its triangles to the facing triangles of three
//! neighbours that bring a new vertex (so it stays a disk); the boundary stays a manifold
//! and c gets a closed dual cell. The cell is placed at its barycenter, or at the centroid
//! of its image corners when no triangle faces the barycenter. Cells are attached one at a
//! time (each makes the next ones' neighbours part of the complex), in label order, until
//! no more can be.
//!
//! A cell that cannot be attached is reported with the reason: it has no image corner
//! (nothing to anchor its dual vertices), none of its neighbours is in the complex, or no
//! boundary triangle of its neighbours faces it.

use std::collections::{BTreeMap, BTreeSet, HashSet};

use super::AdjacencyComplex;
use super::closed::close_with_exterior;
use crate::Result;
use crate::analysis::{CellStats, Corner, Wall, walled_labels};
use crate::complex::orient3d;

/// The outcome of [`attach_missing_cells`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AttachReport {
    /// Cells attached.
    pub attached: usize,
    /// Tetrahedra added.
    pub tetrahedra: usize,
    /// The cells left out, with the reason, by label.
    pub unattached: Vec<(u32, String)>,
}

/// A filter on the tetrahedra an attachment may add: (the attached cell's label, the
/// labels of the boundary triangle it is coned over).
pub type TetrahedronFilter<'a> = &'a dyn Fn(u32, [u32; 3]) -> bool;

/// Attaches to `complex` every cell of `cells` (background excluded) that has a wall to
/// another label and is not in the complex yet (see the module comment), with
/// tetrahedra that `accept` (e.g. spanning both layers for the layer complex). `walls`
/// and `corners` are the image's.
pub fn attach_missing_cells(
    complex: &AdjacencyComplex,
    cells: &[CellStats],
    walls: &[Wall],
    corners: &[Corner],
    background: u32,
    accept: TetrahedronFilter,
) -> Result<(AdjacencyComplex, AttachReport)> {
    let mut out = complex.clone();
    let mut report = AttachReport::default();
    let (neighbours, corners_of) = image_links(walls, corners, background);
    let corner_positions: BTreeMap<[u32; 4], [f64; 3]> =
        corners.iter().map(|c| (c.labels, c.position)).collect();
    let walled = walled_labels(walls, background);
    let present: HashSet<u32> = out.labels.iter().copied().collect();
    let mut missing: Vec<&CellStats> = cells
        .iter()
        .filter(|c| walled.binary_search(&c.label).is_ok())
        .filter(|c| !present.contains(&c.label))
        .collect();
    missing.sort_by_key(|c| c.label);
    if missing.is_empty() {
        return Ok((out, report));
    }
    loop {
        let mut progress = false;
        let mut left = Vec::new();
        for cell in missing {
            match attach_one(
                &mut out,
                cell,
                &neighbours,
                &corners_of,
                &corner_positions,
                accept,
            )? {
                Some(added) => {
                    report.attached += 1;
                    report.tetrahedra += added;
                    progress = true;
                }
                None => left.push(cell),
            }
        }
        missing = left;
        if !progress || missing.is_empty() {
            break;
        }
    }
    let index: HashSet<u32> = out.labels.iter().copied().collect();
    for cell in missing {
        let l = cell.label;
        let reason = reason(l, &index, &neighbours, &corners_of);
        report.unattached.push((l, reason.to_string()));
    }
    Ok((out, report))
}

fn reason(
    label: u32,
    in_complex: &HashSet<u32>,
    neighbours: &BTreeMap<u32, BTreeSet<u32>>,
    corners_of: &BTreeMap<u32, Vec<[u32; 4]>>,
) -> &'static str {
    if !corners_of.contains_key(&label) {
        "no image corner (4 labels meeting) anchors it"
    } else if !neighbours
        .get(&label)
        .is_some_and(|n| n.iter().any(|x| in_complex.contains(x)))
    {
        "none of its neighbours is in the adjacency complex"
    } else {
        "no boundary triangle of its neighbours faces its barycenter"
    }
}

/// Why cell `label`, not in `complex`, could not be attached to it (see the module
/// comment), from the image `walls` and `corners`.
pub fn unattached_reason(
    label: u32,
    complex: &AdjacencyComplex,
    walls: &[Wall],
    corners: &[Corner],
    background: u32,
) -> &'static str {
    let (neighbours, corners_of) = image_links(walls, corners, background);
    let index: HashSet<u32> = complex.labels.iter().copied().collect();
    reason(label, &index, &neighbours, &corners_of)
}

/// The image neighbours of each cell (walls and common corners, background excluded) and
/// the corners of each cell.
#[allow(clippy::type_complexity)]
fn image_links(
    walls: &[Wall],
    corners: &[Corner],
    background: u32,
) -> (BTreeMap<u32, BTreeSet<u32>>, BTreeMap<u32, Vec<[u32; 4]>>) {
    let mut neighbours: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    let mut link = |a: u32, b: u32| {
        if a != b && a != background && b != background {
            neighbours.entry(a).or_default().insert(b);
            neighbours.entry(b).or_default().insert(a);
        }
    };
    for w in walls {
        link(w.labels[0], w.labels[1]);
    }
    let mut corners_of: BTreeMap<u32, Vec<[u32; 4]>> = BTreeMap::new();
    for c in corners {
        for i in 0..4 {
            for j in i + 1..4 {
                link(c.labels[i], c.labels[j]);
            }
            if c.labels[i] != background {
                corners_of.entry(c.labels[i]).or_default().push(c.labels);
            }
        }
    }
    (neighbours, corners_of)
}

/// Attaches `cell` to `complex` if a disk of facing triangles exists, trying its
/// barycenter then the centroid of its image corners as its position; returns the number
/// of tetrahedra added.
fn attach_one(
    complex: &mut AdjacencyComplex,
    cell: &CellStats,
    neighbours: &BTreeMap<u32, BTreeSet<u32>>,
    corners_of: &BTreeMap<u32, Vec<[u32; 4]>>,
    corner_positions: &BTreeMap<[u32; 4], [f64; 3]>,
    accept: TetrahedronFilter,
) -> Result<Option<usize>> {
    if complex.tetrahedra.is_empty() {
        return Ok(None);
    }
    let Some(near) = neighbours.get(&cell.label) else {
        return Ok(None);
    };
    let image_corners: Vec<[u32; 4]> = corners_of.get(&cell.label).cloned().unwrap_or_default();
    let mut positions = vec![cell.barycenter];
    if !image_corners.is_empty() {
        let mut sum = [0.0; 3];
        for c in &image_corners {
            let p = corner_positions[c];
            for a in 0..3 {
                sum[a] += p[a];
            }
        }
        positions.push(sum.map(|s| s / image_corners.len() as f64));
    }
    let closed = close_with_exterior(complex)?;
    let boundary: Vec<[u32; 3]> = closed
        .tetrahedra
        .iter()
        .filter(|t| t[3] == closed.exterior)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    let image_corners: HashSet<[u32; 4]> = image_corners.into_iter().collect();
    for p in positions {
        if let Some(disk) = facing_disk(
            complex,
            &boundary,
            cell.label,
            p,
            near,
            &image_corners,
            accept,
        ) {
            let c = complex.labels.len() as u32;
            complex.labels.push(cell.label);
            complex.positions.push(p);
            for &t in &disk {
                let mut tet = [t[0], t[1], t[2], c];
                tet.sort_unstable();
                complex.tetrahedra.push(tet);
            }
            complex.tetrahedra.sort_unstable();
            return Ok(Some(disk.len()));
        }
    }
    Ok(None)
}

/// The disk of `boundary` triangles (outward) that a cell `label` at `p` is coned over:
/// seeded by the facing triangle with an image corner of the cell, then with the most
/// neighbours of the cell among its vertices (at least 2), grown across edges to the
/// facing triangles of 3 neighbours that bring a new vertex.
fn facing_disk(
    complex: &AdjacencyComplex,
    boundary: &[[u32; 3]],
    label: u32,
    p: [f64; 3],
    near: &BTreeSet<u32>,
    image_corners: &HashSet<[u32; 4]>,
    accept: TetrahedronFilter,
) -> Option<Vec<[u32; 3]>> {
    let pos = |v: u32| complex.positions[v as usize];
    let of = |v: u32| complex.labels[v as usize];
    let neighbours_in = |t: [u32; 3]| t.iter().filter(|&&v| near.contains(&of(v))).count();
    let corner_of = |t: [u32; 3]| {
        let mut k = [label, of(t[0]), of(t[1]), of(t[2])];
        k.sort_unstable();
        image_corners.contains(&k)
    };
    let facing: Vec<usize> = (0..boundary.len())
        .filter(|&i| {
            let t = boundary[i];
            neighbours_in(t) >= 2
                && accept(label, t.map(of))
                && orient3d(pos(t[0]), pos(t[1]), pos(t[2]), p) > 0.0
        })
        .collect();
    let seed = *facing.iter().max_by_key(|&&i| {
        let t = boundary[i];
        (corner_of(t), neighbours_in(t), std::cmp::Reverse(i))
    })?;
    let mut by_edge: BTreeMap<[u32; 2], Vec<usize>> = BTreeMap::new();
    for &i in facing.iter().filter(|&&i| neighbours_in(boundary[i]) == 3) {
        let t = boundary[i];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            by_edge.entry([a.min(b), a.max(b)]).or_default().push(i);
        }
    }
    let mut disk = vec![seed];
    let mut in_disk: HashSet<usize> = [seed].into_iter().collect();
    let mut vertices: HashSet<u32> = boundary[seed].into_iter().collect();
    let mut k = 0;
    while k < disk.len() {
        let t = boundary[disk[k]];
        k += 1;
        let mut next: Vec<usize> = Vec::new();
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            for &j in by_edge.get(&[a.min(b), a.max(b)]).into_iter().flatten() {
                if !in_disk.contains(&j) {
                    next.push(j);
                }
            }
        }
        next.sort_by_key(|&j| (std::cmp::Reverse(corner_of(boundary[j])), j));
        for j in next {
            if in_disk.contains(&j) {
                continue;
            }
            let fresh: Vec<u32> = boundary[j]
                .iter()
                .copied()
                .filter(|v| !vertices.contains(v))
                .collect();
            if fresh.len() == 1 {
                in_disk.insert(j);
                vertices.insert(fresh[0]);
                disk.push(j);
            }
        }
    }
    Some(disk.into_iter().map(|i| boundary[i]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(label: u32, barycenter: [f64; 3]) -> CellStats {
        CellStats {
            label,
            voxel_count: 1,
            volume: 1.0,
            barycenter,
            layer: 0,
            at_margin: false,
            components: 1,
        }
    }

    fn wall(a: u32, b: u32) -> Wall {
        Wall {
            labels: [a.min(b), a.max(b)],
            face_counts: [1, 0, 0],
            area: 1.0,
        }
    }

    #[test]
    fn a_missing_cell_is_coned_over_the_triangles_it_faces() {
        // Cells 2..=6 in two tetrahedra sharing the triangle of cells 3, 4, 5; cell 7 below
        // the boundary triangle of cells 2, 3, 4 (z = 0), with walls to them; cell 8 with
        // walls but no corner.
        let positions = vec![
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [0.0, 4.0, 0.0],
            [0.0, 0.0, 4.0],
            [3.0, 3.0, 3.0],
        ];
        let complex = AdjacencyComplex {
            labels: vec![2, 3, 4, 5, 6],
            positions: positions.clone(),
            tetrahedra: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
        };
        let mut cells: Vec<CellStats> = (0..5).map(|i| cell(i as u32 + 2, positions[i])).collect();
        cells.push(cell(7, [1.0, 1.0, -2.0]));
        cells.push(cell(8, [-5.0, -5.0, -5.0]));
        let mut walls = vec![wall(2, 3), wall(7, 2), wall(7, 3), wall(7, 4), wall(8, 1)];
        walls.push(wall(8, 9));
        let corners = vec![Corner {
            labels: [2, 3, 4, 7],
            position: [1.0, 1.0, -0.1],
            cubes: 1,
        }];
        let (out, report) =
            attach_missing_cells(&complex, &cells, &walls, &corners, 1, &|_, _| true).unwrap();
        assert_eq!(report.attached, 1);
        assert_eq!(report.tetrahedra, 1);
        assert_eq!(report.unattached.len(), 1);
        assert_eq!(report.unattached[0].0, 8);
        assert_eq!(out.labels.len(), 6);
        assert!(out.tetrahedra.contains(&[0, 1, 2, 5]));
        crate::complex::check_tetrahedra(&out.tetrahedra, &out.positions).unwrap();
    }
}
