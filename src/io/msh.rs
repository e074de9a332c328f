//! Gmsh MSH 4.1 (ASCII) for FEM codes (Gmsh, meshio, dolfinx `gmshio`).
//!
//! Entities and physical groups:
//! - one surface entity per wall (tag `w + 1` for wall `w` of [`Topology::walls`]) with a
//!   physical surface of the same tag named `wall_<a>_<b>` (two cells, a < b) or
//!   `outer_<c>` (cell against the exterior); its triangles are all oriented from the
//!   first label of the name into the second (into the exterior for an outer wall);
//! - one curve entity per junction line (a maximal chain of junction edges with the same
//!   label set, [`Topology::junction_lines`]) with a physical curve of the same tag named
//!   `junction_<cells ascending>[_ext]` (`_ext` when the exterior is in the set; `_2`, `_3`
//!   ... appended when several lines share a label set); its line elements follow the chain;
//! - one volume entity per cell (tag = cell index + 1), bounded by its walls (signed tags:
//!   negative when the wall's orientation points into the cell), without elements and
//!   without a physical group, so that the file describes a surface mesh (dolfinx sees a
//!   topological dimension of 2) while Gmsh keeps the cell → wall topology.
//!
//! The entities form a boundary representation: one point entity per end of a junction
//! line (no physical group, no element), each curve bounded by its begin and end points
//! (`begin -end`; a closed line begins and ends at its first vertex), each surface bounded
//! by the junction lines along its border (signed: positive when the line runs along the
//! border counter-clockwise about the surface normal). Each node is written once, in the
//! block of the lowest-dimensional entity it lies on (point, then the first junction line
//! through it, then the first wall containing it); node tag = vertex index + 1. Vertices
//! used by no triangle are not written.
//!
//! With this B-rep, Gmsh can tetrahedralize the cells: `gmsh.open(file);
//! gmsh.model.mesh.createGeometry(); gmsh.model.mesh.generate(3)` (checked with Gmsh 4.15
//! on block meshes; `createGeometry` re-parametrizes the walls, which can fail on strongly
//! non-planar walls).

use crate::Result;
use crate::io::write_error;
use crate::mesh::{TissueMesh, Topology};
use std::fmt::Write as _;
use std::io::Write;

/// The physical-group names of a mesh: walls (by wall index) and junction lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PhysicalNames {
    /// Name of each wall, in the order of [`Topology::walls`].
    pub walls: Vec<String>,
    /// Name of each junction line, in the order of [`Topology::junction_lines`].
    pub junctions: Vec<String>,
}

/// The names [`write_msh`] gives to the physical groups of `mesh`.
pub fn physical_names(topo: &Topology) -> PhysicalNames {
    let ext = topo.exterior;
    let walls = topo
        .walls
        .iter()
        .map(|&[a, b]| {
            if b == ext {
                format!("outer_{a}")
            } else {
                format!("wall_{a}_{b}")
            }
        })
        .collect();
    let lines = topo.junction_lines();
    let mut junctions: Vec<String> = Vec::with_capacity(lines.len());
    let mut previous: Option<(&[u32], usize)> = None;
    for i in 0..lines.len() {
        let set = topo.edge_labels.row(lines.edges.row(i)[0] as usize);
        let repeat = match previous {
            Some((p, k)) if p == set => k + 1,
            _ => 1,
        };
        previous = Some((set, repeat));
        let mut name = String::from("junction");
        for &l in set.iter().filter(|&&l| l != ext) {
            let _ = write!(name, "_{l}");
        }
        if set.contains(&ext) {
            name.push_str("_ext");
        }
        if repeat > 1 {
            let _ = write!(name, "_{repeat}");
        }
        junctions.push(name);
    }
    PhysicalNames { walls, junctions }
}

/// Bounding box of some vertices as `min x y z max x y z`.
fn bbox(mesh: &TissueMesh, vertices: impl Iterator<Item = u32>) -> String {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in vertices {
        let p = mesh.vertices[v as usize];
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if lo[0] > hi[0] {
        return "0 0 0 0 0 0".to_string();
    }
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}",
        lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
    )
}

