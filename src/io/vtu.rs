//! VTK XML unstructured grid (`.vtu`, ASCII) of the wall triangles, readable by ParaView,
//! VTK, pyvista and meshio.
//!
//! - Points: the vertices (Float64); cells: the triangles (VTK type 5), vertex order as in
//!   the mesh (normal from the first label into the second).
//! - Cell data per triangle: `BoundaryLabels` (2 components: the two labels, pyvista's
//!   convention), `label` (its first label, the cell it belongs to), `wall` (wall index in
//!   the order of [`Topology::walls`]), `epidermis` (1 when it touches the exterior), and
//!   for each user cell property `<name>` a 2-component Float64 array with the values of
//!   its two sides (NaN for the exterior or a missing value).
//! - Field data: `CellLabels` (the cells, ascending), `ExteriorLabel`, and for each user
//!   property `cell_<name>` with one value per entry of `CellLabels`.
//!
//! Labels are written as Int32 when they all fit, Int64 otherwise. Every array is ASCII
//! except the user-property arrays, which are inline base64 `binary` (a UInt64 byte count
//! then the little-endian Float64 values, encoded together, uncompressed): VTK's ASCII
//! parser cannot read the NaN that stands for a missing value.

use crate::Result;
use crate::io::{ply::format_f64, write_error};
use crate::mesh::{CellProperties, TissueMesh, Topology};
use std::fmt::Write as _;
use std::io::Write;

/// Writes `mesh` (and the user per-cell `properties`) as an ASCII VTU file.
pub fn write_vtu(
    mesh: &TissueMesh,
    properties: Option<&CellProperties>,
    out: &mut dyn Write,
) -> Result<()> {
    let topo = Topology::new(mesh);
    let wide = mesh
        .triangle_cells
        .iter()
        .flatten()
        .chain([&mesh.exterior])
        .any(|&l| l > i32::MAX as u32);
    let int = if wide { "Int64" } else { "Int32" };
    let user: Vec<_> = properties.map(|p| p.iter().collect()).unwrap_or_default();
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n<UnstructuredGrid>\n<FieldData>\n",
    );
    let cells = topo.cell_labels.len();
    array_open(&mut s, int, "CellLabels", 1, Some(cells));
    join(&mut s, topo.cell_labels.iter().map(|l| l.to_string()));
    array_close(&mut s);
    array_open(&mut s, int, "ExteriorLabel", 1, Some(1));
    s.push_str(&mesh.exterior.to_string());
    array_close(&mut s);
    for p in &user {
        let values: Vec<f64> = topo
            .cell_labels
            .iter()
            .map(|&l| p.value_or_nan(l))
            .collect();
        binary_f64_array(&mut s, &format!("cell_{}", p.name), 1, Some(cells), &values);
    }
    s.push_str("</FieldData>\n");
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        mesh.vertices.len(),
        mesh.triangles.len()
    );
    s.push_str("<Points>\n");
    array_open(&mut s, "Float64", "Points", 3, None);
    join(
        &mut s,
        mesh.vertices.iter().flatten().map(|&c| format_f64(c)),
    );
    array_close(&mut s);
    s.push_str("</Points>\n<Cells>\n");
    array_open(&mut s, "Int64", "connectivity", 1, None);
    join(
        &mut s,
        mesh.triangles.iter().flatten().map(|v| v.to_string()),
    );
    array_close(&mut s);
    array_open(&mut s, "Int64", "offsets", 1, None);
    join(
        &mut s,
        (1..=mesh.triangles.len()).map(|t| (3 * t).to_string()),
    );
    array_close(&mut s);
    array_open(&mut s, "UInt8", "types", 1, None);
    join(&mut s, mesh.triangles.iter().map(|_| "5".to_string()));
    array_close(&mut s);
    s.push_str("</Cells>\n<CellData Scalars=\"label\">\n");
    array_open(&mut s, int, "BoundaryLabels", 2, None);
    join(
        &mut s,
        mesh.triangle_cells.iter().flatten().map(|l| l.to_string()),
    );
    array_close(&mut s);
    array_open(&mut s, int, "label", 1, None);
    join(&mut s, mesh.triangle_cells.iter().map(|p| p[0].to_string()));
    array_close(&mut s);
    array_open(&mut s, "Int32", "wall", 1, None);
    join(&mut s, topo.triangle_walls.iter().map(|w| w.to_string()));
    array_close(&mut s);
    array_open(&mut s, "UInt8", "epidermis", 1, None);
    join(
        &mut s,
        mesh.triangle_cells
            .iter()
            .map(|p| u8::from(p[1] == mesh.exterior).to_string()),
    );
    array_close(&mut s);
    for p in &user {
        let values: Vec<f64> = mesh
            .triangle_cells
            .iter()
            .flatten()
            .map(|&l| {
                if l == mesh.exterior {
                    f64::NAN
                } else {
                    p.value_or_nan(l)
                }
            })
            .collect();
        binary_f64_array(&mut s, &p.name, 2, None, &values);
    }
    s.push_str("</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    out.write_all(s.as_bytes()).map_err(write_error)
}

fn array_open(s: &mut String, ty: &str, name: &str, components: usize, tuples: Option<usize>) {
    let _ = write!(s, "<DataArray type=\"{ty}\" Name=\"{name}\"");
    if components > 1 {
        let _ = write!(s, " NumberOfComponents=\"{components}\"");
    }
    if let Some(n) = tuples {
        let _ = write!(s, " NumberOfTuples=\"{n}\"");
    }
    s.push_str(" format=\"ascii\">\n");
}

/// An inline base64 `binary` Float64 array (header UInt64 byte count, uncompressed).
fn binary_f64_array(
    s: &mut String,
    name: &str,
    components: usize,
    tuples: Option<usize>,
    values: &[f64],
) {
    let _ = write!(s, "<DataArray type=\"Float64\" Name=\"{name}\"");
    if components > 1 {
        let _ = write!(s, " NumberOfComponents=\"{components}\"");
    }
    if let Some(n) = tuples {
        let _ = write!(s, " NumberOfTuples=\"{n}\"");
    }
    s.push_str(" format=\"binary\">\n");
    let mut bytes = Vec::with_capacity(8 + 8 * values.len());
    bytes.extend_from_slice(&(8 * values.len() as u64).to_le_bytes());
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    base64_encode(&bytes, s);
    array_close(s);
}

/// Standard base64 (RFC 4648, with padding) of `bytes`, appended to `out`.
pub(crate) fn base64_encode(bytes: &[u8], out: &mut String) {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(char::from(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
}

fn array_close(s: &mut String) {
    s.push_str("\n</DataArray>\n");
}

/// Appends the items separated by spaces, 12 per line.
fn join(s: &mut String, items: impl Iterator<Item = String>) {
    for (i, item) in items.enumerate() {
        if i > 0 {
            s.push(if i % 12 == 0 { '\n' } else { ' ' });
        }
        s.push_str(&item);
    }
}

#[cfg(test)]
mod tests {
    use super::base64_encode;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (input, want) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut s = String::new();
            base64_encode(input.as_bytes(), &mut s);
            assert_eq!(s, want);
        }
    }
}
