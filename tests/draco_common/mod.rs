//! Test helpers for the draco tests: a ball of weighted anisotropic Voronoi cells (seeds
//! drawn here, labels by the library's power-diagram query `image::power_grid`, which
//! `image::synth` uses for its domes), analysed with `analysis::analyze`; the cell
//! 2-adjacency, the cell volume and image accuracy figures, and the mesh checks.
#![allow(dead_code)]

use std::collections::{HashMap, HashSet};

use dracostem::analysis::{AnalysisOptions, CellStats, Corner, ImageAdjacency, analyze};
use dracostem::draco::pipeline::DracoInput;
use dracostem::image::power_grid::PowerGrid;
use dracostem::image::{LabelData, LabelVolume};
use dracostem::mesh::TissueMesh;
use dracostem::progress::Progress;
use dracostem::rng::Rng;

/// Parameters of the synthetic tissue: a ball of weighted, anisotropic Voronoi cells.
#[derive(Debug, Clone)]
pub struct TissueParams {
    pub cells: usize,
    pub radius: f64,
    pub voxel: f64,
    /// z stretch of the distance metric (1: isotropic).
    pub anisotropy: f64,
    /// Relative spread of the additive power weights.
    pub weight_spread: f64,
    pub seed: u64,
}

pub struct Tissue {
    pub volume: LabelVolume,
    pub adjacency: ImageAdjacency,
}

impl Tissue {
    /// The tissue of `volume`, analysed with the default options.
    pub fn analysed(volume: LabelVolume) -> Tissue {
        let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none()).unwrap();
        Tissue { volume, adjacency }
    }

    /// The tissue of the label image at `path` (default load options), analysed.
    pub fn load(path: &std::path::Path) -> Tissue {
        let volume = dracostem::image::load(path, &dracostem::image::LoadOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Tissue::analysed(volume)
    }

    pub fn input(&self) -> DracoInput<'_> {
        DracoInput::new(&self.volume, &self.adjacency)
    }
}

/// Builds the label volume (background 1, cells 2..), barycenters and 4-label corners.
pub fn synthetic_tissue(p: &TissueParams) -> Tissue {
    let mut rng = Rng::new(p.seed);
    let mut seeds = Vec::new();
    while seeds.len() < p.cells {
        let q = [0, 1, 2].map(|_| rng.uniform(-p.radius, p.radius));
        if q.iter().map(|x| x * x).sum::<f64>() < p.radius * p.radius {
            seeds.push(q);
        }
    }
    let spacing = p.radius * (4.19 / p.cells as f64).cbrt();
    let weights: Vec<f64> = seeds
        .iter()
        .map(|_| rng.uniform(0.0, p.weight_spread) * spacing * spacing)
        .collect();
    let margin = 3.0 * p.voxel;
    let n = ((2.0 * p.radius + 2.0 * margin) / p.voxel).ceil() as usize + 1;
    let origin = p.radius + margin;
    // The anisotropic metric is the power diagram of the z-stretched space.
    let stretch = |q: [f64; 3]| [q[0], q[1], q[2] * p.anisotropy];
    let sites: Vec<[f64; 3]> = seeds.iter().map(|&q| stretch(q)).collect();
    let lo = stretch([-origin; 3]);
    let hi = stretch([origin; 3]);
    let grid = PowerGrid::new(&sites, &weights, lo, hi, 2.0 * spacing);
    let mut data = vec![1u16; n * n * n];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let x = [i, j, k].map(|a| a as f64 * p.voxel - origin);
                if x.iter().map(|v| v * v).sum::<f64>() >= p.radius * p.radius {
                    continue;
                }
                data[i + n * (j + n * k)] = grid.nearest(stretch(x)) as u16 + 2;
            }
        }
    }
    let volume = LabelVolume::new([n; 3], [p.voxel; 3], 1, LabelData::U16(data)).unwrap();
    Tissue::analysed(volume)
}

/// Label pairs of a set of 4-tuples.
pub fn pairs_of(tuples: impl IntoIterator<Item = [u32; 4]>) -> HashSet<[u32; 2]> {
    let mut pairs = HashSet::new();
    for t in tuples {
        for a in 0..4 {
            for b in a + 1..4 {
                pairs.insert([t[a].min(t[b]), t[a].max(t[b])]);
            }
        }
    }
    pairs
}

