//! The embedding guard of STEM: applies a batch of proposed vertex positions and shortens
//! or undoes the moves that would make two triangles intersect (exact test of
//! `mesh::intersections`). A batch moving much of the mesh lists its near pairs once
//! (`mesh::intersections::NearPairs`: the pairs of triangles whose boxes over the old and
//! the proposed positions overlap), so that every round tests the near pairs of the
//! triangles it moved, and only those whose current boxes overlap.
//!
//! Pairs that already intersect before the batch ("tolerated", e.g. crossings the DRACO
//! mesh came with) do not block a move, but a pair that stops intersecting leaves the
//! tolerated set for good, so the count of intersecting pairs never grows and reaches 0
//! once the tolerated pairs are resolved.
//!
//! A move may not flatten a triangle either: a triangle whose shape ratio
//! 2·area / (longest edge)² (√3/2 when equilateral, 0 when degenerate) falls below
//! [`SHAPE_FLOOR`] and below its ratio before the batch counts like a new intersection.
//!
//! Rounds: every vertex of a newly intersecting pair (or flattened triangle) that moved
//! goes back halfway towards its old position, and all the way after [`HALVINGS`] rounds;
//! only the triangles around the vertices moved back are checked again. It ends because
//! each round moves at least one vertex back, and the old positions are free of new
//! intersections.

use crate::geometry::vec::{Vec3, add, cross, dot, norm, scale, sub};
use crate::mesh::TissueMesh;
use crate::mesh::intersections::{NearPairs, crossings_involving, triangle_boxes, update_boxes};
use crate::mesh::topology::Csr;

/// Rounds a vertex is moved back halfway before it is put back where it was.
pub const HALVINGS: u8 = 2;

/// The shape ratio under which a move may not push a triangle (about a 6° smallest
/// angle); triangles already flatter may not get flatter.
pub const SHAPE_FLOOR: f64 = 0.1;

/// Shape ratio of a triangle: 2·area / (longest edge)², √3/2 for an equilateral one.
pub fn shape_ratio(p: [Vec3; 3]) -> f64 {
    let longest = [sub(p[1], p[0]), sub(p[2], p[1]), sub(p[0], p[2])]
        .iter()
        .map(|e| dot(*e, *e))
        .fold(0.0, f64::max);
    if longest == 0.0 {
        return 0.0;
    }
    norm(cross(sub(p[1], p[0]), sub(p[2], p[0]))) / longest
}

/// What one guarded batch did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GuardStats {
    /// Vertices whose proposed position differed from the current one.
    pub proposed: usize,
    /// Moves shortened (at least once) to avoid an intersection.
    pub shortened: usize,
    /// Moves undone entirely.
    pub rejected: usize,
    /// Check rounds run.
    pub rounds: usize,
}

impl GuardStats {
    /// Adds the counts of `other`.
    pub fn add(&mut self, other: GuardStats) {
        self.proposed += other.proposed;
        self.shortened += other.shortened;
        self.rejected += other.rejected;
        self.rounds += other.rounds;
    }
}

/// Moves the vertices of `mesh` to `proposed` (one position per vertex), except where that
/// would make triangles intersect that are not in `tolerated` (sorted pairs); updates
/// `tolerated` to the tolerated pairs that still intersect. `vertex_triangles` row `v`
/// lists the triangles of vertex `v`.
pub fn apply_moves(
    mesh: &mut TissueMesh,
    vertex_triangles: &Csr,
    proposed: &[Vec3],
    tolerated: &mut Vec<[u32; 2]>,
) -> GuardStats {
    apply_moves_within(mesh, vertex_triangles, proposed, tolerated, &[])
}

