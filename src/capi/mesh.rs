//! `dracostem_mesh`: a triangle mesh of cell walls (from the pipeline or from caller
//! arrays), its borrowed array views, derived topology counts, user per-cell values and
//! file output.

use super::ffi::{self, CallResult, Failure, HandleType};
use super::options::dracostem_options;
use super::status::dracostem_status;
use crate::io::{self, Format, WriteOptions};
use crate::mesh::{CellProperties, TissueMesh, Topology, invariants};
use std::ffi::c_char;
use std::path::Path;
use std::sync::OnceLock;

/// A non-manifold triangle mesh of cell walls. For triangle t with cells [a, b], the
/// right-hand normal of its vertices points out of cell a into b; a is a cell, b a cell
/// or the exterior label. Created by `dracostem_mesh_from_arrays` (or
/// `dracostem_tissue_mesh`), freed by `dracostem_mesh_free`.
pub struct dracostem_mesh {
    _private: [u8; 0],
}

/// The value behind a `dracostem_mesh` handle.
pub(crate) struct MeshValue {
    /// The mesh arrays.
    pub mesh: TissueMesh,
    /// Derived topology, computed on first use and dropped when the mesh changes.
    topology: OnceLock<Topology>,
    /// User per-cell values written with the mesh.
    pub properties: CellProperties,
}

impl MeshValue {
    /// Wraps `mesh`.
    pub fn new(mesh: TissueMesh) -> Self {
        MeshValue {
            mesh,
            topology: OnceLock::new(),
            properties: CellProperties::new(),
        }
    }

    /// The derived topology (computed once).
    pub fn topology(&self) -> &Topology {
        self.topology.get_or_init(|| self.mesh.topology())
    }
}

impl HandleType for dracostem_mesh {
    type Inner = MeshValue;
    const TAG: u64 = 0x4452_4143_4d53_4831; // "DRACMSH1"
    const NAME: &'static str = "dracostem_mesh";
}

/// Mesh file formats for `dracostem_mesh_write`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dracostem_mesh_format {
    /// Chosen from the path's extension (.ply, .vtu, .msh, .obj).
    FromExtension = 0,
    /// PLY in the cell-complex convention, binary little-endian.
    Ply = 1,
    /// VTK XML unstructured grid.
    Vtu = 2,
    /// Gmsh MSH 4.1 (ASCII), physical groups per wall and junction line.
    Msh = 3,
    /// Wavefront OBJ, one group per cell.
    Obj = 4,
    /// PLY as ASCII.
    PlyAscii = 5,
}

/// Counts of a mesh and of its derived topology, filled by `dracostem_mesh_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct dracostem_mesh_summary {
    /// Number of vertices.
    pub vertex_count: u64,
    /// Number of triangles.
    pub triangle_count: u64,
    /// Number of cells (labels other than the exterior).
    pub cell_count: u64,
    /// The exterior label.
    pub exterior: u32,
    /// Padding, always 0.
    pub reserved: u32,
    /// Number of distinct edges.
    pub edge_count: u64,
    /// Number of walls (cell-cell and cell-exterior label pairs).
    pub wall_count: u64,
    /// Number of junction edges (3 or more labels around).
    pub junction_edge_count: u64,
    /// Number of junction lines (chains of junction edges with one label set).
    pub junction_line_count: u64,
    /// Number of corners (vertex, label 4-tuple).
    pub corner_count: u64,
}

fn summary(value: &MeshValue) -> dracostem_mesh_summary {
    let topo = value.topology();
    dracostem_mesh_summary {
        vertex_count: value.mesh.vertices.len() as u64,
        triangle_count: value.mesh.triangles.len() as u64,
        cell_count: topo.cell_labels.len() as u64,
        exterior: value.mesh.exterior,
        reserved: 0,
        edge_count: topo.edges.len() as u64,
        wall_count: topo.walls.len() as u64,
        junction_edge_count: topo.junction_edges.len() as u64,
        junction_line_count: topo.junction_lines().len() as u64,
        corner_count: topo.corners().len() as u64,
    }
}

/// Wraps a finished mesh into a new handle.
pub(crate) fn mesh_handle(mesh: TissueMesh) -> *mut dracostem_mesh {
    ffi::new_handle::<dracostem_mesh>(MeshValue::new(mesh))
}

fn checked_len(count: usize, per_item: usize, what: &str) -> CallResult<usize> {
    count.checked_mul(per_item).ok_or_else(|| {
        Failure::new(
            dracostem_status::TooLarge,
            format!("{what}: {count} items overflow"),
        )
    })
}

