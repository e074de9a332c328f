//! Test helpers for the draco tests: a brute-force Bowyer–Watson Delaunay (stand-in until
//! `geometry::delaunay` is on main), a synthetic Voronoi tissue with its cell statistics and
//! corner 4-tuples (stand-in for `image::synth` + `analysis::analyze`), and mesh checks.
#![allow(dead_code)]

use std::collections::{BTreeMap, HashMap, HashSet};

use dracostem::Result;
use dracostem::analysis::{CellStats, Corner};
use dracostem::image::{LabelData, LabelVolume};
use dracostem::mesh::TissueMesh;
use dracostem::rng::Rng;

fn c3(p: [f64; 3]) -> robust::Coord3D<f64> {
    robust::Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Delaunay tetrahedra of `points` by Bowyer–Watson with a brute-force cavity search and
/// Shewchuk's exact predicates. Tetrahedra touching the far super-tetrahedron are dropped,
/// so a few hull tetrahedra may be missing (harmless: carving removes hull ones anyway).
pub fn bowyer_watson(points: &[[f64; 3]]) -> Result<Vec<[u32; 4]>> {
    let n = points.len();
    if n < 4 {
        return Ok(Vec::new());
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let r = (0..3).map(|k| hi[k] - lo[k]).fold(1.0, f64::max) * 1e3;
    let mut pts = points.to_vec();
    pts.push([c[0] - r, c[1] - r, c[2] - r]);
    pts.push([c[0] + 3.0 * r, c[1] - r, c[2] - r]);
    pts.push([c[0] - r, c[1] + 3.0 * r, c[2] - r]);
    pts.push([c[0] - r, c[1] - r, c[2] + 3.0 * r]);
    let s = n as u32;
    let positive = |t: [u32; 4], pts: &[[f64; 3]]| {
        let o = robust::orient3d(
            c3(pts[t[0] as usize]),
            c3(pts[t[1] as usize]),
            c3(pts[t[2] as usize]),
            c3(pts[t[3] as usize]),
        );
        if o > 0.0 { t } else { [t[1], t[0], t[2], t[3]] }
    };
    let mut tets: Vec<[u32; 4]> = vec![positive([s, s + 1, s + 2, s + 3], &pts)];
    for i in 0..n as u32 {
        let p = c3(pts[i as usize]);
        let (bad, good): (Vec<[u32; 4]>, Vec<[u32; 4]>) = tets.into_iter().partition(|t| {
            robust::insphere(
                c3(pts[t[0] as usize]),
                c3(pts[t[1] as usize]),
                c3(pts[t[2] as usize]),
                c3(pts[t[3] as usize]),
                p,
            ) > 0.0
        });
        let mut faces: HashMap<[u32; 3], ([u32; 3], u32)> = HashMap::new();
        for t in &bad {
            for f in [
                [t[1], t[2], t[3]],
                [t[0], t[3], t[2]],
                [t[0], t[1], t[3]],
                [t[0], t[2], t[1]],
            ] {
                let mut key = f;
                key.sort_unstable();
                faces.entry(key).or_insert((f, 0)).1 += 1;
            }
        }
        tets = good;
        for (_, (f, count)) in faces {
            if count == 1 {
                tets.push(positive([f[0], f[1], f[2], i], &pts));
            }
        }
    }
    let mut out: Vec<[u32; 4]> = tets
        .into_iter()
        .filter(|t| t.iter().all(|&v| v < s))
        .map(|mut t| {
            t.sort_unstable();
            t
        })
        .collect();
    out.sort_unstable();
    Ok(out)
}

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
    pub cells: Vec<CellStats>,
    pub corners: Vec<Corner>,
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
    let mut data = vec![1u16; n * n * n];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let x = [i, j, k].map(|a| a as f64 * p.voxel - origin);
                if x.iter().map(|v| v * v).sum::<f64>() >= p.radius * p.radius {
                    continue;
                }
                let mut best = (f64::INFINITY, 0);
                for (s, q) in seeds.iter().enumerate() {
                    let d = (x[0] - q[0]).powi(2)
                        + (x[1] - q[1]).powi(2)
                        + ((x[2] - q[2]) * p.anisotropy).powi(2)
                        - weights[s];
                    if d < best.0 {
                        best = (d, s);
                    }
                }
                data[i + n * (j + n * k)] = best.1 as u16 + 2;
            }
        }
    }
    let volume = LabelVolume::new([n; 3], [p.voxel; 3], 1, LabelData::U16(data)).unwrap();
    let (cells, corners) = analyze(&volume);
    Tissue {
        volume,
        cells,
        corners,
    }
}

/// Barycenters (background skipped) and corner 4-tuples (cubes with exactly 4 labels).
pub fn analyze(volume: &LabelVolume) -> (Vec<CellStats>, Vec<Corner>) {
    let [nx, ny, nz] = volume.shape();
    let vs = volume.voxel_size();
    let mut sums: BTreeMap<u32, ([f64; 3], u64)> = BTreeMap::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let l = volume.label(i, j, k);
                if l == volume.background() {
                    continue;
                }
                let e = sums.entry(l).or_insert(([0.0; 3], 0));
                let x = volume.position(i, j, k);
                for (sum, xa) in e.0.iter_mut().zip(x) {
                    *sum += xa;
                }
                e.1 += 1;
            }
        }
    }
    let cells = sums
        .iter()
        .map(|(&label, (s, count))| CellStats {
            label,
            voxel_count: *count,
            volume: *count as f64 * vs[0] * vs[1] * vs[2],
            barycenter: s.map(|x| x / *count as f64),
            layer: 0,
            at_margin: false,
            components: 1,
        })
        .collect();
    let mut corners: BTreeMap<[u32; 4], ([f64; 3], u32)> = BTreeMap::new();
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let mut ls: Vec<u32> = (0..8)
                    .map(|o| volume.label(i + (o & 1), j + ((o >> 1) & 1), k + (o >> 2)))
                    .collect();
                ls.sort_unstable();
                ls.dedup();
                if ls.len() != 4 {
                    continue;
                }
                let e = corners
                    .entry([ls[0], ls[1], ls[2], ls[3]])
                    .or_insert(([0.0; 3], 0));
                let x = volume.position(i, j, k);
                for a in 0..3 {
                    e.0[a] += x[a] + 0.5 * vs[a];
                }
                e.1 += 1;
            }
        }
    }
    let corners = corners
        .into_iter()
        .map(|(labels, (s, cubes))| Corner {
            labels,
            position: s.map(|x| x / cubes as f64),
            cubes,
        })
        .collect();
    (cells, corners)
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
