//! Mesh files: PLY (cell complex) writer and reader, VTU, Gmsh MSH 4.1 and OBJ writers.
//!
//! [`write`] / [`write_with`] pick the writer from a [`Format`] (see [`Format::from_path`]),
//! write to the file through a buffer and remove the file again when writing fails, so that
//! a partial file is never left behind as if it were a result.

pub mod msh;
pub mod obj;
pub mod ply;
pub mod vtu;

use crate::mesh::{CellProperties, TissueMesh};
use crate::{Error, ErrorKind, Result};
use std::io::Write;
use std::path::Path;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// PLY in the cell-complex convention (vertex, face, edge, volume elements).
    Ply,
    /// VTK XML unstructured grid of the triangles.
    Vtu,
    /// Gmsh MSH 4.1 ASCII with physical groups per wall and junction line.
    Msh,
    /// Wavefront OBJ, one group per cell.
    Obj,
}

impl Format {
    /// The format named by the extension of `path` (`.ply`, `.vtu`, `.msh`, `.obj`, any
    /// case); [`ErrorKind::InvalidArgument`] for anything else.
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or_default();
        Format::from_name(ext).map_err(|_| {
            Error::invalid(format!(
                "{}: unknown mesh file extension (expected .ply, .vtu, .msh or .obj)",
                path.display()
            ))
        })
    }

    /// The format called `name` (`"ply"`, `"vtu"`, `"msh"`, `"obj"`, any case).
    pub fn from_name(name: &str) -> Result<Format> {
        match name.to_ascii_lowercase().as_str() {
            "ply" => Ok(Format::Ply),
            "vtu" => Ok(Format::Vtu),
            "msh" => Ok(Format::Msh),
            "obj" => Ok(Format::Obj),
            _ => Err(Error::invalid(format!(
                "unknown mesh format {name:?} (expected ply, vtu, msh or obj)"
            ))),
        }
    }

    /// The usual file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Ply => "ply",
            Format::Vtu => "vtu",
            Format::Msh => "msh",
            Format::Obj => "obj",
        }
    }
}

/// Options of [`write_with`].
#[derive(Debug, Clone, Copy, Default)]
pub struct WriteOptions<'a> {
    /// User per-cell values to write with the mesh (PLY and VTU carry them; MSH and OBJ
    /// ignore them).
    pub cell_properties: Option<&'a CellProperties>,
    /// Write PLY as ASCII instead of binary little-endian (the other formats are ASCII).
    pub ascii: bool,
}

/// Writes `mesh` to `path` in `format` with the default options.
pub fn write(mesh: &TissueMesh, path: &Path, format: Format) -> Result<()> {
    write_with(mesh, path, format, &WriteOptions::default())
}

/// Writes `mesh` to `path` in `format`. The mesh arrays are validated first (sizes and
/// index ranges, [`ErrorKind::InvalidArgument`]); on any failure the file is removed.
pub fn write_with(
    mesh: &TissueMesh,
    path: &Path,
    format: Format,
    options: &WriteOptions,
) -> Result<()> {
    validate_for_writing(mesh)?;
    let file = std::fs::File::create(path).map_err(|e| io_error(path, &e))?;
    let mut out = std::io::BufWriter::new(file);
    let result = write_to(mesh, &mut out, format, options)
        .and_then(|()| out.flush().map_err(|e| io_error(path, &e)));
    if result.is_err() {
        drop(out);
        let _ = std::fs::remove_file(path);
    }
    result
}

/// Writes `mesh` in `format` to any writer (no validation).
pub fn write_to(
    mesh: &TissueMesh,
    out: &mut dyn Write,
    format: Format,
    options: &WriteOptions,
) -> Result<()> {
    let props = options.cell_properties;
    match format {
        Format::Ply => {
            let encoding = if options.ascii {
                ply::Encoding::Ascii
            } else {
                ply::Encoding::BinaryLittleEndian
            };
            ply::write_ply(mesh, props, encoding, out)
        }
        Format::Vtu => vtu::write_vtu(mesh, props, out),
        Format::Msh => msh::write_msh(mesh, out),
        Format::Obj => obj::write_obj(mesh, out),
    }
}

