//! Tests of the remeshing: the guarantees of the module documentation checked with
//! independent computations (volumes by the divergence theorem, walls and junction lines
//! from `mesh::Topology`, crossings by the full exact check of `mesh::intersections`).

use std::collections::BTreeMap;
use std::sync::OnceLock;

use super::*;
use crate::mesh::intersections::crossing_triangle_pairs;
use crate::mesh::invariants::{check, signed_cell_volumes};
use crate::mesh::test_meshes::{icosphere, two_cubes};
use crate::quality::blocks::{Blocks, block_mesh};
use crate::quality::{Estimator, QualityOptions, compute_intrinsic};

/// The DRACO mesh of the default generated dome (about 60 cells).
pub(crate) fn draco_dome() -> &'static TissueMesh {
    static MESH: OnceLock<TissueMesh> = OnceLock::new();
    MESH.get_or_init(|| {
        use crate::analysis::{AnalysisOptions, analyze};
        use crate::draco::pipeline::{DracoInput, DracoOptions, reconstruct};
        use crate::image::synth::{SynthParams, dome_tissue};
        use crate::progress::Progress;
        let volume = dome_tissue(&SynthParams::default()).unwrap().volume;
        let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none()).unwrap();
        let input = DracoInput::new(&volume, &adjacency);
        reconstruct(input, &DracoOptions::default(), &Progress::none())
            .unwrap()
            .mesh
    })
}

fn bits(p: [f64; 3]) -> [u64; 3] {
    p.map(f64::to_bits)
}

/// Per label set, the sorted endpoint positions of the open junction lines, and the
/// number of closed ones.
type LineSignature = BTreeMap<Vec<u32>, (Vec<[[u64; 3]; 2]>, usize)>;

fn junction_lines(mesh: &TissueMesh) -> LineSignature {
    let topo = mesh.topology();
    let lines = topo.junction_lines();
    let mut out: LineSignature = BTreeMap::new();
    for i in 0..lines.len() {
        let labels = topo
            .edge_labels
            .row(lines.edges.row(i)[0] as usize)
            .to_vec();
        let vs = lines.vertices.row(i);
        let (first, last) = (vs[0], vs[vs.len() - 1]);
        let entry = out.entry(labels).or_default();
        if first == last {
            entry.1 += 1;
        } else {
            let mut ends = [first, last].map(|v| bits(mesh.vertices[v as usize]));
            ends.sort_unstable();
            entry.0.push(ends);
        }
    }
    for v in out.values_mut() {
        v.0.sort_unstable();
    }
    out
}

/// Checks every guarantee of `remesh` on `mesh` with `fixed` vertices; returns the output.
fn remesh_and_check(mesh: &TissueMesh, fixed: &[bool], l: f64) -> (TissueMesh, RemeshReport) {
    let (out, report) = remesh(mesh, fixed, &RemeshOptions::new(l)).unwrap();
    check(&out).unwrap();
    let (topo_in, topo_out) = (mesh.topology(), out.topology());
    assert_eq!(topo_in.cell_labels, topo_out.cell_labels, "same cells");
    assert_eq!(topo_in.walls, topo_out.walls, "same walls");
    assert_eq!(
        junction_lines(mesh),
        junction_lines(&out),
        "same junction lines"
    );
    // Every output vertex on a junction edge came from a junction edge: input junction
    // vertices keep at least as many labels.
    assert_eq!(report.fixed.len(), out.vertices.len());
    assert_eq!(report.input_vertex.len(), out.vertices.len());
    let skeleton = crate::stem::skeleton::Skeleton::new(mesh, &topo_in, Some(fixed));
    let mut kept = vec![false; mesh.vertices.len()];
    for (v, origin) in report.input_vertex.iter().enumerate() {
        if let Some(o) = origin {
            kept[*o as usize] = true;
            let o = *o as usize;
            let corner = skeleton.kind(o) == crate::stem::skeleton::VertexKind::Corner;
            if corner {
                assert_eq!(
                    bits(out.vertices[v]),
                    bits(mesh.vertices[o]),
                    "corner {o} moved"
                );
            }
            assert_eq!(report.fixed[v], fixed.get(o).copied().unwrap_or(false));
        }
    }
    for (o, &k) in kept.iter().enumerate() {
        let corner = skeleton.kind(o) == crate::stem::skeleton::VertexKind::Corner;
        assert!(k || !corner, "corner {o} removed");
    }
    (out, report)
}

fn volumes(mesh: &TissueMesh) -> Vec<f64> {
    signed_cell_volumes(mesh).1
}