/// [`apply_moves`], except that new intersections between two triangles flagged in `free`
/// (one flag per triangle; empty: none) are accepted and join `tolerated`: the untangling
/// of a tangled region rearranges that region freely while nothing outside it may come to
/// cross it.
pub fn apply_moves_within(
    mesh: &mut TissueMesh,
    vertex_triangles: &Csr,
    proposed: &[Vec3],
    tolerated: &mut Vec<[u32; 2]>,
    free: &[bool],
) -> GuardStats {
    let is_free = |p: &[u32; 2]| !free.is_empty() && free[p[0] as usize] && free[p[1] as usize];
    let old = mesh.vertices.clone();
    let moved: Vec<u32> = (0..old.len() as u32)
        .filter(|&v| proposed[v as usize] != old[v as usize])
        .collect();
    let mut stats = GuardStats {
        proposed: moved.len(),
        ..GuardStats::default()
    };
    if moved.is_empty() {
        return stats;
    }
    let mut check = triangles_of(vertex_triangles, &moved);
    let Some(mut finder) = Finder::new(mesh, proposed, check.len()) else {
        return stats;
    };
    let floors = Floors::new(mesh, &check);
    mesh.vertices.copy_from_slice(proposed);
    let mut halvings = vec![0u8; old.len()];
    loop {
        let found = finder.find(mesh, &check);
        let (inside, new): (Vec<[u32; 2]>, Vec<[u32; 2]>) = found
            .into_iter()
            .filter(|p| tolerated.binary_search(p).is_err())
            .partition(is_free);
        if !inside.is_empty() {
            tolerated.extend(inside);
            tolerated.sort_unstable();
            tolerated.dedup();
        }
        let flattened: Vec<u32> = check
            .iter()
            .copied()
            .filter(|&t| shape_ratio(mesh.triangle_points(t as usize)) < floors.get(t))
            .collect();
        if new.is_empty() && flattened.is_empty() {
            break;
        }
        stats.rounds += 1;
        let mut back: Vec<u32> = new
            .iter()
            .flatten()
            .copied()
            .chain(flattened)
            .flat_map(|t| mesh.triangles[t as usize])
            .filter(|&v| mesh.vertices[v as usize] != old[v as usize])
            .collect();
        back.sort_unstable();
        back.dedup();
        if back.is_empty() {
            // Only unmoved triangles: the pair intersected before the batch but was not
            // listed as tolerated. Tolerate it rather than loop.
            tolerated.extend(new);
            tolerated.sort_unstable();
            tolerated.dedup();
            break;
        }
        for &v in &back {
            let v = v as usize;
            if halvings[v] == 0 {
                stats.shortened += 1;
            }
            halvings[v] += 1;
            mesh.vertices[v] = if halvings[v] > HALVINGS {
                stats.rejected += 1;
                old[v]
            } else {
                scale(add(mesh.vertices[v], old[v]), 0.5)
            };
        }
        check = triangles_of(vertex_triangles, &back);
    }
    stats.shortened -= stats.rejected.min(stats.shortened);
    if !tolerated.is_empty() {
        let still = finder.find(mesh, &tolerated_triangles(tolerated));
        tolerated.retain(|p| still.binary_search(p).is_ok());
    }
    stats
}

/// How a batch finds the intersecting pairs involving the triangles it changed.
enum Finder {
    /// [`crossings_involving`], for a few triangles.
    Local,
    /// The near pairs of the whole batch, with the current box of every triangle
    /// (computed at the first search).
    Near(NearPairs, Vec<[Vec3; 2]>),
}

impl Finder {
    /// The finder of a batch moving `mesh` to `proposed` and changing `changed` triangles
    /// (None: nothing to index).
    fn new(mesh: &TissueMesh, proposed: &[Vec3], changed: usize) -> Option<Finder> {
        // A batch moving much of the mesh: its near pairs, over the old and the proposed
        // positions; a small batch: the local check, which indexes only the checked
        // triangles (no index of the whole mesh to build and sort).
        if 4 * changed <= mesh.triangles.len() {
            return Some(Finder::Local);
        }
        NearPairs::covering(mesh, proposed).map(|near| Finder::Near(near, Vec::new()))
    }

    /// The intersecting pairs involving `triangles` (sorted, unique), which hold every
    /// triangle moved since the previous search.
    fn find(&mut self, mesh: &TissueMesh, triangles: &[u32]) -> Vec<[u32; 2]> {
        match self {
            Finder::Local => crossings_involving(mesh, triangles),
            Finder::Near(near, boxes) => {
                if boxes.is_empty() {
                    *boxes = triangle_boxes(mesh);
                } else {
                    update_boxes(mesh, boxes, triangles);
                }
                near.crossings_involving(mesh, boxes, triangles)
            }
        }
    }
}

/// The shape ratio each triangle of a batch may not go below: its ratio before the batch,
/// capped at [`SHAPE_FLOOR`].
struct Floors {
    triangles: Vec<u32>,
    floor: Vec<f64>,
}

impl Floors {
    /// The floors of `triangles` (sorted) at the current positions of `mesh`.
    fn new(mesh: &TissueMesh, triangles: &[u32]) -> Floors {
        let floor = triangles
            .iter()
            .map(|&t| shape_ratio(mesh.triangle_points(t as usize)).min(SHAPE_FLOOR))
            .collect();
        Floors {
            triangles: triangles.to_vec(),
            floor,
        }
    }

