//! Mesh topology, geometry and orientation repair on meshes built from label grids, checked
//! against values computed independently from the grids.

mod common_voxel_mesh;

use common_voxel_mesh::{EXTERIOR, four_cubes, six_cells, voxel_mesh};
use dracostem::mesh::properties::{cell_geometry, wall_geometry};
use dracostem::mesh::{TissueMesh, invariants};
use std::collections::{BTreeMap, BTreeSet};

/// The six-cell grid of `six_cells()`, `grid[z][y][x]`.
fn six_grid() -> Vec<Vec<Vec<u32>>> {
    vec![
        vec![vec![2, 2, 3], vec![4, 5, 3]],
        vec![vec![6, 7, 8], vec![6, 9, 8]],
    ]
}

/// Per label: voxel count, exposed face count, sum of voxel centres; per label pair
/// (`[c, EXTERIOR]` or sorted cells): shared face count.
#[allow(clippy::type_complexity)]
fn grid_stats(
    grid: &[Vec<Vec<u32>>],
) -> (
    BTreeMap<u32, (usize, usize, [f64; 3])>,
    BTreeMap<[u32; 2], usize>,
) {
    let (nz, ny, nx) = (
        grid.len() as i64,
        grid[0].len() as i64,
        grid[0][0].len() as i64,
    );
    let at = |x: i64, y: i64, z: i64| {
        if x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz {
            EXTERIOR
        } else {
            grid[z as usize][y as usize][x as usize]
        }
    };
    let mut cells: BTreeMap<u32, (usize, usize, [f64; 3])> = BTreeMap::new();
    let mut walls: BTreeMap<[u32; 2], usize> = BTreeMap::new();
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let l = at(x, y, z);
                let e = cells.entry(l).or_insert((0, 0, [0.0; 3]));
                e.0 += 1;
                for (k, c) in [x, y, z].iter().enumerate() {
                    e.2[k] += *c as f64 + 0.5;
                }
                for d in [
                    [1, 0, 0],
                    [-1, 0, 0],
                    [0, 1, 0],
                    [0, -1, 0],
                    [0, 0, 1],
                    [0, 0, -1],
                ] {
                    let m = at(x + d[0], y + d[1], z + d[2]);
                    if m != l {
                        e.1 += 1;
                        let key = if m == EXTERIOR {
                            [l, m]
                        } else {
                            [l.min(m), l.max(m)]
                        };
                        // Inner faces are seen from both sides.
                        *walls.entry(key).or_default() += 1;
                    }
                }
            }
        }
    }
    for (key, count) in walls.iter_mut() {
        if key[1] != EXTERIOR {
            *count /= 2;
        }
    }
    (cells, walls)
}

#[test]
fn cell_and_wall_geometry_match_the_grid() {
    let s = 1.5;
    let mesh = six_cells();
    let topo = mesh.topology();
    let (cells, walls) = grid_stats(&six_grid());
    let geometry = cell_geometry(&mesh, &topo);
    assert_eq!(geometry.len(), cells.len());
    for g in &geometry {
        let (voxels, faces, centre_sum) = cells[&g.label];
        assert!(
            (g.volume - voxels as f64 * s * s * s).abs() < 1e-9,
            "cell {}",
            g.label
        );
        assert!((g.area - faces as f64 * s * s).abs() < 1e-9);
        for (b, c) in g.barycenter.iter().zip(centre_sum) {
            assert!((b - s * c / voxels as f64).abs() < 1e-9);
        }
        let neighbours = walls
            .keys()
            .filter(|w| w[1] != EXTERIOR && w.contains(&g.label))
            .count();
        assert_eq!(g.neighbors, neighbours, "cell {}", g.label);
        assert!(g.epidermal);
    }
    let wg = wall_geometry(&mesh, &topo);
    assert_eq!(wg.len(), walls.len());
    for w in &wg {
        assert!((w.area - walls[&w.labels] as f64 * s * s).abs() < 1e-9);
        if w.labels[1] != EXTERIOR {
            assert!((dracostem::geometry::vec::norm(w.normal) - 1.0).abs() < 1e-12);
        }
    }
    // Inner walls are planar here: the normal points from the first cell's barycenter
    // side to the second's.
    let bary: BTreeMap<u32, [f64; 3]> = geometry.iter().map(|g| (g.label, g.barycenter)).collect();
    for w in wg.iter().filter(|w| w.labels[1] != EXTERIOR) {
        let d = dracostem::geometry::vec::sub(bary[&w.labels[1]], bary[&w.labels[0]]);
        assert!(
            dracostem::geometry::vec::dot(d, w.normal) > 0.0,
            "{:?}",
            w.labels
        );
    }
}

fn independent_junction_edges(mesh: &TissueMesh) -> BTreeMap<[u32; 2], Vec<u32>> {
    let mut labels: BTreeMap<[u32; 2], BTreeSet<u32>> = BTreeMap::new();
    for (t, pair) in mesh.triangles.iter().zip(&mesh.triangle_cells) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            labels.entry([a.min(b), a.max(b)]).or_default().extend(pair);
        }
    }
    labels
        .into_iter()
        .filter(|(_, l)| l.len() >= 3)
        .map(|(e, l)| (e, l.into_iter().collect()))
        .collect()
}

