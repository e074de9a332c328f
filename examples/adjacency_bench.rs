//! DRACO-Star's adjacency on real label images (issue 8, point 4): cells meshed, the
//! paper's cell 2-adjacency, the wall recall (image walls of ≥ 1 µm² present in the mesh),
//! the optimization time and corners matched, and a profile of the misses: the label pairs
//! of the image corners missing from the mesh and the mesh pairs the image does not have,
//! split by kind (with the background, between cells cut by the image box, between other
//! cells), and the missing walls by area.
//!
//! Usage: `cargo run --release --example adjacency_bench -- [IMAGE...] [--seed N]
//! [--omega-pairs W]` (default:
//! p194-t2, seg_2_ok, the PlantSeg ovule crop and the 3D U-Net patch of `$DRACOSTEM_DATA`).

#[path = "../tests/draco_common/mod.rs"]
mod draco_common;

use std::collections::HashSet;
use std::time::Instant;

use dracostem::analysis::box_corners;
use dracostem::draco::pipeline::{DracoOptions, Method, reconstruct};
use dracostem::progress::Progress;
use dracostem::quality::walls::wall_recall;

use draco_common::{Tissue, cell_2_adjacency, pairs_of};

const DEFAULT_IMAGES: [&str; 4] = [
    "vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz",
    "vplants/mars_alt_test/seg_2_ok.inr.gz",
    "derived/sample_ovule_label.inr.gz",
    "derived/sample_patch_label.inr.gz",
];

/// Counts of label pairs by kind: with the background, touching a cell cut by the image
/// box, other cell pairs.
#[derive(Default, Debug)]
struct Kinds {
    background: usize,
    border: usize,
    inner: usize,
}

impl Kinds {
    fn of(pairs: &[[u32; 2]], background: u32, border: &HashSet<u32>) -> Kinds {
        let mut k = Kinds::default();
        for p in pairs {
            if p.contains(&background) {
                k.background += 1;
            } else if p.iter().any(|l| border.contains(l)) {
                k.border += 1;
            } else {
                k.inner += 1;
            }
        }
        k
    }
}

fn data_dir() -> std::path::PathBuf {
    std::env::var("DRACOSTEM_DATA")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data").to_string())
        .into()
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut seed = 0;
    if let Some(i) = args.iter().position(|a| a == "--seed") {
        seed = args[i + 1].parse().expect("--seed N");
        args.drain(i..i + 2);
    }
    let mut omega_pairs = DracoOptions::default().optimize.omega_pairs;
    if let Some(i) = args.iter().position(|a| a == "--omega-pairs") {
        omega_pairs = args[i + 1].parse().expect("--omega-pairs W");
        args.drain(i..i + 2);
    }
    let images: Vec<std::path::PathBuf> = if args.is_empty() {
        DEFAULT_IMAGES.iter().map(|r| data_dir().join(r)).collect()
    } else {
        args.iter().map(Into::into).collect()
    };
    for path in images {
        profile(&path, seed, omega_pairs);
    }
}

