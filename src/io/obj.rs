//! Wavefront OBJ for viewers: all vertices, then one group `g cell_<label>` per cell with
//! that cell's triangles oriented outward, so that an interior wall appears twice (once per
//! cell, with opposite orientations) and each group is a closed surface.

use crate::Result;
use crate::io::write_error;
use crate::mesh::{TissueMesh, Topology};
use std::io::Write;

/// Writes `mesh` as OBJ (1-based vertex indices).
pub fn write_obj(mesh: &TissueMesh, out: &mut dyn Write) -> Result<()> {
    let topo = Topology::new(mesh);
    let mut text = String::with_capacity(64 * (mesh.vertices.len() + 2 * mesh.triangles.len()));
    text.push_str("# dracostem tissue mesh: one group per cell, triangles oriented outward\n");
    text.push_str(&format!("# exterior label {}\n", mesh.exterior));
    for p in &mesh.vertices {
        text.push_str(&format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2]));
    }
    out.write_all(text.as_bytes()).map_err(write_error)?;
    for (i, triangles) in topo.cell_triangles.rows().enumerate() {
        let label = topo.cell_labels[i];
        text.clear();
        text.push_str(&format!("g cell_{label}\n"));
        for &t in triangles {
            let [a, b, c] = mesh.triangle_outward_from(t as usize, label);
            text.push_str(&format!("f {} {} {}\n", a + 1, b + 1, c + 1));
        }
        out.write_all(text.as_bytes()).map_err(write_error)?;
    }
    Ok(())
}
