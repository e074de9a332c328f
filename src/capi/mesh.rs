//! `dracostem_mesh`: a triangle mesh of cell walls (from the pipeline or from caller
//! arrays), its borrowed array views, derived topology counts, geometric properties (per
//! cell, per wall, outer-surface curvature per vertex), user per-cell values and file
//! output.

use super::ffi::{self, CallResult, Failure, HandleType};
use super::measures::MeasureCache;
use super::options::dracostem_options;
use super::status::dracostem_status;
use crate::draco::pipeline::{Reconstruction, UnmeshedCell};
use crate::io::{self, Format, WriteOptions};
use crate::mesh::curvature::outer_surface_curvature;
use crate::mesh::intersections::crossing_triangle_pairs;
use crate::mesh::properties::{cell_geometry, wall_geometry};
use crate::mesh::{CellProperties, TissueMesh, Topology, invariants};
use crate::stem::StemReport;
use std::ffi::{CString, c_char};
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
    /// Per-cell geometry arrays behind `dracostem_mesh_cell_geometry` (as `topology`).
    cells: OnceLock<CellArrays>,
    /// Per-wall geometry arrays behind `dracostem_mesh_wall_geometry` (as `topology`).
    walls: OnceLock<WallArrays>,
    /// Outer-surface curvature arrays behind `dracostem_mesh_surface_curvature`.
    curvature: OnceLock<CurvatureArrays>,
    /// Crossing triangle pairs behind `dracostem_mesh_crossing_pairs`.
    crossings: OnceLock<Vec<[u32; 2]>>,
    /// The measure arrays of `dracostem_mesh_*_measures` and friends (as `topology`).
    pub(crate) measures: MeasureCache,
    /// User per-cell values written with the mesh.
    pub properties: CellProperties,
    /// The report of the STEM run that made this mesh, if one did.
    pub stem_report: Option<StemReport>,
    /// What the pipeline reported (meshes from `dracostem_tissue_mesh` and
    /// `dracostem_complex_dualize`; `None` for caller arrays).
    report: Option<PipelineReport>,
}

/// What the pipeline said about a mesh it built: the reconstruction used and the image
/// cells it could not mesh, with the reasons.
pub(crate) struct PipelineReport {
    reconstruction: Reconstruction,
    image_cells: usize,
    unmeshed_labels: Vec<u32>,
    unmeshed_reasons: Vec<CString>,
    separate_cells: usize,
}

impl PipelineReport {
    /// The report of a mesh of a tissue of `image_cells` cells built by `reconstruction`,
    /// with `unmeshed` cells left out and `separate_cells` meshed apart.
    pub fn new(
        reconstruction: Reconstruction,
        image_cells: usize,
        unmeshed: &[UnmeshedCell],
        separate_cells: usize,
    ) -> Self {
        PipelineReport {
            reconstruction,
            image_cells,
            unmeshed_labels: unmeshed.iter().map(|u| u.label).collect(),
            unmeshed_reasons: unmeshed
                .iter()
                .map(|u| CString::new(u.reason.replace('\0', " ")).unwrap_or_default())
                .collect(),
            separate_cells,
        }
    }
}

impl MeshValue {
    /// Wraps `mesh`.
    pub fn new(mesh: TissueMesh) -> Self {
        MeshValue {
            mesh,
            topology: OnceLock::new(),
            cells: OnceLock::new(),
            walls: OnceLock::new(),
            curvature: OnceLock::new(),
            crossings: OnceLock::new(),
            measures: MeasureCache::default(),
            properties: CellProperties::new(),
            stem_report: None,
            report: None,
        }
    }

    /// Wraps a mesh made by STEM, with its report.
    pub fn enhanced(mesh: TissueMesh, report: StemReport) -> Self {
        MeshValue {
            stem_report: Some(report),
            ..MeshValue::new(mesh)
        }
    }

    /// Replaces the mesh by its STEM enhancement and keeps the report (user values stay).
    pub fn set_enhanced(&mut self, mesh: TissueMesh, report: StemReport) {
        self.replace_mesh(mesh);
        self.stem_report = Some(report);
    }

    /// The derived topology (computed once).
    pub fn topology(&self) -> &Topology {
        self.topology.get_or_init(|| self.mesh.topology())
    }

    /// Replaces the mesh arrays and drops every cached derived value (the user values stay).
    fn replace_mesh(&mut self, mesh: TissueMesh) {
        self.mesh = mesh;
        self.topology = OnceLock::new();
        self.cells = OnceLock::new();
        self.walls = OnceLock::new();
        self.curvature = OnceLock::new();
        self.crossings = OnceLock::new();
        self.measures = MeasureCache::default();
    }

