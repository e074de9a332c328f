//! The near pairs of a mesh during a batch of moves: for every triangle, the triangles
//! whose bounding boxes over the batch (each vertex anywhere between its old and its new
//! position) overlap its own.
//!
//! Any two triangles whose boxes overlap at some state of the batch are near pairs, so
//! the intersecting pairs involving some triangles are found by testing their near pairs
//! only: one grid enumeration per batch, then no grid to search in the back-off rounds of
//! the embedding guard ([`crate::stem::guard`]), which test only the triangles they moved.

use super::{Grid, bounding_box, boxes_overlap, mesh_triangles_intersect};
use crate::geometry::vec::Vec3;
use crate::mesh::TissueMesh;
use rayon::prelude::*;

/// Triangles per parallel task of a check.
const CHUNK: usize = 256;

/// The near pairs of a mesh (see the module documentation).
pub struct NearPairs {
    /// The triangles the list was built for.
    triangles: Vec<[u32; 3]>,
    /// Per vertex, the lowest and the highest corner it may reach.
    range: Vec<[Vec3; 2]>,
    /// Row starts of `near`, one row per triangle.
    offsets: Vec<u32>,
    /// The near triangles of each triangle.
    near: Vec<u32>,
}

impl NearPairs {
    /// The near pairs of `mesh` for each vertex anywhere in the box of its current
    /// position and its position in `targets` (one per vertex): valid for any positions
    /// on the segments between the two, as long as the triangles do not change (None for
    /// a mesh without vertices).
    pub fn covering(mesh: &TissueMesh, targets: &[Vec3]) -> Option<NearPairs> {
        if mesh.vertices.is_empty() {
            return None;
        }
        let range: Vec<[Vec3; 2]> = mesh
            .vertices
            .iter()
            .zip(targets)
            .map(|(p, q)| [0, 1, 2].map(|k| [p[k].min(q[k]), p[k].max(q[k])]))
            .map(|r| [r.map(|x| x[0]), r.map(|x| x[1])])
            .collect();
        let boxes: Vec<[Vec3; 2]> = mesh.triangles.iter().map(|t| reach(&range, *t)).collect();
        let grid = Grid::of_boxes(&boxes)?;
        let mut keyed: Vec<(u64, u32)> = (0..boxes.len() as u32)
            .into_par_iter()
            .flat_map_iter(|t| grid.cells_of(boxes[t as usize]).map(move |k| (k, t)))
            .collect();
        keyed.par_sort_unstable();
        // Each pair is decided once, in the cell of the low corner of its boxes'
        // intersection (the order of the pairs is that of the cells: deterministic).
        let groups: Vec<&[(u64, u32)]> = keyed
            .chunk_by(|x, y| x.0 == y.0)
            .filter(|b| b.len() > 1)
            .collect();
        let pairs: Vec<[u32; 2]> = groups
            .par_iter()
            .flat_map_iter(|bucket| {
                let mut found = Vec::new();
                for (i, &(key, t)) in bucket.iter().enumerate() {
                    for &(_, u) in &bucket[i + 1..] {
                        if grid.decides_pair(key, boxes[t as usize], boxes[u as usize]) {
                            found.push([t, u]);
                        }
                    }
                }
                found
            })
            .collect();
        let (offsets, near) = rows(boxes.len(), &pairs);
        Some(NearPairs {
            triangles: mesh.triangles.clone(),
            range,
            offsets,
            near,
        })
    }

    /// Whether the list holds for `mesh`'s triangles at `positions` (one per vertex):
    /// the same triangles, every vertex within its range.
    pub fn covers(&self, mesh: &TissueMesh, positions: &[Vec3]) -> bool {
        self.triangles == mesh.triangles
            && positions.len() == self.range.len()
            && positions
                .par_iter()
                .zip(&self.range)
                .all(|(p, [lo, hi])| (0..3).all(|a| lo[a] <= p[a] && p[a] <= hi[a]))
    }

