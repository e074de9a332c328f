//! Label volumes derived from others: the epidermis-only version of a segmentation (every
//! cell that does not touch the background set to the background), as labs produce with
//! surface-only segmentations, and the relabelling it is built on.

use rayon::prelude::*;

use super::{LabelData, LabelVolume};

/// Labels (background excluded) with a voxel 6-adjacent to a background voxel, sorted.
pub fn labels_touching_background(volume: &LabelVolume) -> Vec<u32> {
    match volume.data() {
        LabelData::U8(v) => touching(v, volume),
        LabelData::U16(v) => touching(v, volume),
        LabelData::U32(v) => touching(v, volume),
    }
}

fn touching<T: Copy + Into<u32> + Sync>(data: &[T], volume: &LabelVolume) -> Vec<u32> {
    let [nx, ny, nz] = volume.shape();
    let bg = volume.background();
    let at = |i: usize, j: usize, k: usize| data[i + nx * (j + ny * k)].into();
    let mut labels: Vec<u32> = (0..nz)
        .into_par_iter()
        .flat_map_iter(|k| {
            let mut found = Vec::new();
            for j in 0..ny {
                for i in 0..nx {
                    let l = at(i, j, k);
                    if l == bg {
                        continue;
                    }
                    let touches = (i > 0 && at(i - 1, j, k) == bg)
                        || (i + 1 < nx && at(i + 1, j, k) == bg)
                        || (j > 0 && at(i, j - 1, k) == bg)
                        || (j + 1 < ny && at(i, j + 1, k) == bg)
                        || (k > 0 && at(i, j, k - 1) == bg)
                        || (k + 1 < nz && at(i, j, k + 1) == bg);
                    if touches {
                        found.push(l);
                    }
                }
            }
            found.sort_unstable();
            found.dedup();
            found
        })
        .collect();
    labels.par_sort_unstable();
    labels.dedup();
    labels
}

/// A copy of `volume` in which every label for which `keep` is false becomes the
/// background (the background itself is kept).
pub fn keep_labels(volume: &LabelVolume, keep: impl Fn(u32) -> bool + Sync) -> LabelVolume {
    let bg = volume.background();
    let data = match volume.data() {
        LabelData::U8(v) => LabelData::U8(relabel(v, bg as u8, |l| keep(l as u32))),
        LabelData::U16(v) => LabelData::U16(relabel(v, bg as u16, |l| keep(l as u32))),
        LabelData::U32(v) => LabelData::U32(relabel(v, bg, &keep)),
    };
    LabelVolume::new(volume.shape(), volume.voxel_size(), bg, data)
        .expect("same shape and voxel size as a valid volume")
}

fn relabel<T: Copy + PartialEq + Send + Sync>(
    data: &[T],
    bg: T,
    keep: impl Fn(T) -> bool + Sync,
) -> Vec<T> {
    data.par_iter()
        .map(|&l| if l == bg || keep(l) { l } else { bg })
        .collect()
}

/// The epidermis-only segmentation of `volume`: every cell that does not touch the
/// background (6-connectivity) is set to the background, so that one curved shell of
/// cells over an unlabelled interior remains (MorphoGraphX-style surface segmentations,
/// the L1 images of the MARS-ALT time-lapses).
pub fn epidermis_only(volume: &LabelVolume) -> LabelVolume {
    let kept = labels_touching_background(volume);
    keep_labels(volume, |l| kept.binary_search(&l).is_ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epidermis_only_drops_the_cells_that_do_not_touch_the_background() {
        // 5×3×3 voxels: background 1 around a 3×1×1 row (2, 3, 4) whose middle cell 3 is
        // enclosed by 2, 4 and a cap of 5 above and below.
        let (nx, ny, nz) = (5, 3, 3);
        let mut data = vec![1u16; nx * ny * nz];
        let at = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
        for j in 0..3 {
            for i in 1..4 {
                data[at(i, j, 0)] = 5;
                data[at(i, j, 2)] = 5;
            }
        }
        data[at(1, 1, 1)] = 2;
        data[at(2, 1, 1)] = 3;
        data[at(3, 1, 1)] = 4;
        data[at(2, 0, 1)] = 5;
        data[at(2, 2, 1)] = 5;
        let volume = LabelVolume::new([nx, ny, nz], [1.0; 3], 1, LabelData::U16(data)).unwrap();
        assert_eq!(labels_touching_background(&volume), vec![2, 4, 5]);
        let shell = epidermis_only(&volume);
        assert_eq!(shell.distinct_labels(), vec![1, 2, 4, 5]);
        assert_eq!(shell.label(2, 1, 1), 1);
        assert_eq!(shell.label(1, 1, 1), 2);
    }
}
