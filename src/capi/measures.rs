//! Measures of a `dracostem_mesh` for external cross-checks (the comparison harness of
//! `cpp_tests/harness` compares them with OpenMesh, CGAL and TetGen): per triangle its area
//! and angles, per edge its length and number of triangles, per vertex its valence in the
//! whole mesh and in each cell surface, per cell its convex hull volume and its closure
//! defects (open edges, pinched edges and vertices); and a copy of an image's labels, so
//! that a comparator meshes exactly the label volume the library read.
//!
//! Every array is computed from the library's own code ([`Topology`], the triangle area of
//! [`crate::mesh::properties`], [`convex_hull_volume`]) on first use and cached in the mesh
//! handle (dropped with the other derived values when the mesh changes); the views follow
//! the conventions of [`super::mesh`].

use super::ffi::{self, CallResult, Failure};
use super::image::{dracostem_image, dracostem_sample_type};
use super::mesh::{MeshValue, dracostem_mesh};
use super::status::dracostem_status;
use crate::geometry::hull::convex_hull_volume;
use crate::geometry::vec::{cross, dot, norm, sub, triangle_cross};
use crate::image::LabelData;
use crate::mesh::{TissueMesh, Topology};
use rayon::prelude::*;
use std::ffi::c_void;
use std::sync::OnceLock;

/// The measure arrays of one mesh handle, each computed on first use.
#[derive(Default)]
pub(crate) struct MeasureCache {
    triangles: OnceLock<TriangleMeasures>,
    edges: OnceLock<EdgeMeasures>,
    valences: OnceLock<Vec<u32>>,
    surfaces: OnceLock<CellSurfaces>,
    cells: OnceLock<CellMeasures>,
}

/// Per-triangle areas and corner angles.
struct TriangleMeasures {
    /// Areas, µm².
    areas: Vec<f64>,
    /// Interior angles, 3 per triangle (at corner k of the triangle's vertex order), rad.
    angles: Vec<f64>,
}

/// The angle between `u` and `v` (rad), accurate for small and flat angles alike.
fn angle_between(u: [f64; 3], v: [f64; 3]) -> f64 {
    norm(cross(u, v)).atan2(dot(u, v))
}

impl TriangleMeasures {
    fn new(mesh: &TissueMesh) -> Self {
        let per: Vec<(f64, [f64; 3])> = (0..mesh.triangles.len())
            .into_par_iter()
            .map(|t| {
                let [p, q, r] = mesh.triangle_points(t);
                let area = 0.5 * norm(triangle_cross(p, q, r));
                let angles = [
                    angle_between(sub(q, p), sub(r, p)),
                    angle_between(sub(r, q), sub(p, q)),
                    angle_between(sub(p, r), sub(q, r)),
                ];
                (area, angles)
            })
            .collect();
        TriangleMeasures {
            areas: per.iter().map(|(a, _)| *a).collect(),
            angles: per.iter().flat_map(|(_, a)| *a).collect(),
        }
    }
}

/// Per-edge vertex pairs, lengths and numbers of triangles, in the topology's edge order.
struct EdgeMeasures {
    /// `[lo, hi]` vertex pairs, 2 per edge.
    edges: Vec<u32>,
    /// Lengths, µm.
    lengths: Vec<f64>,
    /// Numbers of incident triangles.
    triangle_counts: Vec<u32>,
}

impl EdgeMeasures {
    fn new(mesh: &TissueMesh, topo: &Topology) -> Self {
        EdgeMeasures {
            edges: topo.edges.as_flattened().to_vec(),
            lengths: topo
                .edges
                .iter()
                .map(|&[a, b]| norm(sub(mesh.vertices[b as usize], mesh.vertices[a as usize])))
                .collect(),
            triangle_counts: topo
                .edge_triangles
                .rows()
                .map(|row| row.len() as u32)
                .collect(),
        }
    }
}