#[test]
fn junction_edges_and_lines_match_an_independent_count() {
    for mesh in [four_cubes(), six_cells()] {
        let topo = mesh.topology();
        let expected = independent_junction_edges(&mesh);
        let got: BTreeMap<[u32; 2], Vec<u32>> = topo
            .junction_edges
            .iter()
            .map(|&e| {
                (
                    topo.edges[e as usize],
                    topo.edge_labels.row(e as usize).to_vec(),
                )
            })
            .collect();
        assert_eq!(got, expected);
        // Lines partition the junction edges; consecutive edges share a vertex; one label
        // set per line.
        let lines = topo.junction_lines();
        let mut all: Vec<u32> = lines.edges.values.clone();
        all.sort_unstable();
        assert_eq!(all, topo.junction_edges);
        for i in 0..lines.len() {
            let edges = lines.edges.row(i);
            let vs = lines.vertices.row(i);
            assert_eq!(vs.len(), edges.len() + 1);
            for (k, &e) in edges.iter().enumerate() {
                let [a, b] = topo.edges[e as usize];
                assert!([a, b] == [vs[k].min(vs[k + 1]), vs[k].max(vs[k + 1])]);
                assert_eq!(
                    topo.edge_labels.row(e as usize),
                    topo.edge_labels.row(edges[0] as usize)
                );
            }
        }
        // Sum of valences = twice the number of edges.
        let valences: usize = (0..mesh.vertices.len()).map(|v| topo.valence(v)).sum();
        assert_eq!(valences, 2 * topo.edges.len());
    }
}

#[test]
fn four_cubes_lines_and_corners() {
    let mesh = four_cubes();
    let topo = mesh.topology();
    let lines = topo.junction_lines();
    let mut shapes: Vec<(Vec<u32>, usize)> = (0..lines.len())
        .map(|i| {
            let set = topo
                .edge_labels
                .row(lines.edges.row(i)[0] as usize)
                .to_vec();
            (set, lines.edges.row(i).len())
        })
        .collect();
    shapes.sort();
    assert_eq!(
        shapes,
        vec![
            (vec![1, 2, 3], 3),
            (vec![1, 2, 4], 3),
            (vec![1, 3, 5], 3),
            (vec![1, 4, 5], 3),
            (vec![2, 3, 4, 5], 1),
        ]
    );
    // The two ends of the central edge are epidermal vertices in 4 cells: the 4-tuple and
    // the exterior with each 3-subset. No other vertex is in 3 cells.
    let corners = topo.corners();
    assert_eq!(corners.len(), 10);
    let vertices: BTreeSet<u32> = corners.iter().map(|c| c.vertex).collect();
    assert_eq!(vertices.len(), 2);
    for v in vertices {
        let p = mesh.vertices[v as usize];
        assert!(p[0] == 2.5 && p[1] == 2.5);
        let tuples: Vec<[u32; 4]> = corners
            .iter()
            .filter(|c| c.vertex == v)
            .map(|c| c.labels)
            .collect();
        assert_eq!(
            tuples,
            vec![
                [1, 2, 3, 4],
                [1, 2, 3, 5],
                [1, 2, 4, 5],
                [1, 3, 4, 5],
                [2, 3, 4, 5]
            ]
        );
    }
}

#[test]
fn an_inner_cell_gives_inner_corners() {
    // A 3×3×3 block whose centre voxel is cell 9, surrounded by cells 2..8 and 10..: the
    // centre cube's 8 corners are inner vertices shared by 8 voxels of distinct labels,
    // hence in 8 cells: no corner (only 4 or 5 cells count), while 2×2×2 corner blocks with
    // 4 distinct labels around a vertex do give one.
    let mut grid = vec![vec![vec![0u32; 3]; 3]; 3];
    let mut next = 2;
    for plane in grid.iter_mut() {
        for row in plane.iter_mut() {
            for cell in row.iter_mut() {
                *cell = next;
                next += 1;
            }
        }
    }
    let mesh = voxel_mesh(&grid, 1.0);
    invariants::check(&mesh).unwrap();
    let topo = mesh.topology();
    for c in topo.corners() {
        let cells = topo.vertex_cells(c.vertex as usize).count();
        let epidermal = topo.epidermal_vertices[c.vertex as usize];
        assert!(cells == 4 || cells == 5 || (cells == 3 && epidermal));
    }
    // Epidermal vertices in the middle of an outer face of the block touch 4 cells: each
    // gives 5 tuples. There are 6 faces × 4 such vertices.
    let face_inner = (0..mesh.vertices.len())
        .filter(|&v| topo.epidermal_vertices[v] && topo.vertex_cells(v).count() == 4)
        .count();
    assert_eq!(face_inner, 24);
    let edge_vertices = (0..mesh.vertices.len())
        .filter(|&v| topo.epidermal_vertices[v] && topo.vertex_cells(v).count() == 2)
        .count();
    assert_eq!(edge_vertices, 12 * 2);
    let corner_count = topo.corners().len();
    assert_eq!(corner_count, 24 * 5);
}

#[test]
fn external_mesh_arrays_are_validated_and_reoriented() {
    let reference = six_cells();
    let mut triangles = reference.triangles.clone();
    let mut cells = reference.triangle_cells.clone();
    for (t, (tri, pair)) in triangles.iter_mut().zip(cells.iter_mut()).enumerate() {
        if t % 3 == 0 {
            tri.swap(0, 2);
        }
        if t % 5 == 0 {
            pair.swap(0, 1); // puts the exterior first for outer triangles
        }
    }
    let mut mesh =
        TissueMesh::from_arrays(reference.vertices.clone(), triangles, cells, EXTERIOR).unwrap();
    assert!(invariants::check(&mesh).is_err());
    mesh.orient_cells().unwrap();
    invariants::check(&mesh).unwrap();
    // Same cells, volumes and walls as the reference.
    let a = cell_geometry(&mesh, &mesh.topology());
    let b = cell_geometry(&reference, &reference.topology());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.label, y.label);
        assert!((x.volume - y.volume).abs() < 1e-9);
    }
}
