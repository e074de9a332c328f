//! Tests of the optimization: single moves, the reference octahedron, the 12-cell sphere,
//! energy decrease and determinism.

use super::moves::{self, EnergyContext, MoveKind, total_volume};
use super::tetmesh::{TetMesh, sorted4};
use super::*;
use crate::geometry::vec::Vec3;

fn test_options() -> OptimizeOptions {
    OptimizeOptions {
        check_invariants: true,
        ..OptimizeOptions::default()
    }
}

fn context_parts(mesh: &TetMesh) -> (Vec<Vec3>, Vec<moves::RingTriangulations>) {
    let normals = mesh.vertex_normals();
    let triangulations = (0..=7).map(moves::polygon_triangulations).collect();
    (normals, triangulations)
}

fn apply(mesh: &mut TetMesh, m: &moves::Move) {
    assert!(moves::still_valid(mesh, m));
    for &(id, _) in &m.old {
        mesh.remove_tet(id);
    }
    for &t in &m.new {
        mesh.add_tet(t).unwrap();
    }
    mesh.check().unwrap();
    let positions = &mesh.positions[..mesh.ext as usize];
    crate::complex::check_tetrahedra(&mesh.inner_tets(), positions).unwrap();
}

#[test]
fn triangulation_counts_are_catalan() {
    let counts: Vec<usize> = (3..=8)
        .map(|n| moves::polygon_triangulations(n).len())
        .collect();
    assert_eq!(counts, vec![1, 2, 5, 14, 42, 132]);
}

#[test]
fn two_three_flip_and_back_preserve_validity_and_volume() {
    // Triangle (0,1,2) in the plane z = 0, apexes 3 (above) and 4 (below).
    let positions = vec![
        [0.0, 0.0, 0.0],
        [4.0, 0.0, 0.0],
        [0.0, 4.0, 0.0],
        [1.0, 1.0, 3.0],
        [1.2, 0.9, -2.5],
    ];
    let inner = vec![[0, 1, 2, 3], [0, 1, 2, 4]];
    let mut mesh = TetMesh::with_exterior(&positions, &inner).unwrap();
    mesh.check().unwrap();
    let volume = total_volume(&positions, &inner);
    let corners = FxSet::default();
    let options = OptimizeOptions::default();
    let (normals, triangulations) = context_parts(&mesh);
    let ctx = EnergyContext {
        corners: &corners,
        options: &options,
        normals: &normals,
        triangulations: &triangulations,
        pairs: &FxMap::default(),
    };
    let flip =
        moves::evaluate_triangle_flip(&mesh, &ctx, [0, 1, 2], &mut Vec::new()).expect("flippable");
    assert_eq!(flip.new.len(), 3);
    apply(&mut mesh, &flip);
    let after = mesh.inner_tets();
    assert_eq!(after, vec![[0, 1, 3, 4], [0, 2, 3, 4], [1, 2, 3, 4]]);
    assert!((total_volume(&positions, &after) - volume).abs() < 1e-9 * volume);
    // The inverse 3→2: removing edge (3, 4) restores the two tetrahedra.
    let (normals, _) = context_parts(&mesh);
    let ctx = EnergyContext {
        normals: &normals,
        ..ctx
    };
    let removal =
        moves::evaluate_edge_removal(&mesh, &ctx, [3, 4], &mut Vec::new()).expect("removable");
    assert_eq!(removal.kind, MoveKind::EdgeRemoval([3, 4]));
    apply(&mut mesh, &removal);
    assert_eq!(mesh.inner_tets(), inner);
}

#[test]
fn non_convex_configuration_is_not_flippable() {
    // Segment 3–4 passes outside triangle (0,1,2): the 2→3 flip would overlap.
    let positions = vec![
        [0.0, 0.0, 0.0],
        [4.0, 0.0, 0.0],
        [0.0, 4.0, 0.0],
        [5.0, 5.0, 3.0],
        [5.0, 5.0, -3.0],
    ];
    let inner = vec![[0, 1, 2, 3], [0, 1, 2, 4]];
    let mesh = TetMesh::with_exterior(&positions, &inner).unwrap();
    let corners = FxSet::default();
    let options = OptimizeOptions::default();
    let (normals, triangulations) = context_parts(&mesh);
    let ctx = EnergyContext {
        corners: &corners,
        options: &options,
        normals: &normals,
        triangulations: &triangulations,
        pairs: &FxMap::default(),
    };
    assert!(moves::evaluate_triangle_flip(&mesh, &ctx, [0, 1, 2], &mut Vec::new()).is_none());
}

