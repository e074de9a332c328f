//! Known-answer tests of the estimators on exact block tissues.

use super::testmesh::{Blocks, block_image, block_mesh, image_cells, lattice_corners};
use super::voxelize::voxelize;
use super::*;
use crate::analysis::Corner;

const EPS: f64 = 1e-12;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// 3×3×3 cubes of 2 µm whose walls sit at 1.75 + 2i µm, between the centres of 0.5 µm
/// voxels (4×4×4 voxels per cube), in a 19³ image.
fn cube_grid() -> (Blocks, TissueMesh, LabelVolume) {
    let blocks = Blocks::grid([3, 3, 3], 1.75, 2.0);
    let mesh = block_mesh(&blocks);
    let image = block_image(&blocks, [19, 19, 19], 0.5);
    (blocks, mesh, image)
}

#[test]
fn cube_grid_intrinsic_estimators_match_the_analytic_values() {
    let (_, mesh, _) = cube_grid();
    // 108 faces (36 per axis), 4 triangles each.
    assert_eq!(mesh.triangles.len(), 432);
    let q = compute_intrinsic(&mesh, &QualityOptions::default()).unwrap();
    assert_eq!(q.cells, 27);
    assert!(close(q.get(Estimator::CellConvexity).unwrap(), 1.0));
    let per_cell = q.cell_values(Estimator::CellConvexity).unwrap();
    assert_eq!(per_cell.labels, (2..29).collect::<Vec<u32>>());
    assert!(per_cell.values.iter().all(|&v| close(v, 1.0)));
    // Every valid corner is a clique: 8 inner points in 8 cells, 24 surface points in 4.
    assert_eq!(q.get(Estimator::CellCliques), Some(0.0));
    // Surface corners: 4 cells at 90°, each penalised 1 − e^{−(10/20)²}.
    assert!(close(
        q.get(Estimator::EpidermisCellAngle).unwrap(),
        (-0.25f64).exp()
    ));
    // All triangles equal.
    assert!(close(q.get(Estimator::TriangleAreaDeviation).unwrap(), 1.0));
    // Right isosceles triangles: sines 1 + √2.
    let ecc = 1.0 - 2.0 * (1.0 + 2f64.sqrt()) / (3.0 * 3f64.sqrt());
    assert!(close(
        q.get(Estimator::TriangleEccentricity).unwrap(),
        1.0 - 2.0 * ecc
    ));
    // Target-6 vertices: 108 face centres of valence 4 and 8 tissue corners of valence 6.
    assert!(close(
        q.get(Estimator::VertexValence).unwrap(),
        1.0 - (108.0 * 2.0 / 116.0) / 6.0
    ));
    // 24 triangles per cell.
    assert_eq!(q.get(Estimator::MeshComplexity), Some(1.0));
    let low_target = QualityOptions {
        complexity_target: 12.0,
        ..QualityOptions::default()
    };
    let q12 = compute_intrinsic(&mesh, &low_target).unwrap();
    assert!(close(q12.get(Estimator::MeshComplexity).unwrap(), 0.5));
    assert!(q.get(Estimator::ImageAccuracy).is_none());
    assert!(!q.complete());
}

#[test]
fn cube_grid_image_estimators_match_the_analytic_values() {
    let (blocks, mesh, image) = cube_grid();
    let cells = image_cells(&image);
    assert_eq!(cells.len(), 27);
    assert!(cells.iter().all(|c| c.voxel_count == 64));
    let corners = lattice_corners(&blocks, [0.6, 0.0, 0.0]);
    let reference = ImageReference {
        cells: &cells,
        corners: &corners,
    };
    let q = compute_with_reference(&mesh, &image, reference, &QualityOptions::default()).unwrap();
    assert!(q.complete());
    assert_eq!(q.get(Estimator::ImageAccuracy), Some(1.0));
    assert_eq!(q.overlap_voxels, 0);
    assert!(
        q.cell_values(Estimator::ImageAccuracy)
            .unwrap()
            .values
            .iter()
            .all(|&v| v == 1.0)
    );
    assert!(close(q.get(Estimator::CellVolumeError).unwrap(), 1.0));
    // Each image corner sits 0.6 µm from its lattice point (others are ≥ 1.4 µm away;
    // the 8-cube inner points are no corner in either).
    assert!(close(
        q.get(Estimator::VertexDistance).unwrap(),
        3f64.sqrt() / 4.0 / 0.6
    ));
    assert!(close(q.get(Estimator::Cell2Adjacency).unwrap(), 1.0));
    assert!(close(q.get(Estimator::Cell4Adjacency).unwrap(), 1.0));
    let ten: Vec<f64> = Estimator::TEN.iter().map(|e| q.get(*e).unwrap()).collect();
    assert!(close(q.mean, ten.iter().sum::<f64>() / 10.0));
    assert_eq!(q.min, 0.0); // the cliques
}

