//! [`TissueMask`]: point queries on the tissue (all non-background voxels) of a label
//! volume, plain or eroded by a ball, used by the carving criteria and by the push of the
//! exterior dual vertices onto the tissue surface.
//!
//! Tiled images: when few voxels of the image box faces are background
//! ([`TILED_FACE_BACKGROUND`]), the image is a crop inside the tissue (e.g. PlantSeg's) and
//! the box is a cut through the tissue, not its surface ([`TissueMask::box_is_cut`]). Then
//! the erosion of [`TissueMask::is_deep_tissue`] measures the distance to background voxels
//! only, a ball voxel beyond the box counting as the nearest voxel inside (the image
//! extended by replicating its faces). Without that, every point within the erosion radius
//! of the box fails, and carving eats the cells along the whole box. Images with background
//! around the tissue (meristems, even when a stack face cuts the tissue) keep the
//! reference's behaviour: the outside of the box is not tissue. Plain point queries always
//! treat the outside of the box as not tissue, so that edges and the surface push stop at
//! the box.

use crate::geometry::vec::Vec3;
use crate::image::LabelVolume;

/// Point queries on the tissue of a label volume. A point is looked up in the voxel whose
/// centre is nearest (voxel (i, j, k) is centred at (i·vx, j·vy, k·vz)); points outside the
/// image are not tissue.
#[derive(Debug, Clone)]
pub struct TissueMask<'a> {
    volume: &'a LabelVolume,
    ball: Vec<[isize; 3]>,
    box_is_cut: bool,
}

/// Largest fraction of background voxels on the image box faces for which the image counts
/// as tiled (its box a cut through the tissue). Measured on the shared data: tiled crops
/// 0.03 % (PlantSeg ovule) and 2.7 % (3D U-Net patch, an inner unlabelled pocket reaching
/// the box); meristem stacks 33–100 %.
pub const TILED_FACE_BACKGROUND: f64 = 0.1;

/// Whether at most [`TILED_FACE_BACKGROUND`] of the voxels on the faces of the image box
/// are background.
fn faces_are_tissue(volume: &LabelVolume) -> bool {
    let [nx, ny, nz] = volume.shape();
    let background = volume.background();
    let (mut total, mut outside) = (0u64, 0u64);
    for k in 0..nz {
        for j in 0..ny {
            let on_face = k == 0 || k + 1 == nz || j == 0 || j + 1 == ny;
            let step = if on_face { 1 } else { (nx - 1).max(1) };
            let mut i = 0;
            while i < nx {
                total += 1;
                outside += u64::from(volume.label(i, j, k) == background);
                i += step;
            }
        }
    }
    outside as f64 <= TILED_FACE_BACKGROUND * total as f64
}

impl<'a> TissueMask<'a> {
    /// A mask of `volume`'s tissue whose eroded queries use a ball of `erosion_radius` µm.
    pub fn new(volume: &'a LabelVolume, erosion_radius: f64) -> Self {
        let vs = volume.voxel_size();
        let half = vs.map(|v| (erosion_radius.max(0.0) / v).ceil() as isize);
        let mut ball = Vec::new();
        for k in -half[2]..=half[2] {
            for j in -half[1]..=half[1] {
                for i in -half[0]..=half[0] {
                    let d2 = (i as f64 * vs[0]).powi(2)
                        + (j as f64 * vs[1]).powi(2)
                        + (k as f64 * vs[2]).powi(2);
                    if d2 <= erosion_radius * erosion_radius {
                        ball.push([i, j, k]);
                    }
                }
            }
        }
        TissueMask {
            volume,
            ball,
            box_is_cut: faces_are_tissue(volume),
        }
    }

    /// Whether the image is tiled (see the module comment): its box is a cut through the
    /// tissue rather than the tissue surface.
    pub fn box_is_cut(&self) -> bool {
        self.box_is_cut
    }

    /// The voxel nearest to `p`, as signed indices (may be outside the image).
    fn voxel_of(&self, p: Vec3) -> [isize; 3] {
        let vs = self.volume.voxel_size();
        [0, 1, 2].map(|a| (p[a] / vs[a]).round() as isize)
    }

    /// Whether the voxel nearest to `v` inside the image (the image extended by replicating
    /// its faces) is tissue.
    fn is_tissue_voxel_clamped(&self, v: [isize; 3]) -> bool {
        let shape = self.volume.shape();
        let [i, j, k] = [0, 1, 2].map(|a| v[a].clamp(0, shape[a] as isize - 1) as usize);
        self.volume.label(i, j, k) != self.volume.background()
    }

    fn is_tissue_voxel(&self, v: [isize; 3]) -> bool {
        self.volume.label_or_background(v.map(|x| x as i64)) != self.volume.background()
    }

    /// Whether `p` falls in a tissue voxel.
    pub fn is_tissue(&self, p: Vec3) -> bool {
        p.iter().all(|x| x.is_finite()) && self.is_tissue_voxel(self.voxel_of(p))
    }

