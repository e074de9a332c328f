//! Near corners: anchors for the cells that have walls but no corner at all. A corner is a
//! 2×2×2 voxel cube holding four labels; a cell whose junction lines never meet inside
//! such a cube (a thin cell between two others that do not touch, the four labels a voxel
//! apart) has none, so nothing anchors its dual vertices and DRACO cannot attach it
//! (p194-t2: cell 311, between the background, 244 and 945). For such a cell, its near
//! corners are the label 4-tuples (the cell and three others, the outside of the image box
//! counting as background) of the smallest cubic windows around its voxels that hold
//! four labels: 3×3×3, else 5×5×5. They are for the reconstruction only, like the box
//! corners (`draco::pipeline::anchor_corners`): the quality estimators keep the analysis
//! corners.

use std::collections::BTreeMap;

use super::Corner;
use crate::image::LabelVolume;

/// Largest window radius tried (voxels): windows of 3×3×3, then 5×5×5.
const MAX_RADIUS: i64 = 2;

/// The near corners of the cells `labels` of `volume` (see the module comment), sorted by
/// labels: for each cell, the 4-tuples of the smallest windows around its voxels that hold
/// exactly four labels, each at the mean centre of its windows (µm). A cell with no such
/// window within [`MAX_RADIUS`] gets none.
pub fn near_corners(volume: &LabelVolume, labels: &[u32]) -> Vec<Corner> {
    let mut wanted = labels.to_vec();
    wanted.sort_unstable();
    wanted.dedup();
    if wanted.is_empty() {
        return Vec::new();
    }
    let voxels = cell_voxels(volume, &wanted);
    let mut found: BTreeMap<[u32; 4], ([f64; 3], u32)> = BTreeMap::new();
    for (_, cell_voxels) in voxels {
        for radius in 1..=MAX_RADIUS {
            let tuples = window_tuples(volume, &cell_voxels, radius);
            if tuples.is_empty() {
                continue;
            }
            for (t, (sum, n)) in tuples {
                let e = found.entry(t).or_insert(([0.0; 3], 0));
                for (s, x) in e.0.iter_mut().zip(sum) {
                    *s += x;
                }
                e.1 += n;
            }
            break;
        }
    }
    found
        .into_iter()
        .map(|(labels, (sum, n))| Corner {
            labels,
            position: sum.map(|s| s / f64::from(n)),
            cubes: n,
        })
        .collect()
}

/// The voxels of each cell of `wanted` (sorted), in scan order.
fn cell_voxels(volume: &LabelVolume, wanted: &[u32]) -> BTreeMap<u32, Vec<[i64; 3]>> {
    let mut voxels: BTreeMap<u32, Vec<[i64; 3]>> = BTreeMap::new();
    for (index, label) in volume.voxels_labelled(wanted) {
        let v = volume.voxel_of(index);
        voxels.entry(label).or_default().push(v.map(|x| x as i64));
    }
    voxels
}

/// The 4-tuples of the windows of `radius` centred on `voxels` that hold exactly four
/// labels, with the sum of their centres (µm) and their count.
fn window_tuples(
    volume: &LabelVolume,
    voxels: &[[i64; 3]],
    radius: i64,
) -> BTreeMap<[u32; 4], ([f64; 3], u32)> {
    let vs = volume.voxel_size();
    let mut tuples: BTreeMap<[u32; 4], ([f64; 3], u32)> = BTreeMap::new();
    let mut seen = Vec::with_capacity(8);
    for &v in voxels {
        seen.clear();
        'window: for dz in -radius..=radius {
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    let l = volume.label_or_background([v[0] + dx, v[1] + dy, v[2] + dz]);
                    if !seen.contains(&l) {
                        seen.push(l);
                        if seen.len() > 4 {
                            break 'window;
                        }
                    }
                }
            }
        }
        if seen.len() != 4 {
            continue;
        }
        let mut t = [seen[0], seen[1], seen[2], seen[3]];
        t.sort_unstable();
        let e = tuples.entry(t).or_insert(([0.0; 3], 0));
        for a in 0..3 {
            e.0[a] += v[a] as f64 * vs[a];
        }
        e.1 += 1;
    }
    tuples
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::LabelData;

    /// Background 1; cells 2 (x 1..=3) and 3 (x 5..=7) apart, cell 5 the one-voxel slab
    /// between them (x = 4), all for y, z in 1..=6.
    fn slab_between_two_cells() -> LabelVolume {
        let n = 9;
        let mut data = vec![1u16; n * n * n];
        for k in 1..=6 {
            for j in 1..=6 {
                for i in 1..=7 {
                    data[i + n * (j + n * k)] = match i {
                        1..=3 => 2,
                        4 => 5,
                        _ => 3,
                    };
                }
            }
        }
        LabelVolume::new([n; 3], [0.5; 3], 1, LabelData::U16(data)).unwrap()
    }

    #[test]
    fn a_slab_between_two_cells_gets_the_corner_of_its_four_labels() {
        let volume = slab_between_two_cells();
        // No 2×2×2 cube holds four labels: cells 2 and 3 never touch.
        let analysis = crate::analysis::analyze(
            &volume,
            &crate::analysis::AnalysisOptions::default(),
            &crate::progress::Progress::none(),
        )
        .unwrap();
        assert!(
            analysis.corners.iter().all(|c| !c.labels.contains(&5)),
            "{:?}",
            analysis.corners
        );
        let corners = near_corners(&volume, &[5]);
        assert_eq!(
            corners.iter().map(|c| c.labels).collect::<Vec<_>>(),
            vec![[1, 2, 3, 5]]
        );
        // On the slab's rim (x = 4 µm·2), within its extent.
        let c = &corners[0];
        assert!((c.position[0] - 2.0).abs() < 1e-9, "{c:?}");
        assert!(c.position[1] >= 0.5 && c.position[1] <= 3.0, "{c:?}");
        assert!(near_corners(&volume, &[]).is_empty());
    }
}