#[test]
fn edge_removal_of_a_ring_of_five_preserves_volume() {
    // Edge (0, 1) along z with a pentagonal ring around it: 5 → 6 tetrahedra.
    let mut positions = vec![[0.0, 0.0, -3.0], [0.1, 0.05, 3.0]];
    for k in 0..5 {
        let a = std::f64::consts::TAU * k as f64 / 5.0;
        positions.push([4.0 * a.cos(), 4.0 * a.sin(), 0.3 * (k as f64 - 2.0)]);
    }
    let inner: Vec<[u32; 4]> = (0..5u32)
        .map(|k| sorted4([0, 1, 2 + k, 2 + (k + 1) % 5]))
        .collect();
    let volume = total_volume(&positions, &inner);
    let mut mesh = TetMesh::with_exterior(&positions, &inner).unwrap();
    mesh.check().unwrap();
    let corners = FxSet::default();
    let options = OptimizeOptions::default();
    let (normals, triangulations) = context_parts(&mesh);
    let ctx = EnergyContext {
        corners: &corners,
        options: &options,
        normals: &normals,
        triangulations: &triangulations,
        pairs: &FxMap::default(),
    };
    let m = moves::evaluate_edge_removal(&mesh, &ctx, [0, 1], &mut Vec::new()).expect("removable");
    assert_eq!(m.new.len(), 6);
    assert_eq!(m.created_edges.len(), 2);
    apply(&mut mesh, &m);
    let after = mesh.inner_tets();
    assert_eq!(after.len(), 6);
    assert!(!mesh.has_edge(0, 1));
    assert!((total_volume(&positions, &after) - volume).abs() < 1e-9 * volume);
}

fn octahedron() -> (AdjacencyComplex, Vec<[u32; 4]>) {
    // Reference test (DS test/test_tetrahedrization.py): labels 2..7, the 4 tetrahedra
    // around edge (2, 4) must become the 4 tetrahedra around edge (3, 5).
    let mut rng = Rng::new(11);
    let base = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let positions: Vec<Vec3> = base
        .iter()
        .map(|p| p.map(|x: f64| x + 0.1 * rng.next_f64()))
        .collect();
    let index = |label: u32| label - 2;
    let tets = [[2, 3, 4, 6], [2, 4, 5, 6], [2, 3, 4, 7], [2, 4, 5, 7]];
    let complex = AdjacencyComplex {
        labels: (2..8).collect(),
        positions,
        tetrahedra: tets.iter().map(|t| sorted4(t.map(index))).collect(),
    };
    let targets = vec![
        [2, 3, 5, 6],
        [3, 4, 5, 6],
        [2, 3, 5, 7],
        [3, 4, 5, 7],
        [1, 2, 3, 6],
        [1, 3, 4, 6],
        [1, 4, 5, 6],
        [1, 2, 5, 6],
        [1, 2, 3, 7],
        [1, 3, 4, 7],
        [1, 4, 5, 7],
        [1, 2, 5, 7],
    ];
    (complex, targets)
}