/// Per-cell surface vertices with their valence in that surface (compressed rows).
struct CellSurfaces {
    /// Row starts, one per cell plus one.
    offsets: Vec<u32>,
    /// Vertices of each cell's surface, ascending within a row.
    vertices: Vec<u32>,
    /// Valence of each listed vertex in its cell's surface.
    valences: Vec<u32>,
}

/// The sorted distinct edges (topology edge ids) of the triangles of one cell, each with
/// the number of the cell's triangles using it.
fn cell_edge_uses(topo: &Topology, triangles: &[u32]) -> Vec<(u32, u32)> {
    let mut ids: Vec<u32> = triangles
        .iter()
        .flat_map(|&t| topo.triangle_edges[t as usize])
        .collect();
    ids.sort_unstable();
    ids.chunk_by(|a, b| a == b)
        .map(|g| (g[0], g.len() as u32))
        .collect()
}

/// The vertices of one cell's surface (ascending) with their valence in it.
fn cell_surface(mesh: &TissueMesh, topo: &Topology, triangles: &[u32]) -> Vec<(u32, u32)> {
    let mut ends: Vec<u32> = cell_edge_uses(topo, triangles)
        .iter()
        .flat_map(|&(e, _)| topo.edges[e as usize])
        .collect();
    // Every vertex of a triangle is the end of two of its edges, so the vertices of the
    // surface are exactly the edge ends.
    debug_assert!(
        triangles
            .iter()
            .flat_map(|&t| mesh.triangles[t as usize])
            .all(|v| ends.contains(&v))
    );
    ends.sort_unstable();
    ends.chunk_by(|a, b| a == b)
        .map(|g| (g[0], g.len() as u32))
        .collect()
}

impl CellSurfaces {
    fn new(mesh: &TissueMesh, topo: &Topology) -> Self {
        let rows: Vec<Vec<(u32, u32)>> = (0..topo.cell_labels.len())
            .into_par_iter()
            .map(|i| cell_surface(mesh, topo, topo.cell_triangles.row(i)))
            .collect();
        let mut offsets = Vec::with_capacity(rows.len() + 1);
        offsets.push(0u32);
        let (mut vertices, mut valences) = (Vec::new(), Vec::new());
        for row in &rows {
            vertices.extend(row.iter().map(|&(v, _)| v));
            valences.extend(row.iter().map(|&(_, n)| n));
            offsets.push(vertices.len() as u32);
        }
        CellSurfaces {
            offsets,
            vertices,
            valences,
        }
    }
}

/// Per-cell convex hull volumes and closure defects, in the order of the cell labels.
struct CellMeasures {
    /// Volumes of the convex hulls of the cells' vertices, µm³.
    hull_volumes: Vec<f64>,
    /// Edges used by an odd number of the cell's triangles (the surface is open there).
    open_edges: Vec<u32>,
    /// Edges used by more than two of the cell's triangles.
    pinched_edges: Vec<u32>,
    /// Vertices around which the cell's triangles form more than one edge-connected fan.
    pinched_vertices: Vec<u32>,
}