    /// The near triangles of triangle `t`.
    pub fn of(&self, t: u32) -> &[u32] {
        let t = t as usize;
        &self.near[self.offsets[t] as usize..self.offsets[t + 1] as usize]
    }

    /// Number of near pairs (each counted once).
    pub fn len(&self) -> usize {
        self.near.len() / 2
    }

    /// Whether no two triangles are near.
    pub fn is_empty(&self) -> bool {
        self.near.is_empty()
    }

    /// The intersecting pairs (t, u), t < u, of `mesh` where t or u is one of `triangles`
    /// (sorted, unique), sorted. `boxes` holds the bounding box of every triangle at the
    /// current positions ([`triangle_boxes`]), and the list must cover them
    /// ([`NearPairs::covers`]).
    pub fn crossings_involving(
        &self,
        mesh: &TissueMesh,
        boxes: &[[Vec3; 2]],
        triangles: &[u32],
    ) -> Vec<[u32; 2]> {
        // A pair of two listed triangles is tested from its smaller one only.
        let marked: Vec<bool> = if 8 * triangles.len() > self.triangles.len() {
            let mut m = vec![false; self.triangles.len()];
            for &t in triangles {
                m[t as usize] = true;
            }
            m
        } else {
            Vec::new()
        };
        let listed = |u: u32| match marked.is_empty() {
            true => triangles.binary_search(&u).is_ok(),
            false => marked[u as usize],
        };
        let mut pairs: Vec<[u32; 2]> = triangles
            .par_chunks(CHUNK)
            .flat_map_iter(|chunk| {
                let mut found = Vec::new();
                for &t in chunk {
                    let bt = boxes[t as usize];
                    for &u in self.of(t) {
                        if (u < t && listed(u)) || !boxes_overlap(bt, boxes[u as usize]) {
                            continue;
                        }
                        if mesh_triangles_intersect(mesh, t, u) {
                            found.push([t.min(u), t.max(u)]);
                        }
                    }
                }
                found
            })
            .collect();
        pairs.par_sort_unstable();
        pairs
    }
}

/// The rows of `n` triangles listing each of `pairs` from both sides (in the order of
/// `pairs`): row starts and concatenated rows.
fn rows(n: usize, pairs: &[[u32; 2]]) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; n + 1];
    for &[t, u] in pairs {
        offsets[t as usize + 1] += 1;
        offsets[u as usize + 1] += 1;
    }
    for t in 0..n {
        offsets[t + 1] += offsets[t];
    }
    let mut next = offsets.clone();
    let mut near = vec![0u32; 2 * pairs.len()];
    for &[t, u] in pairs {
        near[next[t as usize] as usize] = u;
        next[t as usize] += 1;
        near[next[u as usize] as usize] = t;
        next[u as usize] += 1;
    }
    (offsets, near)
}

/// The box of triangle `t` over every position its vertices may reach.
fn reach(range: &[[Vec3; 2]], t: [u32; 3]) -> [Vec3; 2] {
    let [a, b, c] = t.map(|v| range[v as usize]);
    [
        [0, 1, 2].map(|k| a[0][k].min(b[0][k]).min(c[0][k])),
        [0, 1, 2].map(|k| a[1][k].max(b[1][k]).max(c[1][k])),
    ]
}

/// The bounding box of every triangle of `mesh` at its current positions.
pub fn triangle_boxes(mesh: &TissueMesh) -> Vec<[Vec3; 2]> {
    (0..mesh.triangles.len())
        .into_par_iter()
        .map(|t| bounding_box(mesh.triangle_points(t)))
        .collect()
}