/// Label pairs of 4-tuples.
fn pairs_of(tuples: &[[u32; 4]]) -> Vec<[u32; 2]> {
    let mut out: Vec<[u32; 2]> = tuples
        .iter()
        .flat_map(|t| tetmesh::edges(sorted4(*t)))
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

#[test]
fn pair_term_alone_picks_the_diagonal_of_the_image_pairs() {
    // No corner target: only the image pairs tell the diagonal (3, 5) from (2, 4).
    let (complex, targets) = octahedron();
    let options = OptimizeOptions {
        initial_temperature: 0.1,
        lambda: 0.9,
        minimal_temperature: 0.09,
        cycles: 1,
        ..test_options()
    };
    let labels = |c: &AdjacencyComplex| -> Vec<[u32; 4]> {
        let mut l: Vec<[u32; 4]> = c
            .tetrahedra
            .iter()
            .map(|t| sorted4(t.map(|v| c.labels[v as usize])))
            .collect();
        l.sort_unstable();
        l
    };
    let run = |pairs: &[[u32; 2]], options: &OptimizeOptions| {
        let targets = PairTargets {
            adjacent: pairs.to_vec(),
            neutral: Vec::new(),
        };
        optimize_with_targets(&complex, &[], &targets, 1, options, &Progress::none())
            .unwrap()
            .0
    };
    let flipped = run(&pairs_of(&targets), &options);
    assert_eq!(
        labels(&flipped),
        vec![[2, 3, 5, 6], [2, 3, 5, 7], [3, 4, 5, 6], [3, 4, 5, 7]]
    );
    let mut start_tuples: Vec<[u32; 4]> = labels(&complex);
    start_tuples.extend(targets.iter().filter(|t| t[0] == 1));
    let kept = run(&pairs_of(&start_tuples), &options);
    assert_eq!(labels(&kept), labels(&complex));
}

#[test]
fn reference_octahedron_flips_to_the_target_tetrahedra() {
    let (complex, targets) = octahedron();
    let options = OptimizeOptions {
        omega_image: 1.0,
        initial_temperature: 0.1,
        lambda: 0.9,
        minimal_temperature: 0.09,
        cycles: 1,
        ..test_options()
    };
    let (result, report) =
        optimize_with_corners(&complex, &targets, 1, &options, &Progress::none()).unwrap();
    let labels: Vec<[u32; 4]> = result
        .tetrahedra
        .iter()
        .map(|t| sorted4(t.map(|v| result.labels[v as usize])))
        .collect();
    assert_eq!(
        labels,
        vec![[2, 3, 5, 6], [2, 3, 5, 7], [3, 4, 5, 6], [3, 4, 5, 7]]
    );
    assert_eq!(report.matched_corners, (8, 12));
    assert_eq!(report.corners, 12);
}

/// The 12 vertices of an icosahedron of radius `r` (slightly perturbed) and its 20 faces.
fn icosahedron(r: f64, rng: &mut Rng) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut points = Vec::new();
    for &(a, b) in &[(1.0, phi), (-1.0, phi), (1.0, -phi), (-1.0, -phi)] {
        points.push([0.0, a, b]);
        points.push([a, b, 0.0]);
        points.push([b, 0.0, a]);
    }
    let scale = r / (1.0 + phi * phi).sqrt();
    let points: Vec<Vec3> = points
        .iter()
        .map(|p| p.map(|x| x * scale + 0.2 * (rng.next_f64() - 0.5)))
        .collect();
    // Faces: triples of mutually nearest (edge length 2·scale) vertices.
    let edge = 2.0 * scale;
    let close = |i: usize, j: usize| {
        (crate::geometry::vec::distance(points[i], points[j]) - edge).abs() < 0.2 * edge
    };
    let mut faces = Vec::new();
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if close(i, j) && close(j, k) && close(i, k) {
                    faces.push([i as u32, j as u32, k as u32]);
                }
            }
        }
    }
    (points, faces)
}

#[test]
fn twelve_cell_sphere_recovers_twelve_neighbours_of_the_centre() {
    let mut rng = Rng::new(5);
    let (mut points, faces) = icosahedron(10.0, &mut rng);
    assert_eq!(faces.len(), 20);
    // Vertex 12 = the centre cell (label 2); sphere cells get labels 3..14.
    points.push([0.1, -0.05, 0.08]);
    let centre = 12u32;
    let correct: Vec<[u32; 4]> = faces
        .iter()
        .map(|f| sorted4([f[0], f[1], f[2], centre]))
        .collect();
    let labels: Vec<u32> = (0..12).map(|i| i + 3).chain([2]).collect();
    let to_labels = |t: [u32; 4]| {
        let mut l = t.map(|v| labels[v as usize]);
        l.sort_unstable();
        l
    };
    // Image corners: (centre, face) inside, (background, face) outside.
    let mut corners: Vec<[u32; 4]> = correct.iter().map(|&t| to_labels(t)).collect();
    corners.extend(faces.iter().map(|f| {
        let mut c = [
            1,
            labels[f[0] as usize],
            labels[f[1] as usize],
            labels[f[2] as usize],
        ];
        c.sort_unstable();
        c
    }));
    // Perturbed start: cell 0 detached from the centre by removing edge (0, centre).
    let mut mesh = TetMesh::with_exterior(&points, &correct).unwrap();
    let no_corners = FxSet::default();
    let options = test_options();
    let (normals, triangulations) = context_parts(&mesh);
    let ctx = EnergyContext {
        corners: &no_corners,
        options: &options,
        normals: &normals,
        triangulations: &triangulations,
        pairs: &FxMap::default(),
    };
    let detach =
        moves::evaluate_edge_removal(&mesh, &ctx, [0, centre], &mut Vec::new()).expect("removable");
    apply(&mut mesh, &detach);
    let start = AdjacencyComplex {
        labels: labels.clone(),
        positions: points.clone(),
        tetrahedra: mesh.inner_tets(),
    };
    let neighbours_of_centre = |c: &AdjacencyComplex| {
        clean::tetrahedra_edges(&c.tetrahedra)
            .into_iter()
            .filter(|e| e.contains(&centre))
            .count()
    };
    assert_eq!(neighbours_of_centre(&start), 11);
    let options = OptimizeOptions {
        cycles: 2,
        ..test_options()
    };
    let (result, report) =
        optimize_with_corners(&start, &corners, 1, &options, &Progress::none()).unwrap();
    assert_eq!(neighbours_of_centre(&result), 12);
    assert_eq!(report.matched_corners.1, 40, "{report:?}");
    assert_eq!(result.tetrahedra, correct);
}