/// Smallest representative of `x` in the union-find forest `parent`.
fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Number of vertices of one cell's surface around which its triangles do not form a
/// single fan: the triangles at a vertex are joined when they share an edge incident to
/// it, and a vertex with more than one group is pinched.
fn pinched_vertex_count(mesh: &TissueMesh, topo: &Topology, triangles: &[u32]) -> u32 {
    // (vertex, the two edges of the triangle incident to it).
    let mut corners: Vec<(u32, [u32; 2])> = Vec::with_capacity(triangles.len() * 3);
    for &t in triangles {
        let tri = mesh.triangles[t as usize];
        let e = topo.triangle_edges[t as usize];
        // Edge k runs from corner k to corner k + 1, so corner k touches edges k − 1 and k.
        for k in 0..3 {
            corners.push((tri[k], [e[(k + 2) % 3], e[k]]));
        }
    }
    corners.sort_unstable();
    let mut pinched = 0;
    let mut parent = Vec::new();
    for fan in corners.chunk_by(|a, b| a.0 == b.0) {
        parent.clear();
        parent.extend(0..fan.len());
        for i in 0..fan.len() {
            for j in i + 1..fan.len() {
                if fan[i].1.iter().any(|e| fan[j].1.contains(e)) {
                    let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let groups = (0..fan.len())
            .filter(|&i| find(&mut parent, i) == i)
            .count();
        if groups > 1 {
            pinched += 1;
        }
    }
    pinched
}

impl CellMeasures {
    fn new(mesh: &TissueMesh, topo: &Topology, surfaces: &CellSurfaces) -> Self {
        let per: Vec<(f64, u32, u32, u32)> = (0..topo.cell_labels.len())
            .into_par_iter()
            .map(|i| {
                let triangles = topo.cell_triangles.row(i);
                let (start, end) = (
                    surfaces.offsets[i] as usize,
                    surfaces.offsets[i + 1] as usize,
                );
                let points: Vec<[f64; 3]> = surfaces.vertices[start..end]
                    .iter()
                    .map(|&v| mesh.vertices[v as usize])
                    .collect();
                let uses = cell_edge_uses(topo, triangles);
                let open = uses.iter().filter(|&&(_, n)| n % 2 == 1).count() as u32;
                let pinched = uses.iter().filter(|&&(_, n)| n > 2).count() as u32;
                (
                    convex_hull_volume(&points),
                    open,
                    pinched,
                    pinched_vertex_count(mesh, topo, triangles),
                )
            })
            .collect();
        CellMeasures {
            hull_volumes: per.iter().map(|p| p.0).collect(),
            open_edges: per.iter().map(|p| p.1).collect(),
            pinched_edges: per.iter().map(|p| p.2).collect(),
            pinched_vertices: per.iter().map(|p| p.3).collect(),
        }
    }
}

impl MeshValue {
    fn triangle_measures(&self) -> &TriangleMeasures {
        self.measures
            .triangles
            .get_or_init(|| TriangleMeasures::new(&self.mesh))
    }

    fn edge_measures(&self) -> &EdgeMeasures {
        self.measures
            .edges
            .get_or_init(|| EdgeMeasures::new(&self.mesh, self.topology()))
    }

    fn vertex_valences(&self) -> &[u32] {
        self.measures.valences.get_or_init(|| {
            let topo = self.topology();
            (0..self.mesh.vertices.len())
                .map(|v| topo.valence(v) as u32)
                .collect()
        })
    }

    fn cell_surfaces(&self) -> &CellSurfaces {
        self.measures
            .surfaces
            .get_or_init(|| CellSurfaces::new(&self.mesh, self.topology()))
    }

    fn cell_measures(&self) -> &CellMeasures {
        self.measures
            .cells
            .get_or_init(|| CellMeasures::new(&self.mesh, self.topology(), self.cell_surfaces()))
    }
}

/// Writes the optional borrowed view `data` to `*ptr` (NULL `ptr`: not wanted).
fn optional_view<T>(ptr: *mut *const T, data: &[T]) {
    ffi::write_optional(ptr, data.as_ptr());
}

/// Borrowed views of the area of every triangle (`*areas`, µm²) and of its three interior
/// angles (`*angles`, 3 doubles per triangle in radians: the angle at the triangle's first,
/// second and third vertex as listed by `dracostem_mesh_triangles`); `*count` triangles.
/// Either array out-param may be NULL when not wanted; `count` may not. Computed on first
/// use; valid until the mesh is modified (`dracostem_mesh_orient`) or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `count` writable; the other out-params NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_triangle_measures(
    mesh: *const dracostem_mesh,
    areas: *mut *const f64,
    angles: *mut *const f64,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_triangle_measures", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let count = ffi::Out::new(count, "count")?;
        let m = value.triangle_measures();
        optional_view(areas, &m.areas);
        optional_view(angles, &m.angles);
        count.write(m.areas.len());
        Ok(())
    })
}