fn profile(path: &std::path::Path, seed: u64, omega_pairs: f64) {
    let tissue = Tissue::load(path);
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let mut options = DracoOptions {
        method: Method::Draco,
        seed,
        ..DracoOptions::default()
    };
    options.optimize.omega_pairs = omega_pairs;
    let start = Instant::now();
    let out = reconstruct(tissue.input(), &options, &Progress::none()).unwrap();
    let total = start.elapsed().as_secs_f64();
    let mesh = &out.mesh;
    let background = tissue.volume.background();
    let adjacency = &tissue.adjacency;
    let two = cell_2_adjacency(mesh, &adjacency.corners);
    let recall = wall_recall(mesh, &adjacency.walls, background, 1.0);
    let report = out.optimize_report.clone().unwrap_or_default();
    let crossings = dracostem::mesh::intersections::crossing_triangle_pairs(mesh).len();
    let mut with_box = adjacency.corners.clone();
    with_box.extend(box_corners(&tissue.volume, &adjacency.corners));
    let two_box = cell_2_adjacency(mesh, &with_box);
    println!(
        "{name}: crossing triangle pairs {crossings}, cells {}/{}, cell 2-adjacency {two:.4} (box corners included {two_box:.4}), wall recall {:.4} ({}/{}), optimize {:.2} s (total {total:.2} s), corners matched {} → {} of {}",
        mesh.topology().cell_labels.len(),
        adjacency.cells.len(),
        recall.recall,
        recall.found,
        recall.image_walls,
        out.timings.optimize.as_secs_f64(),
        report.matched_corners.0,
        report.matched_corners.1,
        report.corners,
    );
    for u in &out.unmeshed {
        let walls: Vec<([u32; 2], f64)> = adjacency
            .walls
            .iter()
            .filter(|w| w.labels.contains(&u.label))
            .map(|w| (w.labels, (w.area * 10.0).round() / 10.0))
            .collect();
        let boxed = box_corners(&tissue.volume, &adjacency.corners);
        let corners = |list: &[dracostem::analysis::Corner]| {
            list.iter().filter(|c| c.labels.contains(&u.label)).count()
        };
        println!(
            "  unmeshed cell {}: {}; walls {walls:?}, image corners {}, box corners {}",
            u.label,
            u.reason,
            corners(&adjacency.corners),
            corners(&boxed)
        );
    }
    let border: HashSet<u32> = adjacency.border_labels.iter().copied().collect();
    let exterior = mesh.exterior;
    let relabel = |p: [u32; 2]| {
        let q = p.map(|l| if l == exterior { background } else { l });
        [q[0].min(q[1]), q[0].max(q[1])]
    };
    let image: HashSet<[u32; 2]> = pairs_of(adjacency.corners.iter().map(|c| c.labels));
    let meshed: HashSet<[u32; 2]> =
        pairs_of(mesh.topology().corners().into_iter().map(|c| c.labels))
            .into_iter()
            .map(relabel)
            .collect();
    let mut missing: Vec<[u32; 2]> = image.difference(&meshed).copied().collect();
    let mut extra: Vec<[u32; 2]> = meshed.difference(&image).copied().collect();
    missing.sort_unstable();
    extra.sort_unstable();
    println!(
        "  corner pairs: image {}, mesh {}, missing {} {:?}, extra {} {:?}; border cells {} of {}",
        image.len(),
        meshed.len(),
        missing.len(),
        Kinds::of(&missing, background, &border),
        extra.len(),
        Kinds::of(&extra, background, &border),
        border.len(),
        adjacency.cells.len()
    );
    let area = |p: [u32; 2]| adjacency.wall(p[0], p[1]).map_or(0.0, |w| w.area);
    let with_wall = extra.iter().filter(|&&p| area(p) > 0.0).count();
    println!("  extra pairs that are image walls (but in no image corner): {with_wall}");
    let missing_walls: Vec<[u32; 2]> = recall.missing.iter().map(|m| m.0).collect();
    let mut buckets = [0usize; 4];
    for (_, a) in &recall.missing {
        buckets[if *a < 2.0 {
            0
        } else if *a < 5.0 {
            1
        } else if *a < 20.0 {
            2
        } else {
            3
        }] += 1;
    }
    println!(
        "  missing walls {}: {:?}; by area [1,2) [2,5) [5,20) ≥20 µm²: {buckets:?}; in no image corner: {}",
        missing_walls.len(),
        Kinds::of(&missing_walls, background, &border),
        missing_walls.iter().filter(|p| !image.contains(*p)).count()
    );
    hot_cells(&missing, &extra, &tissue);
    if std::env::var("ADJ_VERBOSE").is_ok() {
        println!("  missing walls: {:?}", recall.missing);
        for p in &missing {
            let c = p.map(|l| adjacency.cell(l));
            let d = match c {
                [Some(a), Some(b)] => (0..3)
                    .map(|k| (a.barycenter[k] - b.barycenter[k]).powi(2))
                    .sum::<f64>()
                    .sqrt(),
                _ => 0.0,
            };
            let info = |c: Option<&dracostem::analysis::CellStats>| {
                c.map_or("bg".to_string(), |c| {
                    format!(
                        "{} {:.0}µm³ {:.1?}{}",
                        c.label,
                        c.volume,
                        c.barycenter,
                        if border.contains(&c.label) { " B" } else { "" }
                    )
                })
            };
            println!(
                "    missing {p:?}: wall {:.1} µm², distance {d:.1}; {} | {}",
                area(*p),
                info(c[0]),
                info(c[1])
            );
        }
        println!("  extra pairs: {extra:?}");
    }
}

/// Prints the cells in at least 5 missing or extra corner pairs, with their statistics.
fn hot_cells(missing: &[[u32; 2]], extra: &[[u32; 2]], tissue: &Tissue) {
    let mut count: std::collections::BTreeMap<u32, (usize, usize)> = Default::default();
    for p in missing {
        for &l in p {
            count.entry(l).or_default().0 += 1;
        }
    }
    for p in extra {
        for &l in p {
            count.entry(l).or_default().1 += 1;
        }
    }
    let adjacency = &tissue.adjacency;
    for (l, (m, x)) in count {
        if m + x < 5 || l == adjacency.background {
            continue;
        }
        let Some(c) = adjacency.cell(l) else { continue };
        let corners = adjacency
            .corners
            .iter()
            .filter(|k| k.labels.contains(&l))
            .count();
        println!(
            "  cell {l}: missing {m}, extra {x}; volume {:.0} µm³, barycenter {:.1?}, layer {}, components {}, border {}, image corners {corners}",
            c.volume,
            c.barycenter,
            c.layer,
            c.components,
            adjacency.border_labels.binary_search(&l).is_ok()
        );
    }
}