    /// Whether `p` falls in the tissue eroded by the ball: p's voxel is tissue and so is
    /// every voxel of the ball around it; beyond the image box, a ball voxel is not tissue,
    /// or for a tiled image counts as the nearest voxel inside (see the module comment).
    pub fn is_deep_tissue(&self, p: Vec3) -> bool {
        if !self.is_tissue(p) {
            return false;
        }
        let c = self.voxel_of(p);
        self.ball.iter().all(|o| {
            let v = [c[0] + o[0], c[1] + o[1], c[2] + o[2]];
            if self.box_is_cut {
                self.is_tissue_voxel_clamped(v)
            } else {
                self.is_tissue_voxel(v)
            }
        })
    }

    /// Whether the segment ab stays in the tissue, sampled every half of the smallest voxel
    /// size (both ends included).
    pub fn segment_in_tissue(&self, a: Vec3, b: Vec3) -> bool {
        let step = 0.5
            * self
                .volume
                .voxel_size()
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min);
        let length = crate::geometry::vec::distance(a, b);
        let n = ((length / step).ceil() as usize).max(1);
        (0..=n).all(|s| {
            let t = s as f64 / n as f64;
            self.is_tissue([0, 1, 2].map(|k| a[k] + t * (b[k] - a[k])))
        })
    }

    /// Whether the ray from `x` along unit `n` leaves the image box without meeting a
    /// non-tissue sample (sampled every half of the smallest voxel size): `x` looks onto
    /// a cut of the tissue by the box, not onto its surface.
    pub fn sees_box_through_tissue(&self, x: Vec3, n: Vec3) -> bool {
        let shape = self.volume.shape();
        let vs = self.volume.voxel_size();
        let inside = |p: Vec3| {
            // Strict: a point on the box face rounds to a voxel outside.
            (0..3).all(|a| p[a] > -0.5 * vs[a] && p[a] < (shape[a] as f64 - 0.5) * vs[a])
        };
        if !n.iter().all(|v| v.is_finite()) || n == [0.0; 3] {
            return false;
        }
        let step = 0.5 * self.min_voxel_size();
        let mut d = 0.0;
        loop {
            let p = [0, 1, 2].map(|a| x[a] + d * n[a]);
            if !inside(p) {
                return true;
            }
            if !self.is_tissue(p) {
                return false;
            }
            d += step;
        }
    }

    /// The smallest voxel size (µm).
    pub fn min_voxel_size(&self) -> f64 {
        self.volume
            .voxel_size()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::LabelData;

    /// A 10³ volume of 1 µm voxels, all tissue (label 2) but the background voxels listed.
    fn volume(background: &[[usize; 3]]) -> LabelVolume {
        let n = 10;
        let mut data = vec![2u16; n * n * n];
        for &[i, j, k] in background {
            data[i + n * (j + n * k)] = 1;
        }
        LabelVolume::new([n; 3], [1.0; 3], 1, LabelData::U16(data)).unwrap()
    }

    #[test]
    fn only_images_without_background_on_the_box_are_tiled() {
        let tiled = volume(&[]);
        assert!(TissueMask::new(&tiled, 1.5).box_is_cut());
        // Background on one whole face of the box: tissue with a surface.
        let face: Vec<[usize; 3]> = (0..10)
            .flat_map(|j| (0..10).map(move |i| [i, j, 9]))
            .collect();
        let surfaced = volume(&face);
        let mask = TissueMask::new(&surfaced, 1.5);
        assert!(!mask.box_is_cut());
        // The box is then the tissue's boundary for the erosion, as in the reference.
        assert!(!mask.is_deep_tissue([0.0, 4.0, 4.0]));
        assert!(mask.is_deep_tissue([4.0, 4.0, 4.0]));
    }

    #[test]
    fn erosion_ignores_the_image_box_but_not_background_voxels() {
        let tiled = volume(&[]);
        let mask = TissueMask::new(&tiled, 1.5);
        // At the corner voxel of a fully tiled image: deep tissue (the box is a cut).
        assert!(mask.is_deep_tissue([0.0, 0.0, 0.0]));
        assert!(mask.is_deep_tissue([9.0, 4.0, 0.0]));
        // Outside the box: not tissue at all.
        assert!(!mask.is_deep_tissue([-1.0, 4.0, 4.0]));
        assert!(!mask.is_tissue([10.0, 4.0, 4.0]));
        let holed = volume(&[[5, 5, 5]]);
        let mask = TissueMask::new(&holed, 1.5);
        assert!(!mask.is_deep_tissue([4.0, 5.0, 5.0]));
        assert!(mask.is_deep_tissue([2.0, 5.0, 5.0]));
    }

    #[test]
    fn rays_see_the_box_through_tissue_only() {
        let holed = volume(&[[5, 5, 8]]);
        let mask = TissueMask::new(&holed, 0.0);
        assert!(mask.sees_box_through_tissue([5.0, 5.0, 5.0], [1.0, 0.0, 0.0]));
        assert!(mask.sees_box_through_tissue([5.0, 5.0, 5.0], [0.0, 0.0, -1.0]));
        // Towards +z the ray meets the background voxel (5, 5, 8) before the box.
        assert!(!mask.sees_box_through_tissue([5.0, 5.0, 5.0], [0.0, 0.0, 1.0]));
        assert!(!mask.sees_box_through_tissue([5.0, 5.0, 5.0], [0.0; 3]));
    }
}