/// Borrowed views of the distinct edges of the mesh, as `edge_count` of
/// `dracostem_mesh_info`: `*edges` receives 2 vertex indices per edge (lower first; edges in
/// ascending lexicographic order), `*lengths` their lengths (µm) and `*triangle_counts` the
/// number of triangles using each edge (2 inside a wall, 3 or more on a junction line).
/// Any array out-param may be NULL when not wanted; `count` may not. Computed on first use;
/// valid until the mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `count` writable; the other out-params NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_edge_measures(
    mesh: *const dracostem_mesh,
    edges: *mut *const u32,
    lengths: *mut *const f64,
    triangle_counts: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_edge_measures", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let count = ffi::Out::new(count, "count")?;
        let m = value.edge_measures();
        optional_view(edges, &m.edges);
        optional_view(lengths, &m.lengths);
        optional_view(triangle_counts, &m.triangle_counts);
        count.write(m.lengths.len());
        Ok(())
    })
}

/// Borrowed view of the valence of every vertex in the whole mesh (its number of distinct
/// neighbours along edges, over all walls): `*valences` receives `*count` entries, one per
/// vertex of `dracostem_mesh_vertices`. Computed on first use; valid until the mesh is
/// modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `valences` and `count` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_vertex_valences(
    mesh: *const dracostem_mesh,
    valences: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_vertex_valences", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let data = value.vertex_valences();
        ffi::view(data, data.len(), valences, count)
    })
}

/// Borrowed views of the vertices of every cell's closed surface, as compressed rows in the
/// order of `dracostem_mesh_cell_labels`: `*offsets` receives `*count` + 1 entries, and
/// cell i's vertices (ascending) are `vertices[offsets[i] .. offsets[i + 1]]`, each with its
/// valence in that cell's surface (the number of distinct neighbours over the cell's own
/// triangles) at the same position of `*valences`. Any array out-param may be NULL when not
/// wanted; `count` (the number of cells) may not. Computed on first use; valid until the
/// mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `count` writable; the other out-params NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_cell_surfaces(
    mesh: *const dracostem_mesh,
    offsets: *mut *const u32,
    vertices: *mut *const u32,
    valences: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_cell_surfaces", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let count = ffi::Out::new(count, "count")?;
        let s = value.cell_surfaces();
        optional_view(offsets, &s.offsets);
        optional_view(vertices, &s.vertices);
        optional_view(valences, &s.valences);
        count.write(s.offsets.len() - 1);
        Ok(())
    })
}

/// Borrowed views of per-cell measures, in the order of `dracostem_mesh_cell_labels`:
/// `*hull_volumes` (µm³, the volume of the convex hull of the cell's vertices, the
/// denominator of the cell convexity estimator), and the closure defects of the cell's
/// surface: `*open_edges` (edges used by an odd number of the cell's triangles: the cell is
/// not closed there), `*pinched_edges` (edges used by more than two of its triangles) and
/// `*pinched_vertices` (vertices around which its triangles form more than one fan, joined
/// through shared edges). A cell with no defect is a closed 2-manifold surface; open cells
/// fail `dracostem_mesh_check`, pinched ones pass it. Any array out-param may be NULL when
/// not wanted; `count` (the number of cells) may not. Computed on first use; valid until
/// the mesh is modified or freed.
///
/// # Safety
/// `mesh` must be a live mesh handle; `count` writable; the other out-params NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_mesh_cell_measures(
    mesh: *const dracostem_mesh,
    hull_volumes: *mut *const f64,
    open_edges: *mut *const u32,
    pinched_edges: *mut *const u32,
    pinched_vertices: *mut *const u32,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_mesh_cell_measures", |sinks| {
        let value = sinks.subject(ffi::handle_ref(mesh, "mesh")?);
        let count = ffi::Out::new(count, "count")?;
        let c = value.cell_measures();
        optional_view(hull_volumes, &c.hull_volumes);
        optional_view(open_edges, &c.open_edges);
        optional_view(pinched_edges, &c.pinched_edges);
        optional_view(pinched_vertices, &c.pinched_vertices);
        count.write(c.hull_volumes.len());
        Ok(())
    })
}