fn arrays_to_mesh(
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_cells: *const u32,
    triangle_count: usize,
    exterior: u32,
) -> CallResult<TissueMesh> {
    let xyz = ffi::c_slice(
        vertices,
        checked_len(vertex_count, 3, "vertices")?,
        "vertices",
    )?;
    let tris = ffi::c_slice(
        triangles,
        checked_len(triangle_count, 3, "triangles")?,
        "triangles",
    )?;
    let cells = ffi::c_slice(
        triangle_cells,
        checked_len(triangle_count, 2, "triangle_cells")?,
        "triangle_cells",
    )?;
    let vertices: Vec<[f64; 3]> = xyz.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let triangles: Vec<[u32; 3]> = tris.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    let cells: Vec<[u32; 2]> = cells.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    Ok(TissueMesh::from_arrays(
        vertices, triangles, cells, exterior,
    )?)
}

/// Creates a mesh from caller arrays (copied): `vertices` holds 3·vertex_count doubles
/// (x, y, z in µm), `triangles` 3·triangle_count vertex indices and `triangle_cells`
/// 2·triangle_count labels (the cells on either side; `exterior` stands for the outside).
/// Sizes, index ranges, repeated vertices, non-finite coordinates and equal labels on
/// both sides are checked (`DRACOSTEM_STATUS_INVALID_ARGUMENT`); orientation is not (see
/// `dracostem_mesh_orient` and `dracostem_mesh_check`). `options` may be NULL; it receives
/// the error message. `*out` is written only on success.
///
/// # Safety
/// The arrays must hold the stated numbers of elements; `out` must be writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_from_arrays(
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_cells: *const u32,
    triangle_count: usize,
    exterior: u32,
    options: *const dracostem_options,
    out: *mut *mut dracostem_mesh,
) -> dracostem_status {
    ffi::call("dracostem_mesh_from_arrays", |sinks| {
        sinks.optional(ffi::optional_handle(options, "options")?);
        let out = ffi::Out::new(out, "out")?;
        let mesh = arrays_to_mesh(
            vertices,
            vertex_count,
            triangles,
            triangle_cells,
            triangle_count,
            exterior,
        )?;
        out.write(mesh_handle(mesh));
        Ok(())
    })
}

/// Fills `*info` with the counts of the mesh and of its topology (edges, walls, junction
/// edges and lines, corners).
///
/// # Safety
/// `mesh` must be a live mesh handle; `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_info(
    mesh: *const dracostem_mesh,
    info: *mut dracostem_mesh_summary,
) -> dracostem_status {
    ffi::call("dracostem_mesh_info", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let out = ffi::Out::new(info, "info")?;
        out.write(summary(value));
        Ok(())
    })
}

/// Borrowed view of the vertex positions: `*xyz` receives 3·`*count` doubles (x, y, z of
/// each vertex, µm). Valid until the mesh is modified (`dracostem_mesh_orient`) or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `xyz` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_vertices(
    mesh: *const dracostem_mesh,
    xyz: *mut *const f64,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_vertices", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let vertices = &value.mesh.vertices;
        ffi::view(vertices.as_flattened(), vertices.len(), xyz, count)
    })
}

/// Borrowed view of the triangles: `*ijk` receives 3·`*count` vertex indices. Valid until
/// the mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `ijk` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_triangles(
    mesh: *const dracostem_mesh,
    ijk: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_triangles", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let triangles = &value.mesh.triangles;
        ffi::view(triangles.as_flattened(), triangles.len(), ijk, count)
    })
}

/// Borrowed view of the two cells of each triangle: `*pairs` receives 2·`*count` labels
/// [a, b] (normal from a into b; b may be the exterior label). Valid until the mesh is
/// modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `pairs` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_triangle_cells(
    mesh: *const dracostem_mesh,
    pairs: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_triangle_cells", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let pairs_of = &value.mesh.triangle_cells;
        ffi::view(pairs_of.as_flattened(), pairs_of.len(), pairs, count)
    })
}

/// Borrowed view of the cell labels of the mesh (exterior excluded), ascending. Valid
/// until the mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `labels` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_cell_labels(
    mesh: *const dracostem_mesh,
    labels: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_cell_labels", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let cell_labels = &value.topology().cell_labels;
        ffi::view(cell_labels, cell_labels.len(), labels, count)
    })
}

