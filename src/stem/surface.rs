//! The tissue surface as STEM follows it: rays through the label volume from an outer-wall
//! vertex to its cell's boundary with the background, the projection of the outer vertices
//! onto that surface, and [`ImageTargets`], the image targets of the optimization (the
//! boundary index's nearest points, and those rays for the outer walls).
//!
//! Why rays: the nearest point of a cell's boundary with the background is the right target
//! where the mesh already lies close to it, but not where a cell bulges out of the tissue
//! (the epidermal cells of seg_2_ok stand up to 8 µm above their neighbours) or where the
//! image box cuts the tissue a few µm beyond DRACO's closing walls: there the nearest
//! boundary point lies on the side of the bulge, or on a neighbour's surface, and the wall
//! is never pulled up to the top. Along the wall's outward normal, the ray meets the
//! surface where the wall should be. Measured on the DRACO-Star meshes (ten estimators by
//! the independent evaluator), image accuracy after STEM with the image weight 0.5, nearest
//! points only → rays in the projection → rays in the optimization too: seg_2_ok 0.908 →
//! 0.920 → 0.925, p194-t2 0.884 → 0.894 → 0.895.

use crate::geometry::vec::{Vec3, add, cross, normalize, scale, sub};
use crate::image::LabelVolume;
use crate::mesh::{TissueMesh, Topology};

use super::forces::AttachTargets;
use super::guard::{GuardStats, apply_moves};
use super::image_target::ImageBoundary;
use super::skeleton::{Skeleton, VertexKind};

/// Where the ray from `x` along the unit vector `n` meets the boundary of `cell` with the
/// background, within `search` µm: outwards when `x` lies in the tissue (the last tissue
/// sample before the first background one must be `cell`), inwards (against `n`) when it
/// lies outside (the first tissue sample must be `cell`). Samples every half of the smallest
/// voxel side, each taking the label of its nearest voxel; the outside of the image box is
/// background, so that a cell cut by the box meets it on the box face. None when the ray
/// meets another cell first, or nothing within `search`.
pub fn ray_to_surface(
    volume: &LabelVolume,
    cell: u32,
    x: Vec3,
    n: Vec3,
    search: f64,
) -> Option<Vec3> {
    if search.is_nan() || search <= 0.0 || !n.iter().chain(&x).all(|c| c.is_finite()) {
        return None;
    }
    let background = volume.background();
    let start = label_at(volume, x);
    let outside = start == background;
    let direction = if outside { scale(n, -1.0) } else { n };
    let step = 0.5
        * volume
            .voxel_size()
            .into_iter()
            .fold(f64::INFINITY, f64::min);
    let mut previous = start;
    let mut d = step;
    while d <= search {
        let l = label_at(volume, add(x, scale(direction, d)));
        let crossed = if outside {
            l != background
        } else {
            l == background
        };
        if crossed {
            let own = if outside { l } else { previous };
            return (own == cell).then(|| add(x, scale(direction, d - 0.5 * step)));
        }
        previous = l;
        d += step;
    }
    None
}

/// The label of the voxel nearest to `p` (the background outside the image box).
fn label_at(volume: &LabelVolume, p: Vec3) -> u32 {
    let vs = volume.voxel_size();
    // `as` saturates: a finite position far outside the box stays outside it.
    let v: [f64; 3] = std::array::from_fn(|a| (p[a] / vs[a]).round());
    if v.iter().any(|x| !x.is_finite()) {
        return volume.background();
    }
    volume.label_or_background(v.map(|x| x as i64))
}

/// The outward unit normal of vertex `v` of `mesh`: the sum of the area vectors of its
/// triangles with the exterior, each pointing out of its cell (zero, or not finite, for a
/// vertex with no such triangle).
pub fn outward_normal(mesh: &TissueMesh, topology: &Topology, v: usize) -> Vec3 {
    let mut n = [0.0; 3];
    for &t in topology.vertex_triangles.row(v) {
        let cells = mesh.triangle_cells[t as usize];
        let sign = if cells[1] == mesh.exterior {
            1.0
        } else if cells[0] == mesh.exterior {
            -1.0
        } else {
            continue;
        };
        let [a, b, c] = mesh.triangle_points(t as usize);
        n = add(n, scale(cross(sub(b, a), sub(c, a)), sign));
    }
    normalize(n)
}

/// STEM's image targets: the nearest points of the boundary index, and for outer-wall
/// vertices the ray to their cell's surface ([`ray_to_surface`], up to `ray_distance` µm),
/// smoothed by the index's fit around the ray's hit.
pub struct ImageTargets<'a> {
    /// The image boundary index.
    pub boundary: &'a ImageBoundary,
    /// The label volume the rays go through.
    pub volume: &'a LabelVolume,
    /// Longest ray, µm (0: the outer walls take nearest points too).
    pub ray_distance: f64,
    /// Radius of the smoothing search around a ray's hit, µm.
    pub fit_distance: f64,
}