/// Narrows `labels` to `T` for a caller buffer, or fails naming the first label that does
/// not fit.
fn narrowed<T: TryFrom<u32>>(labels: impl Iterator<Item = u32>, width: &str) -> CallResult<Vec<T>> {
    labels
        .map(|l| {
            T::try_from(l).map_err(|_| {
                Failure::invalid(format!("label {l} does not fit in a {width} sample"))
            })
        })
        .collect()
}

/// Copies the labels of `image` (nx·ny·nz samples, x fastest: index i + nx·(j + ny·k), as
/// the image holds them after loading: label 0 already merged into a non-zero background)
/// into the caller's `buffer` as samples of `sample_type` (a `dracostem_sample_type`
/// value: 1 = uint8_t, 2 = uint16_t, 4 = uint32_t), which holds `capacity` samples;
/// `*count` (may be NULL) receives nx·ny·nz. A NULL `buffer` with capacity 0 is a size
/// query; a smaller buffer gives `DRACOSTEM_STATUS_BUFFER_TOO_SMALL`, a label too large for
/// `sample_type` or a misaligned buffer `DRACOSTEM_STATUS_INVALID_ARGUMENT`; the buffer is
/// untouched on failure.
///
/// # Safety
/// `image` must be a live image handle; `buffer` NULL or writable for `capacity` samples of
/// `sample_type`; `count` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dracostem_image_copy_labels(
    image: *const dracostem_image,
    sample_type: u32,
    buffer: *mut c_void,
    capacity: usize,
    count: *mut usize,
) -> dracostem_status {
    ffi::call("dracostem_image_copy_labels", |sinks| {
        let value = sinks.subject(ffi::handle_ref(image, "image")?);
        let sample = dracostem_sample_type::from_code(sample_type)?;
        let data = value.volume.data();
        let len = data.len();
        if buffer.is_null() {
            if capacity != 0 {
                return Err(Failure::new(
                    dracostem_status::NullArgument,
                    format!("argument `buffer` is NULL but its capacity is {capacity}"),
                ));
            }
            ffi::write_optional(count, len);
            return Ok(());
        }
        if capacity < len {
            ffi::write_optional(count, len);
            return Err(Failure::new(
                dracostem_status::BufferTooSmall,
                format!("buffer `buffer` holds {capacity} samples but {len} are needed"),
            ));
        }
        let labels = (0..len).map(|i| data.get(i));
        match (sample, data) {
            (dracostem_sample_type::U8, LabelData::U8(v)) => {
                ffi::copy_to_caller(v, aligned(buffer.cast::<u8>())?, capacity, count, "buffer")
            }
            (dracostem_sample_type::U16, LabelData::U16(v)) => {
                ffi::copy_to_caller(v, aligned(buffer.cast::<u16>())?, capacity, count, "buffer")
            }
            (dracostem_sample_type::U32, LabelData::U32(v)) => {
                ffi::copy_to_caller(v, aligned(buffer.cast::<u32>())?, capacity, count, "buffer")
            }
            (dracostem_sample_type::U8, _) => {
                let out = aligned(buffer.cast::<u8>())?;
                let v: Vec<u8> = narrowed(labels, "uint8_t")?;
                ffi::copy_to_caller(&v, out, capacity, count, "buffer")
            }
            (dracostem_sample_type::U16, _) => {
                let out = aligned(buffer.cast::<u16>())?;
                let v: Vec<u16> = narrowed(labels, "uint16_t")?;
                ffi::copy_to_caller(&v, out, capacity, count, "buffer")
            }
            (dracostem_sample_type::U32, _) => {
                let out = aligned(buffer.cast::<u32>())?;
                let v: Vec<u32> = labels.collect();
                ffi::copy_to_caller(&v, out, capacity, count, "buffer")
            }
        }
    })
}

/// `ptr` if it is aligned for `T`, else an invalid-argument failure.
fn aligned<T>(ptr: *mut T) -> CallResult<*mut T> {
    if ptr.is_aligned() {
        Ok(ptr)
    } else {
        Err(Failure::invalid(
            "argument `buffer` is not aligned for its sample type",
        ))
    }
}