/// Reads a mesh file. Only PLY can be read ([`ply::read_ply`]); the other formats give
/// [`ErrorKind::InvalidArgument`].
pub fn read(path: &Path) -> Result<TissueMesh> {
    match Format::from_path(path)? {
        Format::Ply => ply::read_ply(path),
        other => Err(Error::invalid(format!(
            "{}: reading .{} files is not supported (only .ply)",
            path.display(),
            other.extension()
        ))),
    }
}

/// Sizes and index ranges: what the writers rely on to not panic.
fn validate_for_writing(mesh: &TissueMesh) -> Result<()> {
    if mesh.triangles.len() != mesh.triangle_cells.len() {
        return Err(Error::invalid(format!(
            "mesh: {} triangles but {} cell pairs",
            mesh.triangles.len(),
            mesh.triangle_cells.len()
        )));
    }
    let n = mesh.vertices.len() as u64;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| u64::from(v) >= n) {
            return Err(Error::invalid(format!(
                "mesh: triangle {t} uses vertex {v} but there are {n} vertices"
            )));
        }
    }
    Ok(())
}

/// An [`ErrorKind::Io`] (or [`ErrorKind::FileNotFound`]) error naming `path`.
pub(crate) fn io_error(path: &Path, e: &std::io::Error) -> Error {
    let kind = if e.kind() == std::io::ErrorKind::NotFound {
        ErrorKind::FileNotFound
    } else {
        ErrorKind::Io
    };
    Error::new(kind, format!("{}: {e}", path.display()))
}

/// An [`ErrorKind::Io`] error for a failed write to a stream.
pub(crate) fn write_error(e: std::io::Error) -> Error {
    Error::new(ErrorKind::Io, format!("writing mesh: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_meshes::two_cubes;

    #[test]
    fn formats_from_extensions() {
        for (name, f) in [
            ("a.ply", Format::Ply),
            ("b/c.VTU", Format::Vtu),
            ("x.msh", Format::Msh),
            ("y.Obj", Format::Obj),
        ] {
            assert_eq!(Format::from_path(Path::new(name)).unwrap(), f);
            assert_eq!(Format::from_name(f.extension()).unwrap(), f);
        }
        for bad in ["a.stl", "noext", "a.ply.gz"] {
            let e = Format::from_path(Path::new(bad)).unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidArgument);
        }
    }

    #[test]
    fn empty_mesh_writes_in_every_format() {
        for format in [Format::Ply, Format::Vtu, Format::Msh, Format::Obj] {
            let mut out = Vec::new();
            write_to(
                &TissueMesh::default(),
                &mut out,
                format,
                &WriteOptions::default(),
            )
            .unwrap();
            assert!(!out.is_empty());
        }
        let mut out = Vec::new();
        write_to(
            &TissueMesh::default(),
            &mut out,
            Format::Ply,
            &WriteOptions::default(),
        )
        .unwrap();
        let (mesh, _) = ply::parse_ply(&out).unwrap();
        assert_eq!(
            mesh,
            TissueMesh {
                exterior: 0,
                ..TissueMesh::default()
            }
        );
    }

    #[test]
    fn read_dispatches_on_the_extension() {
        let dir = std::env::temp_dir().join(format!("dracostem_io_read_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.ply");
        write(&two_cubes(), &path, Format::Ply).unwrap();
        assert_eq!(read(&path).unwrap(), two_cubes());
        let e = read(&dir.join("m.vtu")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        let e = read(&dir.join("missing.ply")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::FileNotFound);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn invalid_mesh_is_refused_and_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("dracostem_io_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.obj");
        let mut mesh = two_cubes();
        mesh.triangles[3][1] = 99;
        let e = write(&mesh, &path, Format::Obj).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(!path.exists());
        let e = write(&two_cubes(), &dir.join("no/such/dir.obj"), Format::Obj).unwrap_err();
        assert_eq!(e.kind, ErrorKind::FileNotFound);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