impl ImageTargets<'_> {
    /// The ray target of an outer-wall vertex of `cell` at `x` with outward normal `n`,
    /// within `search` µm.
    fn ray_target(&self, cell: u32, x: Vec3, n: Vec3, search: f64) -> Option<Vec3> {
        let hit = ray_to_surface(self.volume, cell, x, n, search)?;
        let pair = [cell, self.volume.background()];
        self.boundary
            .wall_target(pair, hit, self.fit_distance)
            .or(Some(hit))
    }
}

impl AttachTargets for ImageTargets<'_> {
    fn wall(&self, pair: [u32; 2], x: Vec3, max_distance: f64) -> Option<Vec3> {
        self.boundary.wall_target(pair, x, max_distance)
    }
    fn junction(&self, triple: [u32; 3], x: Vec3, max_distance: f64) -> Option<Vec3> {
        self.boundary.junction_target(triple, x, max_distance)
    }
    fn outer_wall(&self, cell: u32, x: Vec3, n: Vec3) -> Option<Vec3> {
        self.ray_target(cell, x, n, self.ray_distance)
    }
}

/// Moves the outer vertices (those touching the exterior) onto the tissue surface: wall
/// vertices along their outward normal to their cell's boundary with the background
/// (within `ray_distance` µm), else to its nearest point (or the nearest point of the tissue
/// surface) within `max_distance`; surface-junction vertices to the image's junction line
/// of their two cells and the background within `max_distance`; guarded (no move makes
/// walls cross, `tolerated` pairs excepted).
pub fn project_onto_surface(
    mesh: &mut TissueMesh,
    targets: &ImageTargets,
    ray_distance: f64,
    max_distance: f64,
    tolerated: &mut Vec<[u32; 2]>,
) -> GuardStats {
    let topo = mesh.topology();
    let skeleton = Skeleton::new(mesh, &topo, None);
    let boundary = targets.boundary;
    let proposed: Vec<Vec3> = (0..mesh.vertices.len())
        .map(|v| {
            let x = mesh.vertices[v];
            if !topo.epidermal_vertices[v] {
                return x;
            }
            let target = match (skeleton.kind(v), topo.vertex_labels.row(v)) {
                (VertexKind::Wall, &[a, b]) => {
                    let cell = if a == mesh.exterior { b } else { a };
                    let n = outward_normal(mesh, &topo, v);
                    targets
                        .ray_target(cell, x, n, ray_distance)
                        .or_else(|| boundary.wall_target([a, b], x, max_distance))
                        .or_else(|| boundary.surface_target(x, max_distance))
                }
                (VertexKind::Junction, &[a, b, c]) => {
                    boundary.junction_target([a, b, c], x, max_distance)
                }
                _ => None,
            };
            target.unwrap_or(x)
        })
        .collect();
    apply_moves(mesh, &topo.vertex_triangles, &proposed, tolerated)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::{LabelData, LabelVolume};

    /// A 20³ image of 1 µm voxels, background 1: cell 2 fills z < 10, cell 3 stands on it
    /// as a 4×4 column up to z = 15.
    fn bulge() -> LabelVolume {
        let n = 20;
        let mut data = vec![1u16; n * n * n];
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let column = (8..12).contains(&i) && (8..12).contains(&j);
                    data[i + n * (j + n * k)] = if k < 10 {
                        2
                    } else if column && k < 15 {
                        3
                    } else {
                        1
                    };
                }
            }
        }
        LabelVolume::new([n, n, n], [1.0; 3], 1, LabelData::U16(data)).unwrap()
    }

    #[test]
    fn rays_meet_the_cells_surface_outwards_and_inwards() {
        let v = bulge();
        let up = [0.0, 0.0, 1.0];
        let hit = ray_to_surface(&v, 3, [9.5, 9.5, 11.0], up, 10.0).unwrap();
        assert!((hit[2] - 14.5).abs() <= 0.5, "top of the column: {hit:?}");
        let hit = ray_to_surface(&v, 3, [9.5, 9.5, 18.0], up, 10.0).unwrap();
        assert!((hit[2] - 14.5).abs() <= 0.5, "inwards from above: {hit:?}");
        assert_eq!(
            ray_to_surface(&v, 3, [9.5, 9.5, 11.0], up, 2.0),
            None,
            "too far"
        );
        // From inside cell 2 beside the column the ray leaves cell 2 into the background.
        let hit = ray_to_surface(&v, 2, [3.0, 3.0, 5.0], up, 10.0).unwrap();
        assert!((hit[2] - 9.5).abs() <= 0.5, "{hit:?}");
        // From cell 2 under the column it meets cell 3's surface, not its own: none.
        assert_eq!(ray_to_surface(&v, 2, [9.5, 9.5, 5.0], up, 15.0), None);
        // The image box is the surface of a cell it cuts.
        let hit = ray_to_surface(&v, 2, [3.0, 3.0, 5.0], [-1.0, 0.0, 0.0], 10.0).unwrap();
        assert!((hit[0] + 0.5).abs() <= 0.5, "box face at x = -0.5: {hit:?}");
        assert_eq!(
            ray_to_surface(&v, 2, [3.0, 3.0, 5.0], [f64::NAN; 3], 10.0),
            None
        );
    }
}