#[test]
fn adjacency_jaccards_count_missing_pairs_and_tuples() {
    let (blocks, mesh, image) = cube_grid();
    let cells = image_cells(&image);
    let all = lattice_corners(&blocks, [0.0; 3]);
    // Mesh corners: the 24 surface lattice points (4 cubes + exterior), 5 tuples each
    // (the 8-cube inner points are no corner by the reference rules).
    assert_eq!(all.len(), 120);
    // The image misses the corner at lattice point (1, 1, 0) (z = 0 face).
    let missing = [3.75, 3.75, 1.75];
    let kept: Vec<Corner> = all
        .iter()
        .filter(|c| c.position != missing)
        .cloned()
        .collect();
    assert_eq!(kept.len(), 115);
    let reference = ImageReference {
        cells: &cells,
        corners: &kept,
    };
    let q = compute_with_reference(&mesh, &image, reference, &QualityOptions::default()).unwrap();
    // Mesh pairs: 48 face-adjacent surface cube pairs, 48 in-face diagonals (one pair
    // per diagonal, each at one lattice point), 26 exterior pairs = 122. The missing
    // point alone holds 2 diagonals.
    assert!(close(
        q.get(Estimator::Cell2Adjacency).unwrap(),
        120.0 / 122.0
    ));
    assert!(close(
        q.get(Estimator::Cell4Adjacency).unwrap(),
        115.0 / 120.0
    ));
    // Exact corners: vertex distance 0 → 1.
    assert_eq!(q.get(Estimator::VertexDistance), Some(1.0));
}

#[test]
fn eroded_image_cell_lowers_accuracy_and_volume_score_analytically() {
    let (blocks, mesh, mut image) = cube_grid();
    // Give the first x-layer of voxels of cube 2 (voxel i = 4) to the background:
    // cube 2 keeps 48 of its 64 voxels.
    let shape = image.shape();
    let mut data: Vec<u32> = (0..image.len()).map(|i| image.data().get(i)).collect();
    for k in 0..shape[2] {
        for j in 0..shape[1] {
            let idx = 4 + shape[0] * (j + shape[1] * k);
            if data[idx] == 2 {
                data[idx] = 1;
            }
        }
    }
    image = LabelVolume::new(shape, [0.5; 3], 1, crate::image::LabelData::U32(data)).unwrap();
    let cells = image_cells(&image);
    let corners = lattice_corners(&blocks, [0.0; 3]);
    let reference = ImageReference {
        cells: &cells,
        corners: &corners,
    };
    let q = compute_with_reference(&mesh, &image, reference, &QualityOptions::default()).unwrap();
    let dice = 2.0 * (26.0 * 64.0 + 48.0) / (27.0 * 64.0 + 26.0 * 64.0 + 48.0);
    assert!(close(q.get(Estimator::ImageAccuracy).unwrap(), dice));
    let acc = q.cell_values(Estimator::ImageAccuracy).unwrap();
    assert!(close(acc.values[0], 2.0 * 48.0 / (48.0 + 64.0)));
    // Mesh volume 8 µm³ against 6 µm³.
    let vol = q.cell_values(Estimator::CellVolumeError).unwrap();
    assert!(close(vol.values[0], 1.0 - 2.0 / 6.0));
    assert!(close(
        q.get(Estimator::CellVolumeError).unwrap(),
        1.0 - (2.0 / 6.0) / 27.0
    ));
}

#[test]
fn l_shaped_cell_has_the_analytic_convexity() {
    // Blocks (0,0), (1,0), (0,1) of one label in a 2×2×1 grid; the fourth is exterior.
    let blocks = Blocks {
        dims: [2, 2, 1],
        labels: vec![5, 5, 5, 1],
        edges: [vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 2.0], vec![0.0, 1.0]],
        exterior: 1,
    };
    let mesh = block_mesh(&blocks);
    let q = compute_intrinsic(&mesh, &QualityOptions::default()).unwrap();
    assert_eq!(q.cells, 1);
    // V = 3, hull = 4 − 1/2.
    let per_cell = q.cell_values(Estimator::CellConvexity).unwrap();
    assert_eq!(per_cell.labels, vec![5]);
    assert!(close(per_cell.values[0], 3.0 / 3.5));
    assert!(close(
        q.get(Estimator::CellConvexity).unwrap(),
        1.0 - 0.5 / 3.0
    ));
    // No corner with 3 or more cells: nothing to penalise.
    assert_eq!(q.get(Estimator::CellCliques), Some(1.0));
    assert_eq!(q.get(Estimator::EpidermisCellAngle), Some(1.0));
}