#[test]
fn box_cells_keep_their_exact_volumes_walls_and_lines() {
    let blocks = Blocks::grid([3, 2, 2], 0.0, 2.0);
    let mesh = block_mesh(&blocks);
    let (out, report) = remesh_and_check(&mesh, &[], 0.5);
    assert!(report.splits > 0 && report.smoothing_moves > 0 && report.flips > 0);
    assert!(out.triangles.len() > 10 * mesh.triangles.len());
    for (v, w) in volumes(&mesh).iter().zip(volumes(&out)) {
        assert!((v - w).abs() <= 1e-10 * v, "box volume {v} became {w}");
    }
    assert!(crossing_triangle_pairs(&out).is_empty());
    // Flat walls stay flat: every vertex still on a block face plane (a lattice coordinate).
    for p in &out.vertices {
        let on_plane = p.iter().filter(|&&x| (x / 2.0).fract() == 0.0).count();
        assert!(on_plane >= 1, "{p:?} left the block faces");
    }
}

#[test]
fn coarsening_keeps_the_walls_and_the_box_corners() {
    // Much longer target than the mesh: collapses everywhere they are allowed.
    let mesh = crate::quality::blocks::block_mesh_subdivided(&Blocks::grid([2, 2, 1], 0.0, 3.0), 4);
    let (out, report) = remesh_and_check(&mesh, &[], 2.5);
    assert!(report.collapses > 0);
    assert!(out.triangles.len() < mesh.triangles.len());
    for (v, w) in volumes(&mesh).iter().zip(volumes(&out)) {
        assert!((v - w).abs() <= 1e-10 * v, "box volume {v} became {w}");
    }
}

#[test]
fn a_sphere_keeps_its_volume_within_a_percent() {
    // The input is the polyhedron, not the sphere: splits stay on its faces, tangential
    // moves on its tangent planes and collapses to an end keep vertices on it, so the
    // volume changes by the chords cut across its edges (dihedral 7° here). Refining keeps
    // it within 0.5 %; coarsening by 1.6 must lose the chord volume: the input already
    // lacks 0.87 % of the sphere's, edges 1.6 times longer lack about 1.6² times that,
    // so about 1.4 % goes.
    let sphere = icosphere(3.0, [0.5, 0.25, -1.0], 3, 2);
    let mean_edge = {
        let topo = sphere.topology();
        topo.edges
            .iter()
            .map(|&[a, b]| distance(sphere.vertices[a as usize], sphere.vertices[b as usize]))
            .sum::<f64>()
            / topo.edges.len() as f64
    };
    for (l, midpoint, tolerance) in [
        (0.6 * mean_edge, true, 5e-3),
        (1.6 * mean_edge, false, 2.5e-2),
        // Repeated midpoint collapses of a coarsening cut inwards: more, still small.
        (1.6 * mean_edge, true, 4e-2),
    ] {
        let options = RemeshOptions {
            collapse_to_midpoint: midpoint,
            ..RemeshOptions::new(l)
        };
        let (out, _) = remesh(&sphere, &[], &options).unwrap();
        check(&out).unwrap();
        let (v, w) = (volumes(&sphere)[0], volumes(&out)[0]);
        eprintln!("sphere volume {v} → {w} at L = {l}, midpoint collapses {midpoint}");
        assert!(
            (v - w).abs() <= tolerance * v,
            "sphere volume {v} became {w} at L = {l}"
        );
        assert!(crossing_triangle_pairs(&out).is_empty());
    }
}

#[test]
fn fixed_vertices_stay_where_they_are() {
    let sphere = icosphere(2.0, [0.0; 3], 2, 2);
    let fixed: Vec<bool> = (0..sphere.vertices.len()).map(|v| v % 5 == 0).collect();
    let (out, report) = remesh_and_check(&sphere, &fixed, 0.4);
    let mut seen = 0;
    for (v, origin) in report.input_vertex.iter().enumerate() {
        if let Some(o) = origin.filter(|&o| fixed[o as usize]) {
            assert_eq!(bits(out.vertices[v]), bits(sphere.vertices[o as usize]));
            assert!(report.fixed[v]);
            seen += 1;
        }
    }
    assert_eq!(
        seen,
        fixed.iter().filter(|&&f| f).count(),
        "no fixed vertex removed"
    );
}

#[test]
fn two_cubes_junction_square_is_remeshed_along_its_edges() {
    let mesh = two_cubes();
    let (out, _) = remesh_and_check(&mesh, &[], 0.3);
    let topo = out.topology();
    // The shared square's 4 sides of length 1 are split into about 3 junction edges each.
    assert!(
        (8..=24).contains(&topo.junction_edges.len()),
        "{}",
        topo.junction_edges.len()
    );
    for &e in &topo.junction_edges {
        assert_eq!(topo.edge_labels.row(e as usize), &[1, 2, 3]);
        let [a, b] = topo.edges[e as usize];
        // On the square's boundary: x = 1 and y or z in {0, 1}.
        for v in [a, b] {
            let p = out.vertices[v as usize];
            assert_eq!(p[0], 1.0);
            assert!(
                p[1] == 0.0 || p[1] == 1.0 || p[2] == 0.0 || p[2] == 1.0,
                "{p:?}"
            );
        }
    }
}