/// Borrowed view of the triangles (indices, ascending) bounding cell `label`. A label that
/// is not a cell of the mesh gives `DRACOSTEM_STATUS_INVALID_ARGUMENT`. Valid until the
/// mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `triangles` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_cell_triangles(
    mesh: *const dracostem_mesh,
    label: u32,
    triangles: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_cell_triangles", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let topo = value.topology();
        let index = topo
            .cell_index(label)
            .ok_or_else(|| Failure::invalid(format!("label {label} is not a cell of the mesh")))?;
        let row = topo.cell_triangles.row(index);
        ffi::view(row, row.len(), triangles, count)
    })
}

/// Re-orients the triangles so that they follow the orientation convention (each cell a
/// closed outward surface). Invalidates the borrowed views of the mesh.
///
/// # Safety
/// `mesh` must be a live mesh handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_orient(mesh: *mut dracostem_mesh) -> dracostem_status {
    ffi::call("dracostem_mesh_orient", |sinks| {
        let value = sinks.subject_mut(ffi::handle_mut(mesh, "mesh")?);
        let mut oriented = value.mesh.clone();
        oriented.orient_cells()?;
        value.mesh = oriented;
        value.topology = OnceLock::new();
        Ok(())
    })
}

/// Checks every mesh invariant (closed, oriented and outward cells, no degenerate or
/// duplicate triangle...); the first violation gives `DRACOSTEM_STATUS_ALGORITHM` with a
/// message naming the triangle, vertex, cell or edge at fault.
///
/// # Safety
/// `mesh` must be a live mesh handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_check(mesh: *const dracostem_mesh) -> dracostem_status {
    ffi::call("dracostem_mesh_check", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        Ok(invariants::check(&value.mesh)?)
    })
}

/// Attaches (or extends) the user per-cell values called `name` (ASCII letter or '_',
/// then letters, digits, '_'): `values[i]` for cell `labels[i]`, `count` of them. They are
/// written by the formats that carry cell data (PLY, VTU); cells without a value get NaN.
///
/// # Safety
/// `mesh` must be a live mesh handle; `name` a NUL-terminated string; `labels` and
/// `values` hold `count` elements each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_set_cell_values(
    mesh: *mut dracostem_mesh,
    name: *const c_char,
    labels: *const u32,
    values: *const f64,
    count: usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_set_cell_values", |sinks| {
        let value = sinks.subject_mut(ffi::handle_mut(mesh, "mesh")?);
        let name = ffi::c_str(name, "name")?;
        let labels = ffi::c_slice(labels, count, "labels")?;
        let values = ffi::c_slice(values, count, "values")?;
        let mut properties = value.properties.clone();
        properties.set_all(name, labels.iter().copied().zip(values.iter().copied()))?;
        value.properties = properties;
        Ok(())
    })
}

fn format_of(code: u32, path: &Path) -> CallResult<(Format, bool)> {
    Ok(match code {
        0 => (Format::from_path(path)?, false),
        1 => (Format::Ply, false),
        2 => (Format::Vtu, false),
        3 => (Format::Msh, false),
        4 => (Format::Obj, false),
        5 => (Format::Ply, true),
        _ => {
            return Err(Failure::invalid(format!(
                "mesh format {code} is not a dracostem_mesh_format value"
            )));
        }
    })
}

/// Writes the mesh (and its user cell values) to `path` in `format`, a
/// `dracostem_mesh_format` value (0: from the extension). On failure no partial file is
/// left behind.
///
/// # Safety
/// `mesh` must be a live mesh handle; `path` a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_write(
    mesh: *const dracostem_mesh,
    path: *const c_char,
    format: u32,
) -> dracostem_status {
    ffi::call("dracostem_mesh_write", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let path = Path::new(ffi::c_str(path, "path")?);
        let (format, ascii) = format_of(format, path)?;
        let options = WriteOptions {
            cell_properties: Some(&value.properties),
            ascii,
        };
        Ok(io::write_with(&value.mesh, path, format, &options)?)
    })
}

/// Frees a mesh. NULL is a no-op; a freed or foreign pointer gives
/// `DRACOSTEM_STATUS_INVALID_HANDLE`.
///
/// # Safety
/// `mesh` must be NULL or a pointer obtained from dracostem.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_free(mesh: *mut dracostem_mesh) -> dracostem_status {
    ffi::free_handle(mesh)
}

/// The message of the last failed call on `mesh` ("" if none); owned by the handle,
/// valid until the next failing call on it or until it is freed. Never NULL.
///
/// # Safety
/// `mesh` may be anything; only live handles are dereferenced.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_last_error(mesh: *const dracostem_mesh) -> *const c_char {
    ffi::last_error(mesh)
}