#[test]
fn brick_wall_junctions_are_regular_corners_not_cliques() {
    // Two cubes below, one 2×1×1 cell above: the T-junctions are 3-cell surface corners.
    let blocks = Blocks {
        dims: [2, 1, 2],
        labels: vec![2, 3, 4, 4],
        edges: [vec![0.0, 1.0, 2.0], vec![0.0, 1.0], vec![0.0, 1.0, 2.0]],
        exterior: 1,
    };
    let mesh = block_mesh(&blocks);
    let q = compute_intrinsic(&mesh, &QualityOptions::default()).unwrap();
    // Valid corners: (1, 0, 1) and (1, 1, 1), each in 3 cells, epidermal.
    assert_eq!(q.get(Estimator::CellCliques), Some(1.0));
    // Angles 90°, 90°, 180°: all penalised by 1 − e^{−1/4}.
    assert!(close(
        q.get(Estimator::EpidermisCellAngle).unwrap(),
        (-0.25f64).exp()
    ));
    let per_cell = q.cell_values(Estimator::EpidermisCellAngle).unwrap();
    assert_eq!(per_cell.labels, vec![2, 3, 4]);
}

#[test]
fn elongated_box_area_deviation_is_analytic() {
    // One 1×1×2 box: 8 triangles of 1/4 and 16 of 1/2 → σ/μ = √8/10 → 1 − 0.2.
    let blocks = Blocks {
        dims: [1, 1, 1],
        labels: vec![7],
        edges: [vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0, 2.0]],
        exterior: 1,
    };
    let q = compute_intrinsic(&block_mesh(&blocks), &QualityOptions::default()).unwrap();
    assert!(close(q.get(Estimator::TriangleAreaDeviation).unwrap(), 0.8));
    // Cell volume by the divergence theorem.
    let topo = topology::MeshTopology::new(&block_mesh(&blocks)).unwrap();
    let v = shape::cell_volumes(&block_mesh(&blocks), &topo);
    assert!((v[0] - 2.0).abs() < EPS);
}

#[test]
fn invalid_meshes_are_rejected() {
    let (_, mut mesh, image) = cube_grid();
    let mut bad = mesh.clone();
    bad.triangles[0][1] = 1_000_000;
    assert_eq!(
        compute_intrinsic(&bad, &QualityOptions::default())
            .unwrap_err()
            .kind,
        crate::ErrorKind::InvalidArgument
    );
    let mut bad = mesh.clone();
    bad.triangle_cells.pop();
    assert!(compute_intrinsic(&bad, &QualityOptions::default()).is_err());
    let mut bad = mesh.clone();
    bad.vertices[0][0] = f64::NAN;
    assert!(compute_intrinsic(&bad, &QualityOptions::default()).is_err());
    mesh.exterior = 0;
    let cells = image_cells(&image);
    let reference = ImageReference {
        cells: &cells,
        corners: &[],
    };
    assert!(compute_with_reference(&mesh, &image, reference, &QualityOptions::default()).is_err());
    assert!(compute_intrinsic(&TissueMesh::default(), &QualityOptions::default()).is_err());
}

/// A closed octahedron |x−c| + |y−c| + |z−c| ≤ r as one cell.
fn octahedron(c: [f64; 3], r: f64) -> TissueMesh {
    let mut vertices = Vec::new();
    for a in 0..3 {
        for s in [1.0, -1.0] {
            let mut p = c;
            p[a] += s * r;
            vertices.push(p);
        }
    }
    // Vertices: 0 +x, 1 −x, 2 +y, 3 −y, 4 +z, 5 −z. Outward faces.
    let mut triangles = Vec::new();
    for &x in &[0u32, 1] {
        for &y in &[2u32, 3] {
            for &z in &[4u32, 5] {
                let positive = (x == 0) ^ (y == 3) ^ (z == 5);
                triangles.push(if positive { [x, y, z] } else { [x, z, y] });
            }
        }
    }
    TissueMesh {
        vertices,
        triangle_cells: vec![[9, 1]; 8],
        triangles,
        exterior: 1,
    }
}

