//! Orientation repair for external meshes ([`orient_cells`]): per cell, a consistent
//! orientation is propagated over each connected closed surface (across edges shared by
//! exactly two of the cell's triangles), made outward by its signed volume, and the
//! triangles are then flipped so that the convention of [`TissueMesh`] holds.

use crate::geometry::vec::{cross, dot, sub};
use crate::mesh::TissueMesh;
use crate::mesh::invariants::bounding_box_centre;
use crate::mesh::topology::{EXTERIOR_INDEX, Topology};
use crate::{Error, ErrorKind, Result};

/// Union-find over a cell's triangles, with the parity of each triangle's orientation
/// relative to its root (1 = opposite).
struct ParityForest {
    parent: Vec<u32>,
    parity: Vec<u8>,
}

impl ParityForest {
    fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.parity.clear();
        self.parity.resize(n, 0);
    }

    /// Root of `x` and the parity of `x` relative to it (with path compression).
    fn find(&mut self, x: u32) -> (u32, u8) {
        let p = self.parent[x as usize];
        if p == x {
            return (x, 0);
        }
        let (root, parent_parity) = self.find(p);
        self.parent[x as usize] = root;
        self.parity[x as usize] ^= parent_parity;
        (root, self.parity[x as usize])
    }

    /// Records that `x` and `y` have relative parity `rel`; false on a contradiction.
    fn union(&mut self, x: u32, y: u32, rel: u8) -> bool {
        let (rx, px) = self.find(x);
        let (ry, py) = self.find(y);
        if rx == ry {
            return px ^ py == rel;
        }
        self.parent[ry as usize] = rx;
        self.parity[ry as usize] = px ^ py ^ rel;
        true
    }
}

/// Re-orients `mesh` so that every triangle's normal points from its first label into its
/// second and every cell is outward oriented (see [`TissueMesh`]); labels are kept, vertex
/// orders are reversed where needed.
///
/// Errors ([`ErrorKind::Algorithm`]): a cell surface that is not orientable, a connected
/// component enclosing no volume, or a triangle whose two cells require opposite
/// orientations (the mesh is not a valid cell complex).
pub fn orient_cells(mesh: &mut TissueMesh) -> Result<()> {
    let topo = Topology::new(mesh);
    let origin = bounding_box_centre(&mesh.vertices);
    let n = mesh.triangles.len();
    // outward[t][s]: whether the current vertex order of t points out of its side s.
    let mut outward = vec![[false; 2]; n];
    let mut forest = ParityForest {
        parent: Vec::new(),
        parity: Vec::new(),
    };
    let mut records: Vec<(u64, u32, bool)> = Vec::new();
    let mut volumes: Vec<f64> = Vec::new();
    for (cell, triangles) in topo.cell_triangles.rows().enumerate() {
        let label = topo.cell_labels[cell];
        records.clear();
        for (local, &t) in triangles.iter().enumerate() {
            let tri = mesh.triangles[t as usize];
            for k in 0..3 {
                let (u, v) = (tri[k], tri[(k + 1) % 3]);
                let key = (u64::from(u.min(v)) << 32) | u64::from(u.max(v));
                records.push((key, local as u32, u < v));
            }
        }
        records.sort_unstable();
        forest.reset(triangles.len());
        for group in records.chunk_by(|x, y| x.0 == y.0) {
            if let [(_, x, fx), (_, y, fy)] = group {
                // Same traversal direction: the two triangles have opposite orientations.
                if !forest.union(*x, *y, u8::from(fx == fy)) {
                    return Err(Error::new(
                        ErrorKind::Algorithm,
                        format!("orient: the surface of cell {label} is not orientable"),
                    ));
                }
            }
        }
        volumes.clear();
        volumes.resize(triangles.len(), 0.0);
        for (local, &t) in triangles.iter().enumerate() {
            let (root, parity) = forest.find(local as u32);
            let [p, q, r] = mesh.triangle_points(t as usize).map(|x| sub(x, origin));
            let v = dot(p, cross(q, r));
            volumes[root as usize] += if parity == 0 { v } else { -v };
        }
        for (local, &t) in triangles.iter().enumerate() {
            let (root, parity) = forest.find(local as u32);
            let volume = volumes[root as usize];
            if volume == 0.0 {
                return Err(Error::new(
                    ErrorKind::Algorithm,
                    format!("orient: a surface component of cell {label} encloses no volume"),
                ));
            }
            let out = (parity == 0) == (volume > 0.0);
            let side = usize::from(topo.triangle_cell_indices[t as usize][0] != cell as u32);
            outward[t as usize][side] = out;
        }
    }
    for (t, out) in outward.iter().enumerate() {
        let [a, b] = mesh.triangle_cells[t];
        if topo.triangle_cell_indices[t][1] != EXTERIOR_INDEX && out[0] == out[1] {
            return Err(Error::new(
                ErrorKind::Algorithm,
                format!("orient: triangle {t} gets the same orientation from cells {a} and {b}"),
            ));
        }
        if !out[0] {
            mesh.triangles[t].swap(1, 2);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::invariants::check;
    use crate::mesh::test_meshes::{icosphere, two_cubes};

    fn scramble(mesh: &mut TissueMesh, every: usize) {
        for (t, tri) in mesh.triangles.iter_mut().enumerate() {
            if t % every == 0 {
                tri.swap(0, 1);
            }
        }
    }

    #[test]
    fn restores_the_convention_on_scrambled_meshes() {
        for every in [1, 2, 3, 7] {
            let reference = two_cubes();
            let mut mesh = reference.clone();
            scramble(&mut mesh, every);
            assert!(check(&mesh).is_err());
            orient_cells(&mut mesh).unwrap();
            check(&mesh).unwrap();
            for (a, b) in mesh.triangles.iter().zip(&reference.triangles) {
                // Same triangle, same cyclic orientation.
                let rotations = [[a[0], a[1], a[2]], [a[1], a[2], a[0]], [a[2], a[0], a[1]]];
                assert!(rotations.contains(b), "{a:?} vs {b:?}");
            }
        }
        let mut sphere = icosphere(2.0, [5.0, 5.0, 5.0], 2, 4);
        scramble(&mut sphere, 1);
        orient_cells(&mut sphere).unwrap();
        check(&sphere).unwrap();
    }

    #[test]
    fn relabelled_wall_is_flipped() {
        // The shared wall listed as [3, 2]: orient must reverse its vertex order.
        let mut mesh = two_cubes();
        for pair in &mut mesh.triangle_cells {
            if *pair == [2, 3] {
                *pair = [3, 2];
            }
        }
        assert!(check(&mesh).is_err());
        orient_cells(&mut mesh).unwrap();
        check(&mesh).unwrap();
    }

    #[test]
    fn flat_cell_is_reported() {
        // A cell made of one triangle and its reverse: closed, but enclosing no volume.
        let mut mesh = TissueMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2], [0, 2, 1]],
            triangle_cells: vec![[5, 1]; 2],
            exterior: 1,
        };
        let err = orient_cells(&mut mesh).unwrap_err();
        assert_eq!(err.kind, ErrorKind::Algorithm);
        assert!(
            err.message.contains("cell 5 encloses no volume"),
            "{}",
            err.message
        );
    }
}