/// A jittered 4×4×4 grid of cells triangulated with the Kuhn (Freudenthal) scheme.
fn kuhn_grid(n: u32, jitter: f64, seed: u64) -> AdjacencyComplex {
    let mut rng = Rng::new(seed);
    let id = |x: u32, y: u32, z: u32| x + n * (y + n * z);
    let mut positions = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                positions.push([
                    10.0 * x as f64 + jitter * (rng.next_f64() - 0.5),
                    10.0 * y as f64 + jitter * (rng.next_f64() - 0.5),
                    10.0 * z as f64 + jitter * (rng.next_f64() - 0.5),
                ]);
            }
        }
    }
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tetrahedra = Vec::new();
    for z in 0..n - 1 {
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                for p in perms {
                    let mut c = [x, y, z];
                    let mut t = [id(c[0], c[1], c[2]); 4];
                    for (k, axis) in p.iter().enumerate() {
                        c[*axis] += 1;
                        t[k + 1] = id(c[0], c[1], c[2]);
                    }
                    tetrahedra.push(sorted4(t));
                }
            }
        }
    }
    tetrahedra.sort_unstable();
    AdjacencyComplex {
        labels: (0..n * n * n).map(|i| i + 2).collect(),
        positions,
        tetrahedra,
    }
}

/// Image corners of a complex: its tetrahedra and its exterior tetrahedra, as labels.
fn corners_of(c: &AdjacencyComplex) -> Vec<[u32; 4]> {
    let mesh = TetMesh::with_exterior(&c.positions, &c.tetrahedra).unwrap();
    mesh.all_tets()
        .into_iter()
        .map(|t| {
            let mut l = t.map(|v| {
                if v == mesh.ext {
                    1
                } else {
                    c.labels[v as usize]
                }
            });
            l.sort_unstable();
            l
        })
        .collect()
}

/// ω_image·(−matched) + ω_adjacency·Σ(n − t)² over the closed complex.
fn global_energy(c: &AdjacencyComplex, corners: &[[u32; 4]], o: &OptimizeOptions) -> f64 {
    let mesh = TetMesh::with_exterior(&c.positions, &c.tetrahedra).unwrap();
    let keys = corner_keys(c, corners, 1, mesh.ext);
    let prior: f64 = (0..mesh.ext)
        .map(|v| {
            let t = if mesh.is_epidermal(v) {
                o.epidermis_neighborhood
            } else {
                o.inner_neighborhood
            };
            (f64::from(mesh.neighbor_count(v)) - t).powi(2)
        })
        .sum();
    -o.omega_image * matched(&mesh, &keys) as f64 + o.omega_adjacency * prior
}

/// A perturbed start: the grid scrambled by annealing without the image term.
fn scrambled_grid() -> (AdjacencyComplex, Vec<[u32; 4]>) {
    scrambled(4, 3)
}