#[test]
fn octahedron_on_voxel_centres_voxelizes_with_exact_tie_breaking() {
    // Centre and vertices on voxel centres: rays run through vertices and edges, and many
    // centres lie on faces. Inside = Σ|q − c| < r, or = r with q_x < c_x (the +x
    // perturbation of the centres).
    let (c, r) = ([8.0, 8.0, 8.0], 6.0);
    let mesh = octahedron(c, r);
    let vox = voxelize(&mesh, [17, 17, 17], [1.0; 3]).unwrap();
    let mut expected = 0u64;
    for k in 0..17 {
        for j in 0..17 {
            for i in 0..17 {
                let d = (i as f64 - c[0]).abs() + (j as f64 - c[1]).abs() + (k as f64 - c[2]).abs();
                if d < r || (d == r && (i as f64) < c[0]) {
                    expected += 1;
                }
            }
        }
    }
    assert_eq!(vox.label_counts(), vec![(9, expected)]);
    assert_eq!(vox.overlap_voxels, 0);
    // Oriented the other way round the winding is −1: still inside.
    let mut flipped = mesh.clone();
    flipped.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    assert_eq!(
        voxelize(&flipped, [17, 17, 17], [1.0; 3])
            .unwrap()
            .label_counts(),
        vec![(9, expected)]
    );
}

#[test]
fn octahedron_off_grid_matches_the_brute_force_count() {
    let (c, r) = ([7.3, 6.9, 8.15], 5.55);
    let vs = [0.5, 0.7, 0.6];
    let mesh = octahedron(c, r);
    let shape = [31, 23, 29];
    let vox = voxelize(&mesh, shape, vs).unwrap();
    let labels = vox.to_labels(1);
    let mut expected = 0u64;
    for k in 0..shape[2] {
        for j in 0..shape[1] {
            for i in 0..shape[0] {
                let p = [i as f64 * vs[0], j as f64 * vs[1], k as f64 * vs[2]];
                let d: f64 = (0..3).map(|a| (p[a] - c[a]).abs()).sum();
                let inside = d < r;
                assert_eq!(
                    labels[i + shape[0] * (j + shape[1] * k)] == 9,
                    inside,
                    "{i} {j} {k}"
                );
                expected += inside as u64;
            }
        }
    }
    assert_eq!(vox.label_counts(), vec![(9, expected)]);
}

#[test]
fn boxes_sharing_a_wall_on_voxel_centres_split_it_without_overlap() {
    // Two 4-voxel boxes whose walls all sit on voxel centres: half-open counts, 4³ each.
    let blocks = Blocks::grid([2, 1, 1], 2.0, 4.0);
    let mesh = block_mesh(&blocks);
    let vox = voxelize(&mesh, [14, 10, 10], [1.0; 3]).unwrap();
    assert_eq!(vox.label_counts(), vec![(2, 64), (3, 64)]);
    assert_eq!(vox.overlap_voxels, 0);
    // The part outside the grid is dropped: a grid ending at x = 7 keeps 5 x-layers.
    let clipped = voxelize(&mesh, [7, 10, 10], [1.0; 3]).unwrap();
    assert_eq!(clipped.label_counts(), vec![(2, 64), (3, 16)]);
}

#[test]
fn overlapping_cells_go_to_the_lowest_label_and_are_counted() {
    let mut a = octahedron([8.0, 8.0, 8.0], 4.0);
    let b = octahedron([9.5, 8.0, 8.0], 4.0);
    let offset = a.vertices.len() as u32;
    a.vertices.extend(b.vertices);
    a.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + offset)));
    a.triangle_cells.extend(std::iter::repeat_n([4, 1], 8));
    // Relabel the first to 6 so the second (4) is the lower label.
    a.triangle_cells[..8].iter_mut().for_each(|c| c[0] = 6);
    let vox = voxelize(&a, [20, 17, 17], [1.0; 3]).unwrap();
    let single = |c: [f64; 3]| voxelize(&octahedron(c, 4.0), [20, 17, 17], [1.0; 3]).unwrap();
    let n6 = single([8.0, 8.0, 8.0]).label_counts()[0].1;
    let n4 = single([9.5, 8.0, 8.0]).label_counts()[0].1;
    let counts = vox.label_counts();
    assert_eq!(counts[0], (4, n4));
    assert_eq!(counts[1].0, 6);
    assert_eq!(counts[1].1 + vox.overlap_voxels, n6);
    assert!(vox.overlap_voxels > 0);
}
