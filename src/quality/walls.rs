//! Wall recall: the share of the image's walls (6-adjacent label pairs, the background
//! included, of at least a given area) that the mesh has as walls. A DRACO mesh can miss
//! a wall when its two cells do not share an edge of the adjacency complex; an FEM user
//! then finds two cells that touch in the image but not in the mesh.

use crate::analysis::Wall;
use crate::mesh::TissueMesh;
use crate::mesh::topology::wall_key;

/// Figures of [`wall_recall`].
#[derive(Debug, Clone, PartialEq)]
pub struct WallRecall {
    /// Image walls of at least the minimal area (label pairs, background included).
    pub image_walls: usize,
    /// Those present in the mesh.
    pub found: usize,
    /// `found / image_walls` (1 when there is no image wall).
    pub recall: f64,
    /// The image walls missing from the mesh ([`wall_key`] form), with their areas (µm²),
    /// by label pair.
    pub missing: Vec<([u32; 2], f64)>,
}

/// The wall recall of `mesh` against the image `walls` (areas in µm²) whose area is at
/// least `min_area`; `background` is the image's background label (the mesh exterior).
pub fn wall_recall(
    mesh: &TissueMesh,
    walls: &[Wall],
    background: u32,
    min_area: f64,
) -> WallRecall {
    let mut meshed = mesh.topology().walls;
    for w in &mut meshed {
        if w[1] == mesh.exterior {
            w[1] = background;
        }
    }
    meshed.sort_unstable();
    let mut image_walls = 0;
    let mut missing = Vec::new();
    for w in walls {
        if w.labels[0] == w.labels[1] || w.area < min_area {
            continue;
        }
        image_walls += 1;
        let key = wall_key(w.labels, background);
        if meshed.binary_search(&key).is_err() {
            missing.push((key, w.area));
        }
    }
    let found = image_walls - missing.len();
    WallRecall {
        image_walls,
        found,
        recall: if image_walls == 0 {
            1.0
        } else {
            found as f64 / image_walls as f64
        },
        missing,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quality::blocks::{Blocks, block_mesh};

    #[test]
    fn block_mesh_recalls_its_walls_and_misses_a_removed_one() {
        let b = Blocks::grid([2, 1, 1], 0.0, 2.0);
        let mesh = block_mesh(&b);
        let wall = |a: u32, c: u32, area: f64| Wall {
            labels: [a.min(c), a.max(c)],
            face_counts: [0; 3],
            area,
        };
        let walls = vec![
            wall(1, 2, 20.0),
            wall(1, 3, 20.0),
            wall(2, 3, 4.0),
            wall(2, 4, 0.5),
        ];
        let r = wall_recall(&mesh, &walls, 1, 1.0);
        assert_eq!((r.image_walls, r.found), (3, 3));
        assert_eq!(r.recall, 1.0);
        let r = wall_recall(&mesh, &walls, 1, 0.1);
        assert_eq!((r.image_walls, r.found), (4, 3));
        assert_eq!(r.missing, vec![([2, 4], 0.5)]);
    }
}