/// Updates `boxes` (as [`triangle_boxes`]) for `triangles`, moved since.
pub fn update_boxes(mesh: &TissueMesh, boxes: &mut [[Vec3; 2]], triangles: &[u32]) {
    for &t in triangles {
        boxes[t as usize] = bounding_box(mesh.triangle_points(t as usize));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::intersections::crossing_triangle_pairs;
    use crate::mesh::test_meshes::icosphere;

    /// A deterministic pseudo-random sequence in [0, 1).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn near_pairs_find_every_crossing_anywhere_between_the_old_and_the_new_positions() {
        let sphere = icosphere(2.0, [0.0; 3], 3, 2);
        let mut state = 7;
        let targets: Vec<Vec3> = sphere
            .vertices
            .iter()
            .map(|v| v.map(|x| x + 0.6 * (2.0 * lcg(&mut state) - 1.0)))
            .collect();
        let near = NearPairs::covering(&sphere, &targets).unwrap();
        assert!(!near.is_empty());
        // Each pair listed from both sides.
        for t in 0..sphere.triangles.len() as u32 {
            for &u in near.of(t) {
                assert!(near.of(u).contains(&t));
            }
        }
        let every: Vec<u32> = (0..sphere.triangles.len() as u32).collect();
        let some: Vec<u32> = every.iter().copied().step_by(7).collect();
        // The targets, then halfway back twice (as the guard moves vertices back).
        let mut moved = sphere.clone();
        moved.vertices.clone_from(&targets);
        for round in 0..3 {
            if round > 0 {
                for (v, o) in moved.vertices.iter_mut().zip(&sphere.vertices) {
                    *v = [0, 1, 2].map(|k| (v[k] + o[k]) * 0.5);
                }
            }
            assert!(near.covers(&moved, &moved.vertices));
            let all = crossing_triangle_pairs(&moved);
            assert!(round > 0 || !all.is_empty(), "the noise tangles the sphere");
            let boxes = triangle_boxes(&moved);
            assert_eq!(near.crossings_involving(&moved, &boxes, &every), all);
            let expected: Vec<[u32; 2]> = all
                .iter()
                .copied()
                .filter(|p| some.contains(&p[0]) || some.contains(&p[1]))
                .collect();
            assert_eq!(near.crossings_involving(&moved, &boxes, &some), expected);
        }
        // A vertex beyond its segment, or other triangles: the list does not cover them.
        let mut far = sphere.clone();
        far.vertices[3] = [0, 1, 2].map(|k| 2.0 * targets[3][k] - sphere.vertices[3][k]);
        assert!(!near.covers(&far, &far.vertices));
        let mut flipped = sphere.clone();
        flipped.triangles.swap(0, 1);
        assert!(!near.covers(&flipped, &flipped.vertices));
    }

    #[test]
    fn near_pairs_keep_touching_and_flat_boxes() {
        // Flat triangles (boxes of zero thickness): coplanar overlaps without a common
        // vertex, a fan folded in its plane, and a triangle whose box only touches
        // another's along a face.
        let vertices = vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.5, 0.5, 0.0],
            [3.0, 0.5, 0.0],
            [0.5, 3.0, 0.0],
            [1.0, 1.0, 0.0],
            // Standing on the first triangle's plane from above, through its interior.
            [0.2, 0.2, 0.0],
            [0.3, 0.2, 1.0],
            [0.2, 0.3, 1.0],
            // Touching it at a point from below: boxes meeting only at z = 0.
            [0.4, 0.1, 0.0],
            [0.6, 0.1, -1.0],
            [0.4, 0.3, -1.0],
        ];
        let triangles = vec![[0, 1, 2], [3, 4, 5], [0, 1, 6], [7, 8, 9], [10, 11, 12]];
        let n = triangles.len();
        let mesh = TissueMesh {
            vertices,
            triangles,
            triangle_cells: vec![[2, 1]; n],
            exterior: 1,
        };
        let near = NearPairs::covering(&mesh, &mesh.vertices).unwrap();
        let all = crossing_triangle_pairs(&mesh);
        assert!(all.contains(&[0, 1]) && all.contains(&[0, 2]), "{all:?}");
        let boxes = triangle_boxes(&mesh);
        let every: Vec<u32> = (0..n as u32).collect();
        assert_eq!(near.crossings_involving(&mesh, &boxes, &every), all);
        for t in 0..n as u32 {
            let expected: Vec<[u32; 2]> = all.iter().copied().filter(|p| p.contains(&t)).collect();
            assert_eq!(near.crossings_involving(&mesh, &boxes, &[t]), expected);
        }
    }
}
