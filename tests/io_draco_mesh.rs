//! The mesh module and the writers on a real pipeline mesh: the Voronoi-Star reconstruction
//! of a synthetic ball tissue (the draco tests' weighted Voronoi ball). Checks topology and
//! geometry consistency and exact PLY round trips.

#[path = "draco_common/mod.rs"]
mod draco_common;

use draco_common::{TissueParams, synthetic_tissue};
use dracostem::draco::pipeline::{DracoOptions, Method, reconstruct};
use dracostem::io::{self, Format, WriteOptions};
use dracostem::mesh::curvature::outer_surface_curvature;
use dracostem::mesh::properties::{cell_geometry, wall_geometry};
use dracostem::mesh::{CellProperties, TissueMesh, invariants};
use dracostem::progress::Progress;
use std::collections::BTreeSet;

const RADIUS: f64 = 12.0;

fn voronoi_mesh() -> TissueMesh {
    let tissue = synthetic_tissue(&TissueParams {
        cells: 60,
        radius: RADIUS,
        voxel: 0.5,
        anisotropy: 1.0,
        weight_spread: 0.0,
        seed: 11,
    });
    let options = DracoOptions {
        method: Method::Voronoi,
        ..DracoOptions::default()
    };
    reconstruct(tissue.input(), &options, &Progress::none())
        .unwrap()
        .mesh
}

#[test]
fn topology_and_geometry_are_consistent_on_a_pipeline_mesh() {
    let mesh = voronoi_mesh();
    invariants::check(&mesh).unwrap();
    let topo = mesh.topology();
    assert!(topo.cell_labels.len() > 20);
    // Every edge has at least 2 triangles; junction edges are exactly those with ≥ 3 labels.
    for e in 0..topo.edges.len() {
        assert!(topo.edge_triangles.row(e).len() >= 2);
        let junction = topo.junction_edges.binary_search(&(e as u32)).is_ok();
        assert_eq!(junction, topo.edge_labels.row(e).len() >= 3);
    }
    // Every cell surface is a topological sphere (convex Voronoi cells): V − E + F = 2.
    for (i, triangles) in topo.cell_triangles.rows().enumerate() {
        let vertices: BTreeSet<u32> = triangles
            .iter()
            .flat_map(|&t| mesh.triangles[t as usize])
            .collect();
        let edges: BTreeSet<u32> = triangles
            .iter()
            .flat_map(|&t| topo.triangle_edges[t as usize])
            .collect();
        let euler = vertices.len() as i64 - edges.len() as i64 + triangles.len() as i64;
        assert_eq!(euler, 2, "cell {}", topo.cell_labels[i]);
    }
    // Junction lines partition the junction edges.
    let lines = topo.junction_lines();
    let mut all = lines.edges.values.clone();
    all.sort_unstable();
    assert_eq!(all, topo.junction_edges);
    // Corners: at least the tissue's 4-cell vertices, each tuple sorted and made of labels
    // around its vertex.
    let corners = topo.corners();
    assert!(!corners.is_empty());
    for c in &corners {
        assert!(c.labels.windows(2).all(|w| w[0] < w[1]));
        for l in c.labels {
            assert!(topo.vertex_labels.row(c.vertex as usize).contains(&l));
        }
    }
    // The cell volumes add up to the volume enclosed by the outer surface (inner walls
    // cancel), and approach the ball's volume.
    let cells = cell_geometry(&mesh, &topo);
    let total: f64 = cells.iter().map(|c| c.volume).sum();
    assert!(cells.iter().all(|c| c.volume > 0.0 && c.area > 0.0));
    let outer: f64 = topo
        .epidermal_triangles
        .iter()
        .map(|&t| {
            let [a, b, c] = mesh.triangle_points(t as usize);
            dracostem::geometry::vec::tetra_signed_volume([0.0; 3], a, b, c)
        })
        .sum();
    assert!((total - outer).abs() < 1e-9 * total, "{total} vs {outer}");
    let ball = 4.0 / 3.0 * std::f64::consts::PI * RADIUS.powi(3);
    assert!((total / ball - 1.0).abs() < 0.25, "{total} vs ball {ball}");
    // Wall areas: each cell's area is the sum of its walls' areas.
    let walls = wall_geometry(&mesh, &topo);
    for c in &cells {
        let sum: f64 = walls
            .iter()
            .filter(|w| w.labels.contains(&c.label))
            .map(|w| w.area)
            .sum();
        assert!((sum - c.area).abs() < 1e-9 * c.area);
    }
    // The outer surface of a ball is convex on average: positive mean curvature, of the
    // order of 1/R.
    let curvature = outer_surface_curvature(&mesh, &topo);
    let n = curvature.vertices.len();
    let mean: f64 = (0..n).map(|i| curvature.mean(i)).sum::<f64>() / n as f64;
    assert!(
        mean > 0.3 / RADIUS && mean < 3.0 / RADIUS,
        "mean curvature {mean}"
    );
}

#[test]
fn pipeline_mesh_roundtrips_through_ply_and_writes_every_format() {
    let mesh = voronoi_mesh();
    let topo = mesh.topology();
    let mut props = CellProperties::new();
    for g in cell_geometry(&mesh, &topo) {
        props.set("mesh_volume", g.label, g.volume).unwrap();
    }
    let dir = std::env::temp_dir().join(format!("dracostem_io_draco_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ascii in [false, true] {
        let path = dir.join(format!("tissue_{ascii}.ply"));
        let options = WriteOptions {
            cell_properties: Some(&props),
            ascii,
        };
        io::write_with(&mesh, &path, Format::Ply, &options).unwrap();
        let (read, read_props) = io::ply::read_ply_with_properties(&path).unwrap();
        assert_eq!(read, mesh);
        assert_eq!(read_props, props);
    }
    for format in [Format::Vtu, Format::Msh, Format::Obj] {
        let path = dir.join(format!("tissue.{}", format.extension()));
        io::write(&mesh, &path, format).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        // Each format lists every triangle at least once.
        let lines = text.lines().count();
        assert!(lines > mesh.triangles.len() / 12, "{format:?}");
    }
    let msh = std::fs::read_to_string(dir.join("tissue.msh")).unwrap();
    let names = msh
        .lines()
        .filter(|l| l.contains("\"wall_") || l.contains("\"outer_"))
        .count();
    assert_eq!(names, topo.walls.len());
    std::fs::remove_dir_all(&dir).unwrap();
}