    /// The per-cell geometry arrays (computed once).
    fn cell_arrays(&self) -> &CellArrays {
        self.cells
            .get_or_init(|| CellArrays::new(&self.mesh, self.topology()))
    }

    /// The per-wall geometry arrays (computed once).
    fn wall_arrays(&self) -> &WallArrays {
        self.walls
            .get_or_init(|| WallArrays::new(&self.mesh, self.topology()))
    }

    /// The outer-surface curvature arrays (computed once).
    fn curvature_arrays(&self) -> &CurvatureArrays {
        self.curvature
            .get_or_init(|| CurvatureArrays::new(&self.mesh, self.topology()))
    }
}

/// Per-cell geometry as flat arrays, in the order of the cell labels.
struct CellArrays {
    /// Enclosed volumes, µm³.
    volumes: Vec<f64>,
    /// Surface areas, µm².
    areas: Vec<f64>,
    /// Volume centroids, 3 per cell, µm.
    barycenters: Vec<f64>,
    /// Numbers of neighbouring cells (exterior excluded).
    neighbor_counts: Vec<u32>,
}

impl CellArrays {
    fn new(mesh: &TissueMesh, topo: &Topology) -> Self {
        let cells = cell_geometry(mesh, topo);
        CellArrays {
            volumes: cells.iter().map(|c| c.volume).collect(),
            areas: cells.iter().map(|c| c.area).collect(),
            barycenters: cells.iter().flat_map(|c| c.barycenter).collect(),
            neighbor_counts: cells
                .iter()
                .map(|c| u32::try_from(c.neighbors).unwrap_or(u32::MAX))
                .collect(),
        }
    }
}

/// Per-wall geometry as flat arrays, in the order of the topology's walls.
struct WallArrays {
    /// Label pairs, 2 per wall.
    labels: Vec<u32>,
    /// Areas, µm².
    areas: Vec<f64>,
    /// Unit normals, 3 per wall, from the first label into the second.
    normals: Vec<f64>,
    /// Area-weighted centres, 3 per wall, µm.
    centres: Vec<f64>,
}

impl WallArrays {
    fn new(mesh: &TissueMesh, topo: &Topology) -> Self {
        let walls = wall_geometry(mesh, topo);
        WallArrays {
            labels: walls.iter().flat_map(|w| w.labels).collect(),
            areas: walls.iter().map(|w| w.area).collect(),
            normals: walls.iter().flat_map(|w| w.normal).collect(),
            centres: walls.iter().flat_map(|w| w.centre).collect(),
        }
    }
}

/// Outer-surface curvature as flat arrays, one entry per surface vertex.
struct CurvatureArrays {
    /// Mesh vertex indices, ascending.
    vertices: Vec<u32>,
    /// Unit outward normals, 3 per vertex.
    normals: Vec<f64>,
    /// Mean curvatures (k1 + k2) / 2, 1/µm.
    mean: Vec<f64>,
    /// Gaussian curvatures k1·k2, 1/µm².
    gaussian: Vec<f64>,
    /// Principal curvatures (k1, k2), k1 ≥ k2, 2 per vertex, 1/µm.
    principal: Vec<f64>,
    /// Principal directions (d1, d2), 6 per vertex, unit tangents.
    directions: Vec<f64>,
}