/// Jaccard index of the label pairs of the image corners and of the mesh corners
/// (`mesh::Topology::corners`: vertices in 4 cells, or 3 cells + the exterior), background
/// included (the paper's cell 2-adjacency).
pub fn cell_2_adjacency(mesh: &TissueMesh, corners: &[Corner]) -> f64 {
    let image = pairs_of(corners.iter().map(|c| c.labels));
    let mesh_pairs = pairs_of(mesh.topology().corners().into_iter().map(|c| c.labels));
    let inter = image.intersection(&mesh_pairs).count();
    inter as f64 / (image.len() + mesh_pairs.len() - inter) as f64
}

/// Asserts the mesh invariants: two distinct sides per triangle (the first a cell), each
/// cell's triangles a closed consistently oriented surface (every directed edge matched by
/// its reverse exactly once), no degenerate triangle, no two vertices at one position.
pub fn assert_mesh_valid(mesh: &TissueMesh) {
    dracostem::mesh::invariants::check(mesh).unwrap();
    assert!(dracostem::mesh::invariants::non_manifold_cells(mesh).is_empty());
    assert_eq!(mesh.triangles.len(), mesh.triangle_cells.len());
    let mut per_cell: HashMap<u32, HashMap<(u32, u32), i32>> = HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b] = mesh.triangle_cells[t];
        assert_ne!(a, b, "triangle {t} has the same cell on both sides");
        assert_ne!(a, mesh.exterior, "triangle {t}: first side is the exterior");
        let [p, q, r] = tri.map(|v| mesh.vertices[v as usize]);
        let cr = [
            (q[1] - p[1]) * (r[2] - p[2]) - (q[2] - p[2]) * (r[1] - p[1]),
            (q[2] - p[2]) * (r[0] - p[0]) - (q[0] - p[0]) * (r[2] - p[2]),
            (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]),
        ];
        assert!(
            cr.iter().map(|x| x * x).sum::<f64>().sqrt() > 1e-12,
            "triangle {t} is degenerate"
        );
        for (cell, flip) in [(a, false), (b, true)] {
            if cell == mesh.exterior {
                continue;
            }
            let edges = per_cell.entry(cell).or_default();
            for k in 0..3 {
                let (mut u, mut v) = (tri[k], tri[(k + 1) % 3]);
                if flip {
                    std::mem::swap(&mut u, &mut v);
                }
                *edges.entry((u, v)).or_default() += 1;
            }
        }
    }
    for (cell, edges) in &per_cell {
        for (&(u, v), &n) in edges {
            assert_eq!(n, 1, "cell {cell}: directed edge ({u},{v}) used {n} times");
            assert_eq!(
                edges.get(&(v, u)),
                Some(&1),
                "cell {cell}: edge ({u},{v}) is not closed"
            );
        }
    }
    let mut seen = HashSet::new();
    for p in &mesh.vertices {
        assert!(seen.insert(p.map(f64::to_bits)), "two vertices at {p:?}");
    }
}

/// Asserts by brute force that `tetrahedra` over `points` is a Delaunay tetrahedrization:
/// every tetrahedron has a positive volume and no point strictly inside its circumsphere
/// (exact `robust::insphere`, each tetrahedron against every point), and the volumes sum
/// to the convex hull's, so the tetrahedra tile the hull without overlap.
pub fn assert_delaunay(points: &[[f64; 3]], tetrahedra: &[[u32; 4]]) {
    let c = |p: [f64; 3]| robust::Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    };
    let mut volume = 0.0;
    for t in tetrahedra {
        let [a, b, q, d] = t.map(|v| c(points[v as usize]));
        let orientation = robust::orient3d(a, b, q, d);
        assert!(orientation != 0.0, "flat tetrahedron {t:?}");
        let sign = orientation.signum();
        for (i, &p) in points.iter().enumerate() {
            if t.contains(&(i as u32)) {
                continue;
            }
            let inside = sign * robust::insphere(a, b, q, d, c(p));
            assert!(inside <= 0.0, "point {i} inside the circumsphere of {t:?}");
        }
        volume += orientation.abs() / 6.0;
    }
    let hull = dracostem::geometry::hull::convex_hull_volume(points);
    assert!(
        (volume - hull).abs() <= 1e-9 * hull,
        "tetrahedra {volume} µm³, convex hull {hull} µm³"
    );
}