/// Writes `mesh` as Gmsh MSH 4.1 ASCII.
pub fn write_msh(mesh: &TissueMesh, out: &mut dyn Write) -> Result<()> {
    let topo = Topology::new(mesh);
    let lines = topo.junction_lines();
    let names = physical_names(&topo);
    let mut s = String::new();
    s.push_str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");

    s.push_str("$PhysicalNames\n");
    let _ = writeln!(s, "{}", names.walls.len() + names.junctions.len());
    for (i, name) in names.junctions.iter().enumerate() {
        let _ = writeln!(s, "1 {} \"{name}\"", i + 1);
    }
    for (w, name) in names.walls.iter().enumerate() {
        let _ = writeln!(s, "2 {} \"{name}\"", w + 1);
    }
    s.push_str("$EndPhysicalNames\n");

    s.push_str("$Entities\n");
    let brep = Brep::new(mesh, &topo, &lines);
    let _ = writeln!(
        s,
        "{} {} {} {}",
        brep.points.len(),
        lines.len(),
        topo.walls.len(),
        topo.cell_labels.len()
    );
    for (k, &v) in brep.points.iter().enumerate() {
        let p = mesh.vertices[v as usize];
        let _ = writeln!(s, "{} {:?} {:?} {:?} 0", k + 1, p[0], p[1], p[2]);
    }
    for i in 0..lines.len() {
        let b = bbox(mesh, lines.vertices.row(i).iter().copied());
        let (begin, end) = brep.line_points[i];
        let _ = writeln!(s, "{} {b} 1 {} 2 {begin} -{end}", i + 1, i + 1);
    }
    for (w, triangles) in topo.wall_triangles.rows().enumerate() {
        let vs = triangles.iter().flat_map(|&t| mesh.triangles[t as usize]);
        let curves = &brep.wall_curves[w];
        let _ = write!(
            s,
            "{} {} 1 {} {}",
            w + 1,
            bbox(mesh, vs),
            w + 1,
            curves.len()
        );
        for c in curves {
            let _ = write!(s, " {c}");
        }
        s.push('\n');
    }
    for (i, triangles) in topo.cell_triangles.rows().enumerate() {
        let label = topo.cell_labels[i];
        let vs = triangles.iter().flat_map(|&t| mesh.triangles[t as usize]);
        let mut walls: Vec<i64> = triangles
            .iter()
            .map(|&t| topo.triangle_walls[t as usize])
            .map(|w| {
                let outward = topo.walls[w as usize][0] == label;
                if outward {
                    i64::from(w) + 1
                } else {
                    -(i64::from(w) + 1)
                }
            })
            .collect();
        walls.sort_unstable_by_key(|w| (w.abs(), *w));
        walls.dedup();
        let _ = write!(s, "{} {} 0 {}", i + 1, bbox(mesh, vs), walls.len());
        for w in walls {
            let _ = write!(s, " {w}");
        }
        s.push('\n');
    }
    s.push_str("$EndEntities\n");
    out.write_all(s.as_bytes()).map_err(write_error)?;
    s.clear();

    write_nodes(mesh, &topo, &lines, &brep, &mut s);
    write_elements(mesh, &topo, &lines, &mut s);
    out.write_all(s.as_bytes()).map_err(write_error)
}

/// The boundary-representation part of the entities (see the module documentation).
struct Brep {
    /// Vertices that are point entities (tag = index + 1), ascending.
    points: Vec<u32>,
    /// Begin and end point tags of each junction line.
    line_points: Vec<(u32, u32)>,
    /// Signed curve tags bounding each wall.
    wall_curves: Vec<Vec<i64>>,
}

impl Brep {
    fn new(mesh: &TissueMesh, topo: &Topology, lines: &crate::mesh::JunctionLines) -> Brep {
        let mut points: Vec<u32> = (0..lines.len())
            .flat_map(|i| {
                let row = lines.vertices.row(i);
                [row[0], row[row.len() - 1]]
            })
            .collect();
        points.sort_unstable();
        points.dedup();
        let tag = |v: u32| points.binary_search(&v).map_or(0, |k| k as u32 + 1);
        let line_points = (0..lines.len())
            .map(|i| {
                let row = lines.vertices.row(i);
                (tag(row[0]), tag(row[row.len() - 1]))
            })
            .collect();
        // Edge → (line, position in the line).
        let mut edge_line = vec![(u32::MAX, 0u32); topo.edges.len()];
        for i in 0..lines.len() {
            for (k, &e) in lines.edges.row(i).iter().enumerate() {
                edge_line[e as usize] = (i as u32, k as u32);
            }
        }
        let mut wall_curves = Vec::with_capacity(topo.walls.len());
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for (w, triangles) in topo.wall_triangles.rows().enumerate() {
            edges.clear();
            for &t in triangles {
                for e in topo.triangle_edges[t as usize] {
                    edges.push((e, t));
                }
            }
            edges.sort_unstable();
            let mut curves: Vec<i64> = Vec::new();
            for group in edges.chunk_by(|x, y| x.0 == y.0) {
                let [(e, t)] = group else { continue };
                let (line, k) = edge_line[*e as usize];
                if line == u32::MAX {
                    continue;
                }
                let row = lines.vertices.row(line as usize);
                let (u, v) = (row[k as usize], row[k as usize + 1]);
                let tri = mesh.triangle_outward_from(*t as usize, topo.walls[w][0]);
                let along = (0..3).any(|j| tri[j] == u && tri[(j + 1) % 3] == v);
                let curve = i64::from(line) + 1;
                curves.push(if along { curve } else { -curve });
            }
            curves.sort_unstable_by_key(|c| (c.abs(), *c));
            curves.dedup();
            wall_curves.push(curves);
        }
        Brep {
            points,
            line_points,
            wall_curves,
        }
    }
}