#[test]
fn draco_mesh_of_a_generated_tissue_meets_the_quality_targets() {
    let mesh = draco_dome();
    let l = target_edge_length(mesh, 150.0);
    let (out, report) = remesh_and_check(mesh, &[], l);
    let before = crossing_triangle_pairs(mesh).len();
    let after = crossing_triangle_pairs(&out).len();
    assert!(after <= before, "crossings {before} → {after}");
    let q = compute_intrinsic(&out, &QualityOptions::default()).unwrap();
    let per_cell = out.triangles.len() as f64 / q.cells as f64;
    let get = |e| q.get(e).unwrap();
    eprintln!(
        "generated dome: {} → {} triangles ({per_cell:.1} per cell), eccentricity {:.3}, \
         valence {:.3}, area deviation {:.3}, crossings {before} → {after}, {report:?}",
        mesh.triangles.len(),
        out.triangles.len(),
        get(Estimator::TriangleEccentricity),
        get(Estimator::VertexValence),
        get(Estimator::TriangleAreaDeviation),
    );
    assert!(
        (127.5..=172.5).contains(&per_cell),
        "{per_cell} triangles per cell"
    );
    assert!(get(Estimator::TriangleEccentricity) >= 0.9);
    assert!(get(Estimator::VertexValence) >= 0.9);
    assert!(get(Estimator::TriangleAreaDeviation) >= 0.75);
}

#[test]
fn output_is_the_same_with_one_and_two_threads() {
    let mesh = draco_dome();
    let options = RemeshOptions::new(target_edge_length(mesh, 150.0));
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| remesh(mesh, &[], &options).unwrap())
    };
    let ((one, r1), (two, r2)) = (run(1), run(2));
    assert_eq!(one, two);
    assert_eq!(r1.input_vertex, r2.input_vertex);
    assert_eq!(
        (
            r1.splits,
            r1.collapses,
            r1.flips,
            r1.smoothing_moves,
            r1.rejected
        ),
        (
            r2.splits,
            r2.collapses,
            r2.flips,
            r2.smoothing_moves,
            r2.rejected
        )
    );
}

#[test]
fn crossings_of_a_tangled_input_are_never_added() {
    let mut sphere = icosphere(2.0, [0.0; 3], 2, 2);
    for v in (0..sphere.vertices.len()).step_by(11) {
        sphere.vertices[v] = sphere.vertices[v].map(|x| -0.7 * x);
    }
    check(&sphere).unwrap();
    let before = crossing_triangle_pairs(&sphere).len();
    assert!(before > 0);
    let (out, report) = remesh(&sphere, &[], &RemeshOptions::new(0.5)).unwrap();
    check(&out).unwrap();
    let after = crossing_triangle_pairs(&out).len();
    assert!(after <= before, "crossings {before} → {after}");
    assert!(report.rejected_crossing > 0);
}

#[test]
fn invalid_input_is_an_error_not_a_panic() {
    let mesh = two_cubes();
    assert!(remesh(&mesh, &[], &RemeshOptions::new(0.0)).is_err());
    assert!(remesh(&mesh, &[], &RemeshOptions::new(f64::NAN)).is_err());
    assert!(remesh(&mesh, &[true; 3], &RemeshOptions::new(0.5)).is_err());
    let mut open = mesh.clone();
    open.triangles.pop();
    open.triangle_cells.pop();
    let err = remesh(&open, &[], &RemeshOptions::new(0.5)).unwrap_err();
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
    let empty = TissueMesh::default();
    let (out, _) = remesh(&empty, &[], &RemeshOptions::new(1.0)).unwrap();
    assert!(out.triangles.is_empty());
}

#[test]
fn target_edge_length_gives_the_requested_triangle_count() {
    // A cube of side 2 (area 24) as one cell: 24 / (√3/4 · 100) = L².
    let mesh = block_mesh(&Blocks::grid([1, 1, 1], 0.0, 2.0));
    let l = target_edge_length(&mesh, 100.0);
    assert!((l * l - 24.0 / (3f64.sqrt() / 4.0 * 100.0)).abs() < 1e-12);
    assert_eq!(target_edge_length(&TissueMesh::default(), 100.0), 0.0);
}