/// A jittered `n`×`n`×`n` grid (jitter seed `seed`) scrambled by annealing without the
/// image term, and its corners.
fn scrambled(n: u32, seed: u64) -> (AdjacencyComplex, Vec<[u32; 4]>) {
    let truth = kuhn_grid(n, 3.0, seed);
    let corners = corners_of(&truth);
    let scramble = OptimizeOptions {
        omega_image: 0.0,
        omega_geometry: 0.1,
        omega_adjacency: 0.3,
        initial_temperature: 4.0,
        minimal_temperature: 2.0,
        cycles: 1,
        min_cell_neighbors: 0,
        seed: 99,
        ..test_options()
    };
    let (start, _) = optimize_with_corners(&truth, &[], 1, &scramble, &Progress::none()).unwrap();
    (start, corners)
}

/// The annealing's ΔE is ω_image·ΔI + ω_adjacency·ΔA + ω_geometry·ΔG, where ΔI and ΔA are
/// exact changes of [`global_energy`]'s two terms but ΔG compares only the tetrahedra of
/// the move (their mean longest edge and largest eccentricity) and is no difference of a
/// global function. With ω_geometry = 0 the energy the annealing minimises is exactly
/// [`global_energy`], which this test checks.
#[test]
fn energy_decreases_on_a_perturbed_complex() {
    let (start, corners) = scrambled_grid();
    let options = OptimizeOptions {
        min_cell_neighbors: 0,
        omega_geometry: 0.0,
        ..test_options()
    };
    let before = global_energy(&start, &corners, &options);
    let (result, report) =
        optimize_with_corners(&start, &corners, 1, &options, &Progress::none()).unwrap();
    let after = global_energy(&result, &corners, &options);
    assert!(report.matched_corners.0 < report.corners, "{report:?}");
    assert!(
        report.matched_corners.1 > report.matched_corners.0,
        "{report:?}"
    );
    assert!(after < before, "energy {before} -> {after}");
}

#[test]
fn same_seed_same_result_at_any_thread_count() {
    let (start, corners) = scrambled_grid();
    let options = OptimizeOptions {
        seed: 7,
        ..test_options()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| optimize_with_corners(&start, &corners, 1, &options, &Progress::none()))
            .unwrap()
    };
    let (one, report_one) = run(1);
    let (two, report_two) = run(2);
    assert_eq!(one, two);
    assert_eq!(report_one, report_two);
    let (again, _) = run(2);
    assert_eq!(one, again);
}

#[test]
fn bad_options_and_inputs_are_errors() {
    let (complex, targets) = octahedron();
    let bad = OptimizeOptions {
        lambda: 1.5,
        ..OptimizeOptions::default()
    };
    let err = optimize_with_corners(&complex, &targets, 1, &bad, &Progress::none()).unwrap_err();
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
    let mut broken = complex.clone();
    broken.labels.pop();
    let err = optimize_with_corners(
        &broken,
        &targets,
        1,
        &OptimizeOptions::default(),
        &Progress::none(),
    )
    .unwrap_err();
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
    let mut out_of_range = complex;
    out_of_range.tetrahedra.push([2, 3, 4, 9]);
    let err = optimize_with_corners(
        &out_of_range,
        &targets,
        1,
        &OptimizeOptions::default(),
        &Progress::none(),
    )
    .unwrap_err();
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
}

/// The kept evaluations and validities are those a fresh evaluation gives: the cached
/// optimization checks each against a fresh one (an error otherwise) and equals the one
/// evaluating every candidate at every pass, with and without the pair term's targets.
#[test]
fn kept_evaluations_equal_fresh_ones() {
    for (n, seed) in [(4, 3), (6, 11), (7, 12)] {
        let (start, corners) = scrambled(n, seed);
        let pairs = PairTargets {
            adjacent: pairs_of(&corners[..corners.len() / 2]),
            neutral: vec![[1, 2], [1, 3]],
        };
        for targets in [PairTargets::default(), pairs] {
            let options = OptimizeOptions {
                seed,
                ..test_options()
            };
            let run = |evaluation| {
                optimize_evaluating(
                    &start,
                    &corners,
                    &targets,
                    1,
                    &options,
                    &Progress::none(),
                    evaluation,
                )
                .unwrap()
            };
            let fresh = run(Evaluation::Fresh);
            assert!(
                fresh.1.edge_removals > 20 && fresh.1.triangle_flips > 5,
                "{:?}",
                fresh.1
            );
            assert_eq!(run(Evaluation::Verify), fresh);
            assert_eq!(run(Evaluation::Cached), fresh);
        }
    }
}