/// Entity of each vertex: `(dim, tag)`, or `None` for an unused vertex.
fn node_entities(
    mesh: &TissueMesh,
    topo: &Topology,
    lines: &crate::mesh::JunctionLines,
    brep: &Brep,
) -> Vec<Option<(u8, u32)>> {
    let mut entity = vec![None; mesh.vertices.len()];
    for (k, &v) in brep.points.iter().enumerate() {
        entity[v as usize] = Some((0u8, k as u32 + 1));
    }
    for i in 0..lines.len() {
        for &v in lines.vertices.row(i) {
            entity[v as usize].get_or_insert((1u8, i as u32 + 1));
        }
    }
    for (w, triangles) in topo.wall_triangles.rows().enumerate() {
        for &t in triangles {
            for v in mesh.triangles[t as usize] {
                entity[v as usize].get_or_insert((2u8, w as u32 + 1));
            }
        }
    }
    entity
}

fn write_nodes(
    mesh: &TissueMesh,
    topo: &Topology,
    lines: &crate::mesh::JunctionLines,
    brep: &Brep,
    s: &mut String,
) {
    let entity = node_entities(mesh, topo, lines, brep);
    let mut order: Vec<u32> = (0..mesh.vertices.len() as u32)
        .filter(|&v| entity[v as usize].is_some())
        .collect();
    order.sort_by_key(|&v| (entity[v as usize], v));
    let blocks: Vec<&[u32]> = order
        .chunk_by(|&x, &y| entity[x as usize] == entity[y as usize])
        .collect();
    let (min, max) = (
        order.iter().min().map_or(0, |v| v + 1),
        order.iter().max().map_or(0, |v| v + 1),
    );
    s.push_str("$Nodes\n");
    let _ = writeln!(s, "{} {} {min} {max}", blocks.len(), order.len());
    for block in blocks {
        let (dim, tag) = entity[block[0] as usize].unwrap_or((2, 0));
        let _ = writeln!(s, "{dim} {tag} 0 {}", block.len());
        for v in block {
            let _ = writeln!(s, "{}", v + 1);
        }
        for &v in block {
            let p = mesh.vertices[v as usize];
            let _ = writeln!(s, "{:?} {:?} {:?}", p[0], p[1], p[2]);
        }
    }
    s.push_str("$EndNodes\n");
}

fn write_elements(
    mesh: &TissueMesh,
    topo: &Topology,
    lines: &crate::mesh::JunctionLines,
    s: &mut String,
) {
    let total = lines.edges.values.len() + mesh.triangles.len();
    s.push_str("$Elements\n");
    let _ = writeln!(s, "{} {total} 1 {total}", lines.len() + topo.walls.len());
    let mut tag = 1usize;
    for i in 0..lines.len() {
        let vs = lines.vertices.row(i);
        let _ = writeln!(s, "1 {} 1 {}", i + 1, vs.len() - 1);
        for pair in vs.windows(2) {
            let _ = writeln!(s, "{tag} {} {}", pair[0] + 1, pair[1] + 1);
            tag += 1;
        }
    }
    for (w, triangles) in topo.wall_triangles.rows().enumerate() {
        let first = topo.walls[w][0];
        let _ = writeln!(s, "2 {} 2 {}", w + 1, triangles.len());
        for &t in triangles {
            let [a, b, c] = mesh.triangle_outward_from(t as usize, first);
            let _ = writeln!(s, "{tag} {} {} {}", a + 1, b + 1, c + 1);
            tag += 1;
        }
    }
    s.push_str("$EndElements\n");
}