    /// The floor of triangle `t` (0 for a triangle not in the batch).
    fn get(&self, t: u32) -> f64 {
        self.triangles
            .binary_search(&t)
            .map_or(0.0, |i| self.floor[i])
    }
}

/// The triangles of `vertices` (sorted, unique).
fn triangles_of(vertex_triangles: &Csr, vertices: &[u32]) -> Vec<u32> {
    let mut t: Vec<u32> = vertices
        .iter()
        .flat_map(|&v| vertex_triangles.row(v as usize).iter().copied())
        .collect();
    t.sort_unstable();
    t.dedup();
    t
}

/// The triangles of the pairs (sorted, unique).
fn tolerated_triangles(pairs: &[[u32; 2]]) -> Vec<u32> {
    let mut t: Vec<u32> = pairs.iter().flatten().copied().collect();
    t.sort_unstable();
    t.dedup();
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::intersections::crossing_triangle_pairs;
    use crate::mesh::test_meshes::icosphere;

    #[test]
    fn a_move_through_the_sphere_is_undone_and_a_small_one_kept() {
        let mut sphere = icosphere(2.0, [0.0; 3], 2, 2);
        let topo = sphere.topology();
        let mut proposed = sphere.vertices.clone();
        // Vertex 0 through the far side; vertex 5 a little inward.
        proposed[0] = sphere.vertices[0].map(|x| -1.5 * x);
        proposed[5] = sphere.vertices[5].map(|x| 0.95 * x);
        let mut tolerated = Vec::new();
        let stats = apply_moves(
            &mut sphere,
            &topo.vertex_triangles,
            &proposed,
            &mut tolerated,
        );
        assert!(crossing_triangle_pairs(&sphere).is_empty());
        assert_eq!(stats.proposed, 2);
        assert!(stats.rounds >= 1);
        assert_eq!(sphere.vertices[5], proposed[5]);
        assert_ne!(sphere.vertices[0], proposed[0]);
    }

    #[test]
    fn a_move_that_flattens_a_triangle_is_shortened() {
        let mut sphere = icosphere(2.0, [0.0; 3], 2, 2);
        let topo = sphere.topology();
        let t = topo.vertex_triangles.row(0)[0] as usize;
        let tri = sphere.triangles[t];
        let others: Vec<u32> = tri.iter().copied().filter(|&v| v != 0).collect();
        let [a, b] = [others[0], others[1]].map(|v| sphere.vertices[v as usize]);
        // Vertex 0 to the middle of the opposite edge of one of its triangles: flat.
        let mut proposed = sphere.vertices.clone();
        proposed[0] = scale(add(a, b), 0.5);
        let mut tolerated = Vec::new();
        let stats = apply_moves(
            &mut sphere,
            &topo.vertex_triangles,
            &proposed,
            &mut tolerated,
        );
        assert!(stats.rounds >= 1);
        assert_ne!(sphere.vertices[0], proposed[0]);
        for &u in topo.vertex_triangles.row(0) {
            let r = shape_ratio(sphere.triangle_points(u as usize));
            assert!(r >= SHAPE_FLOOR, "triangle {u}: shape ratio {r}");
        }
    }

    #[test]
    fn tolerated_crossings_do_not_block_and_leave_the_set_once_resolved() {
        let mut sphere = icosphere(2.0, [0.0; 3], 2, 2);
        let good = sphere.vertices[0];
        sphere.vertices[0] = good.map(|x| -1.5 * x);
        let mut tolerated = crossing_triangle_pairs(&sphere);
        assert!(!tolerated.is_empty());
        let topo = sphere.topology();
        // Move an unrelated vertex: allowed, tolerated pairs stay.
        let mut proposed = sphere.vertices.clone();
        proposed[7] = proposed[7].map(|x| 0.97 * x);
        apply_moves(
            &mut sphere,
            &topo.vertex_triangles,
            &proposed,
            &mut tolerated,
        );
        assert_eq!(sphere.vertices[7], proposed[7]);
        assert!(!tolerated.is_empty());
        // Put vertex 0 back: the crossings are resolved and forgotten.
        let mut proposed = sphere.vertices.clone();
        proposed[0] = good;
        apply_moves(
            &mut sphere,
            &topo.vertex_triangles,
            &proposed,
            &mut tolerated,
        );
        assert!(tolerated.is_empty());
        assert!(crossing_triangle_pairs(&sphere).is_empty());
    }
}