impl CurvatureArrays {
    fn new(mesh: &TissueMesh, topo: &Topology) -> Self {
        let c = outer_surface_curvature(mesh, topo);
        let n = c.vertices.len();
        CurvatureArrays {
            normals: c.normals.as_flattened().to_vec(),
            mean: (0..n).map(|i| c.mean(i)).collect(),
            gaussian: (0..n).map(|i| c.gaussian(i)).collect(),
            principal: (0..n).flat_map(|i| [c.k1[i], c.k2[i]]).collect(),
            directions: (0..n)
                .flat_map(|i| c.direction1[i].into_iter().chain(c.direction2[i]))
                .collect(),
            vertices: c.vertices,
        }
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

/// Wraps a mesh built by the pipeline, with its report, into a new handle.
pub(crate) fn pipeline_mesh_handle(
    mesh: TissueMesh,
    report: PipelineReport,
) -> *mut dracostem_mesh {
    pipeline_value_handle(MeshValue::new(mesh), report)
}

/// A new handle of `value` (a pipeline's mesh, maybe enhanced by STEM) with the
/// pipeline's report.
pub(crate) fn pipeline_value_handle(
    mut value: MeshValue,
    report: PipelineReport,
) -> *mut dracostem_mesh {
    value.report = Some(report);
    ffi::new_handle::<dracostem_mesh>(value)
}

/// How a mesh was reconstructed, in `dracostem_reconstruction_summary::reconstruction`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dracostem_reconstruction {
    /// Not built by the pipeline (`dracostem_mesh_from_arrays`).
    None = 0,
    /// A tetrahedral adjacency complex of the cells (the tissue has an inside).
    Volume = 1,
    /// A triangle complex over a one-cell-thick layer of cells closed by the exterior on
    /// both sides: epidermis-only images, flat sheets, 1 to 3 cells, and the layer method
    /// on an image without L2.
    Sheet = 2,
}

/// What the pipeline reported about a mesh, filled by `dracostem_mesh_report`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct dracostem_reconstruction_summary {
    /// A `dracostem_reconstruction` value.
    pub reconstruction: u32,
    /// Padding, always 0.
    pub reserved: u32,
    /// Number of cells of the image (background excluded; 0 for caller arrays).
    pub image_cell_count: u64,
    /// Number of cells in the mesh.
    pub cell_count: u64,
    /// Number of image cells with a wall that are not in the mesh (see
    /// `dracostem_mesh_unmeshed_cells`).
    pub unmeshed_cell_count: u64,
    /// Number of cells the volume complex could not reach, meshed apart by the sheet
    /// reconstruction (their walls with the other cells face the exterior).
    pub separate_cell_count: u64,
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
        value.replace_mesh(oriented);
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

/// Writes the optional borrowed view `data` to `*ptr` (NULL `ptr`: not wanted).
fn optional_view<T>(ptr: *mut *const T, data: &[T]) {
    ffi::write_optional(ptr, data.as_ptr());
}

/// Borrowed view of the pairs of triangles whose interiors intersect (exact test): with no
/// common vertex, an edge of one through the other or a coplanar overlap; with one common
/// vertex, the opposite edge of one through the other or a coplanar overlap (a fold); with
/// a common edge, the two folded flat onto each other. `*pairs` receives 2·`*count`
/// triangle indices (each pair ascending, pairs sorted). Touching without crossing (a
/// vertex or an edge lying on the other triangle, the rest on one side) is not counted, so
/// 0 pairs means the wall interiors are disjoint: embedded up to such touching contacts,
/// which FEM meshers such as TetGen may still report. Computed on first use; valid until
/// the mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `pairs` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_crossing_pairs(
    mesh: *const dracostem_mesh,
    pairs: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_crossing_pairs", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let crossings = value
            .crossings
            .get_or_init(|| crossing_triangle_pairs(&value.mesh));
        ffi::view(crossings.as_flattened(), crossings.len(), pairs, count)
    })
}

/// Borrowed views of the geometry of every cell, in the order of
/// `dracostem_mesh_cell_labels`: `*volumes` (µm³, enclosed volume of the cell's
/// outward-oriented surface; negative if it is inward-oriented, see
/// `dracostem_mesh_orient`), `*areas` (surface area, µm²), `*barycenters` (3 doubles per
/// cell: the volume centroid x, y, z in µm) and `*neighbor_counts` (number of adjacent
/// cells, the exterior excluded) each receive `*count` entries. Any of the four may be NULL
/// when not wanted; `count` may not. Computed on first use; the views stay valid until the
/// mesh is modified (`dracostem_mesh_orient`) or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `count` writable; the other out-params NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_cell_geometry(
    mesh: *const dracostem_mesh,
    volumes: *mut *const f64,
    areas: *mut *const f64,
    barycenters: *mut *const f64,
    neighbor_counts: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_cell_geometry", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let count = ffi::Out::new(count, "count")?;
        let cells = value.cell_arrays();
        optional_view(volumes, &cells.volumes);
        optional_view(areas, &cells.areas);
        optional_view(barycenters, &cells.barycenters);
        optional_view(neighbor_counts, &cells.neighbor_counts);
        count.write(cells.volumes.len());
        Ok(())
    })
}

/// Borrowed views of the geometry of every wall (the triangles sharing one label pair):
/// `*labels` receives 2 labels per wall (`[c, exterior]` for an outer wall, else
/// `[a, b]` with a < b), `*areas` the areas (µm²), `*normals` 3 doubles per wall (the
/// area-weighted mean unit normal, pointing from the first label into the second) and
/// `*centres` 3 doubles per wall (area-weighted centre, µm); `*count` walls, as
/// `wall_count` of `dracostem_mesh_info`. Any array out-param may be NULL when not wanted;
/// `count` may not. Computed on first use; valid until the mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `count` writable; the other out-params NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_wall_geometry(
    mesh: *const dracostem_mesh,
    labels: *mut *const u32,
    areas: *mut *const f64,
    normals: *mut *const f64,
    centres: *mut *const f64,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_wall_geometry", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let count = ffi::Out::new(count, "count")?;
        let walls = value.wall_arrays();
        optional_view(labels, &walls.labels);
        optional_view(areas, &walls.areas);
        optional_view(normals, &walls.normals);
        optional_view(centres, &walls.centres);
        count.write(walls.areas.len());
        Ok(())
    })
}

