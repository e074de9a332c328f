//! Corners on the image box: the label 4-tuples of the 2×2×2 cubes that straddle the box
//! faces, the voxels outside the image counting as background. Where a stack face or a
//! crop cuts the tissue, the cells cut open there meet "the exterior" along the box in the
//! mesh (DRACO closes them with it), but the image analysis has no corner there, so the
//! optimization has no target and the dual vertices there no anchor. These corners are
//! the image's own arrangement of the cells on the box faces, for the reconstruction only:
//! the quality estimators keep the analysis corners. DRACO uses them to anchor the cells it
//! attaches and its dual vertices (`draco::pipeline::anchor_corners`), and for the exterior
//! pairs of the box cells, neutral in the optimization's pair term
//! (`draco::pipeline::image_pairs`). As optimization targets (4-tuples to match) they were
//! measured and left out: on p194-t2 the cell 2-adjacency went from 0.933 to 0.931, on the
//! ovule crop from 0.76 to 0.68. As STEM corner targets too: p194-t2's image accuracy
//! after STEM 0.895 → 0.897 only, and the 3D U-Net patch crop no longer untangled (8
//! pairs left).

use std::collections::BTreeMap;

use super::Corner;
use crate::image::LabelVolume;

/// The box corners of `volume` (see the module comment) whose 4-tuple is not one of
/// `corners` (the analysis corners), sorted by labels. Each is a 4-tuple with the
/// background, at the mean centre of its cubes (µm).
pub fn box_corners(volume: &LabelVolume, corners: &[Corner]) -> Vec<Corner> {
    let shape = volume.shape().map(|n| n as i64);
    let bg = volume.background();
    let vs = volume.voxel_size();
    let label = |p: [i64; 3]| volume.label_or_background(p);
    let straddles = |a: usize, x: i64| x == -1 || x == shape[a] - 1;
    let mut sums: BTreeMap<[u32; 4], ([f64; 3], u32)> = BTreeMap::new();
    for a in 0..3 {
        let (u, v) = ((a + 1) % 3, (a + 2) % 3);
        for side in [-1, shape[a] - 1] {
            for x in -1..shape[u] {
                for y in -1..shape[v] {
                    let mut base = [0i64; 3];
                    base[a] = side;
                    base[u] = x;
                    base[v] = y;
                    // A cube on several faces is visited on the first one only.
                    if (0..a).any(|b| straddles(b, base[b])) {
                        continue;
                    }
                    let mut labels: Vec<u32> = (0..8)
                        .map(|c| {
                            label([
                                base[0] + (c & 1),
                                base[1] + ((c >> 1) & 1),
                                base[2] + ((c >> 2) & 1),
                            ])
                        })
                        .collect();
                    labels.sort_unstable();
                    labels.dedup();
                    if labels.len() < 4 {
                        continue;
                    }
                    let centre: [f64; 3] = std::array::from_fn(|k| (base[k] as f64 + 0.5) * vs[k]);
                    let others: Vec<u32> = labels.iter().copied().filter(|&l| l != bg).collect();
                    for i in 0..others.len() {
                        for j in i + 1..others.len() {
                            for k in j + 1..others.len() {
                                let mut t = [bg, others[i], others[j], others[k]];
                                t.sort_unstable();
                                let e = sums.entry(t).or_insert(([0.0; 3], 0));
                                for (sum, c) in e.0.iter_mut().zip(centre) {
                                    *sum += c;
                                }
                                e.1 += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    let known: std::collections::HashSet<[u32; 4]> = corners.iter().map(|c| c.labels).collect();
    sums.into_iter()
        .filter(|(t, _)| !known.contains(t))
        .map(|(labels, (sum, n))| Corner {
            labels,
            position: sum.map(|s| s / f64::from(n)),
            cubes: n,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::LabelData;

    #[test]
    fn cells_meeting_on_a_cut_face_give_a_corner_there() {
        // A 2×2×1 image of four cells: every box face cuts them; the cube straddling the
        // z = 0 face at (0, 0) holds the 4 cells and the outside.
        let volume =
            LabelVolume::new([2, 2, 1], [1.0; 3], 1, LabelData::U16(vec![2, 3, 4, 5])).unwrap();
        let corners = box_corners(&volume, &[]);
        let labels: Vec<[u32; 4]> = corners.iter().map(|c| c.labels).collect();
        assert_eq!(
            labels,
            vec![[1, 2, 3, 4], [1, 2, 3, 5], [1, 2, 4, 5], [1, 3, 4, 5]]
        );
        // Two cubes (z = −1 and z = 0 bases) hold all four cells: the mean is at z = 0.
        let c = &corners[0];
        assert_eq!(c.position, [0.5, 0.5, 0.0]);
        let known = vec![corners[0].clone()];
        assert_eq!(box_corners(&volume, &known).len(), 3);
    }
}