/// Jaccard index of the plain Delaunay edges of the cell barycenters against the cell pairs
/// (background excluded) of the image's 4-label corners: how hard a tissue is for
/// Voronoi-like meshing (p194-t2 0.68, seg_2_ok 0.74). The Delaunay is the crate's,
/// checked here by brute force ([`assert_delaunay`]), so the figure does not rest on it.
pub fn delaunay_hardness(tissue: &Tissue) -> f64 {
    let background = tissue.volume.background();
    let delaunay =
        dracostem::draco::pipeline::delaunay_complex(&tissue.adjacency.cells, background, 1.0)
            .unwrap();
    assert_delaunay(&delaunay.positions, &delaunay.tetrahedra);
    let edges = pairs_of(
        delaunay
            .tetrahedra
            .iter()
            .map(|t| t.map(|v| delaunay.labels[v as usize])),
    );
    let image: HashSet<[u32; 2]> = pairs_of(tissue.adjacency.corners.iter().map(|c| c.labels))
        .into_iter()
        .filter(|p| !p.contains(&background))
        .collect();
    let inter = edges.intersection(&image).count();
    inter as f64 / (edges.len() + image.len() - inter) as f64
}

/// The walls of `mesh` as label pairs ([`dracostem::mesh::topology::wall_key`] form:
/// `[cell, exterior]` or `[a, b]` with a < b), sorted.
pub fn mesh_walls(mesh: &TissueMesh) -> Vec<[u32; 2]> {
    let mut walls = mesh.topology().walls;
    walls.sort_unstable();
    walls
}

/// The walls of the image (6-adjacent label pairs, background included) in the same form
/// as [`mesh_walls`], sorted.
pub fn image_walls(tissue: &Tissue) -> Vec<[u32; 2]> {
    let background = tissue.volume.background();
    let mut walls: Vec<[u32; 2]> = tissue
        .adjacency
        .walls
        .iter()
        .map(|w| dracostem::mesh::topology::wall_key(w.labels, background))
        .collect();
    walls.sort_unstable();
    walls
}

/// The relative volume differences |V_mesh − V_image| / V_image of the cells of `mesh`
/// (V_image: the cell's voxel volume in `cells`) with their labels, largest first: the
/// figure of the reference's check that every dual cell is within 33 % of its voxel volume.
pub fn cell_volume_errors(mesh: &TissueMesh, cells: &[CellStats]) -> Vec<(f64, u32)> {
    let image: HashMap<u32, f64> = cells.iter().map(|c| (c.label, c.volume)).collect();
    let mut errors: Vec<(f64, u32)> =
        dracostem::mesh::properties::cell_geometry(mesh, &mesh.topology())
            .iter()
            .map(|c| {
                (
                    (c.volume - image[&c.label]).abs() / image[&c.label],
                    c.label,
                )
            })
            .collect();
    errors.sort_by(|a, b| b.0.total_cmp(&a.0));
    errors
}

/// The share of `errors` ([`cell_volume_errors`]) within 33 %.
pub fn share_within_33_percent(errors: &[(f64, u32)]) -> f64 {
    errors.iter().filter(|e| e.0 <= 0.33).count() as f64 / errors.len().max(1) as f64
}

/// The image accuracy estimator (voxel overlap of the voxelized mesh with the image).
pub fn image_accuracy(mesh: &TissueMesh, tissue: &Tissue) -> f64 {
    use dracostem::quality::{Estimator, ImageReference, QualityOptions, compute_with_reference};
    let reference = ImageReference {
        cells: &tissue.adjacency.cells,
        corners: &tissue.adjacency.corners,
    };
    compute_with_reference(mesh, &tissue.volume, reference, &QualityOptions::default())
        .unwrap()
        .get(Estimator::ImageAccuracy)
        .unwrap()
}
