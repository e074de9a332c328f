//! The position of each cell in the adjacency complex: its image barycenter (paper
//! §2.3.1), except for a connected cell whose barycenter lies in another label (a bent or
//! hollow cell: its barycenter's voxel belongs to a neighbour), which is placed at the centre
//! of its voxel nearest to the barycenter. A vertex outside its cell puts the neighbour it
//! lies in between the cell and its other neighbours: on p194-t2, cell 883 (a large cell
//! cut by the top box face, barycenter in cell 873) lost 44 of its image adjacencies; placed
//! inside, the cell 2-adjacency goes from 0.9445 to 0.946 and the wall recall from 0.987 to
//! 0.989. Cells of several components keep their barycenter (it lies between the pieces by
//! nature, and the nearest voxel may be a stray fragment).

use std::borrow::Cow;

use crate::analysis::CellStats;
use crate::geometry::vec::{Vec3, distance};
use crate::image::LabelVolume;

/// The voxel (i, j, k) whose centre is nearest to `p` (µm), clamped to the volume.
fn voxel_of(volume: &LabelVolume, p: Vec3) -> [usize; 3] {
    let shape = volume.shape();
    let size = volume.voxel_size();
    [0, 1, 2].map(|a| {
        let i = (p[a] / size[a]).round();
        if i.is_finite() && i > 0.0 {
            (i as usize).min(shape[a] - 1)
        } else {
            0
        }
    })
}

/// Whether `cell` is connected and its barycenter's voxel holds another label.
fn misplaced(volume: &LabelVolume, cell: &CellStats) -> bool {
    let [i, j, k] = voxel_of(volume, cell.barycenter);
    cell.label != volume.background()
        && cell.components == 1
        && cell.voxel_count > 0
        && volume.label(i, j, k) != cell.label
}

/// `cells` with the position of each misplaced cell (connected, barycenter in another label)
/// moved to the centre of its voxel nearest to the barycenter (the first in x-fastest order on
/// a tie); borrowed unchanged when no cell is misplaced (one voxel lookup per cell, then one
/// scan of the volume when some are).
pub fn cells_placed_inside<'a>(
    volume: &LabelVolume,
    cells: &'a [CellStats],
) -> Cow<'a, [CellStats]> {
    let mut moved: Vec<(u32, Vec3, f64, Vec3)> = cells
        .iter()
        .filter(|c| misplaced(volume, c))
        .map(|c| (c.label, c.barycenter, f64::INFINITY, c.barycenter))
        .collect();
    if moved.is_empty() {
        return Cow::Borrowed(cells);
    }
    moved.sort_unstable_by_key(|m| m.0);
    let labels: Vec<u32> = moved.iter().map(|m| m.0).collect();
    for (index, l) in volume.voxels_labelled(&labels) {
        let Ok(m) = labels.binary_search(&l) else {
            continue;
        };
        let [i, j, k] = volume.voxel_of(index);
        let p = volume.position(i, j, k);
        let d = distance(p, moved[m].1);
        if d < moved[m].2 {
            moved[m].2 = d;
            moved[m].3 = p;
        }
    }
    let mut placed = cells.to_vec();
    for c in &mut placed {
        if let Ok(m) = moved.binary_search_by_key(&c.label, |m| m.0) {
            c.barycenter = moved[m].3;
        }
    }
    Cow::Owned(placed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::LabelData;

    /// A 9×9×3 image: a U-shaped cell 2 around cell 3 (which holds the U's barycenter),
    /// background 1 elsewhere.
    fn u_shape() -> LabelVolume {
        let (nx, ny, nz) = (9, 9, 3);
        let mut data = vec![1u16; nx * ny * nz];
        for k in 0..nz {
            for j in 1..8 {
                for i in 1..8 {
                    let label = if (3..6).contains(&i) && j >= 3 { 3 } else { 2 };
                    data[i + nx * (j + ny * k)] = label;
                }
            }
        }
        LabelVolume::new([nx, ny, nz], [1.0; 3], 1, LabelData::U16(data)).unwrap()
    }

    fn stats(volume: &LabelVolume, label: u32, components: u32) -> CellStats {
        let [nx, ny, nz] = volume.shape();
        let (mut sum, mut n) = ([0.0; 3], 0u64);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if volume.label(i, j, k) == label {
                        let p = volume.position(i, j, k);
                        (0..3).for_each(|a| sum[a] += p[a]);
                        n += 1;
                    }
                }
            }
        }
        CellStats {
            label,
            voxel_count: n,
            volume: n as f64,
            barycenter: sum.map(|s| s / n as f64),
            layer: 1,
            at_margin: false,
            components,
        }
    }

    #[test]
    fn a_cell_whose_barycenter_is_in_its_neighbour_moves_inside() {
        let volume = u_shape();
        let cells = [stats(&volume, 2, 1), stats(&volume, 3, 1)];
        let [i, j, k] = voxel_of(&volume, cells[0].barycenter);
        assert_eq!(volume.label(i, j, k), 3, "the U's barycenter is in cell 3");
        let placed = cells_placed_inside(&volume, &cells);
        let p = placed[0].barycenter;
        let [i, j, k] = voxel_of(&volume, p);
        assert_eq!(volume.label(i, j, k), 2, "placed in its own voxel {p:?}");
        // The nearest of the U's voxels: the bottom of the U, straight below the barycenter.
        assert_eq!([p[0], p[1]], [4.0, 2.0]);
        assert_eq!(placed[1], cells[1], "cell 3 holds its barycenter");
    }

    #[test]
    fn cells_holding_their_barycenter_or_in_pieces_are_borrowed_unchanged() {
        let volume = u_shape();
        let cells = [stats(&volume, 2, 2), stats(&volume, 3, 1)];
        assert!(matches!(
            cells_placed_inside(&volume, &cells),
            Cow::Borrowed(_)
        ));
    }
}