/// Borrowed views of the curvature of the outer tissue surface (the triangles touching the
/// exterior) at each of its `*count` vertices: `*vertices` (mesh vertex indices,
/// ascending), `*normals` (3 doubles per vertex, unit outward normal), `*mean` (mean
/// curvature (k1 + k2)/2, 1/µm), `*gaussian` (k1·k2, 1/µm²), `*principal_curvatures` (2
/// doubles per vertex: k1 ≥ k2) and `*principal_directions` (6 doubles per vertex: the unit
/// tangent directions d1 of k1 then d2 = normal × d1). Convex regions have positive
/// curvature (a sphere of radius R: k1 = k2 = 1/R). Estimated per vertex from per-face
/// curvature tensors (Rusinkiewicz 2004). Any array out-param may be NULL when not wanted;
/// `count` may not. Computed on first use; valid until the mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `count` writable; the other out-params NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_surface_curvature(
    mesh: *const dracostem_mesh,
    vertices: *mut *const u32,
    normals: *mut *const f64,
    mean: *mut *const f64,
    gaussian: *mut *const f64,
    principal_curvatures: *mut *const f64,
    principal_directions: *mut *const f64,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_surface_curvature", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let count = ffi::Out::new(count, "count")?;
        let c = value.curvature_arrays();
        optional_view(vertices, &c.vertices);
        optional_view(normals, &c.normals);
        optional_view(mean, &c.mean);
        optional_view(gaussian, &c.gaussian);
        optional_view(principal_curvatures, &c.principal);
        optional_view(principal_directions, &c.directions);
        count.write(c.vertices.len());
        Ok(())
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

/// Fills `*report` with what the pipeline reported about the mesh: the reconstruction it
/// used (volume or sheet), the image cells, the cells meshed, the image cells it could not
/// mesh and the cells it meshed apart. A mesh from caller arrays reports
/// `DRACOSTEM_RECONSTRUCTION_NONE` and no image cell.
///
/// # Safety
/// `mesh` must be a live mesh handle; `report` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_report(
    mesh: *const dracostem_mesh,
    report: *mut dracostem_reconstruction_summary,
) -> dracostem_status {
    ffi::call("dracostem_mesh_report", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let out = ffi::Out::new(report, "report")?;
        let cells = value.topology().cell_labels.len() as u64;
        out.write(match &value.report {
            None => dracostem_reconstruction_summary {
                cell_count: cells,
                ..dracostem_reconstruction_summary::default()
            },
            Some(r) => dracostem_reconstruction_summary {
                reconstruction: match r.reconstruction {
                    Reconstruction::Volume => dracostem_reconstruction::Volume,
                    Reconstruction::Sheet => dracostem_reconstruction::Sheet,
                } as u32,
                reserved: 0,
                image_cell_count: r.image_cells as u64,
                cell_count: cells,
                unmeshed_cell_count: r.unmeshed_labels.len() as u64,
                separate_cell_count: r.separate_cells as u64,
            },
        });
        Ok(())
    })
}

/// Borrowed view of the labels (ascending) of the image cells with a wall that the
/// pipeline could not mesh; `dracostem_mesh_unmeshed_reason` gives why. Empty for a mesh
/// from caller arrays. Valid until the mesh is freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `labels` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_unmeshed_cells(
    mesh: *const dracostem_mesh,
    labels: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_unmeshed_cells", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let unmeshed: &[u32] = value
            .report
            .as_ref()
            .map_or(&[], |r| r.unmeshed_labels.as_slice());
        ffi::view(unmeshed, unmeshed.len(), labels, count)
    })
}

/// Why the `index`-th cell of `dracostem_mesh_unmeshed_cells` is not in the mesh (e.g. "no
/// image corner (4 labels meeting) anchors it"), owned by the mesh and valid until it is
/// freed; NULL when `mesh` is not a live mesh or `index` is out of range.
///
/// # Safety
/// `mesh` may be anything; only live handles are dereferenced.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_unmeshed_reason(
    mesh: *const dracostem_mesh,
    index: usize,
) -> *const c_char {
    ffi::call_or(std::ptr::null(), || {
        let Ok(handle) = ffi::handle_ref(mesh, "mesh") else {
            return std::ptr::null();
        };
        handle
            .value
            .report
            .as_ref()
            .and_then(|r| r.unmeshed_reasons.get(index))
            .map_or(std::ptr::null(), |reason| reason.as_ptr())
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
