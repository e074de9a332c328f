//! Unit tests of the voxel pass: hand-made volumes with analytic values, and a brute-force
//! reference implementation compared on seeded random Voronoi volumes.

use super::*;
use crate::rng::Rng;
use std::collections::{BTreeMap, BTreeSet};

/// A volume from labels given in (z, y, x) nesting order (= memory order, x fastest).
fn volume_u16(shape: [usize; 3], vs: [f64; 3], bg: u32, labels: &[u16]) -> LabelVolume {
    LabelVolume::new(shape, vs, bg, LabelData::U16(labels.to_vec())).unwrap()
}

fn run(volume: &LabelVolume) -> ImageAdjacency {
    analyze(volume, &AnalysisOptions::default(), &Progress::none()).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn assert_close3(a: [f64; 3], b: [f64; 3]) {
    assert!((0..3).all(|i| close(a[i], b[i])), "{a:?} != {b:?}");
}

#[test]
fn two_boxes_anisotropic() {
    // 4x2x2, x < 2 -> label 2, else 3; voxel 1 x 2 x 3 µm; no background voxel.
    let data: Vec<u16> = (0..16).map(|i| if i % 4 < 2 { 2 } else { 3 }).collect();
    let a = run(&volume_u16([4, 2, 2], [1.0, 2.0, 3.0], 1, &data));
    assert_eq!(a.cells.len(), 2);
    assert_eq!(a.background_voxels, 0);
    let c2 = a.cell(2).unwrap();
    assert_eq!(c2.voxel_count, 8);
    assert!(close(c2.volume, 48.0));
    assert_close3(c2.barycenter, [0.5, 1.0, 1.5]);
    assert_close3(a.cell(3).unwrap().barycenter, [2.5, 1.0, 1.5]);
    assert_eq!(a.walls.len(), 1);
    assert_eq!(a.walls[0].labels, [2, 3]);
    assert_eq!(a.walls[0].face_counts, [4, 0, 0]);
    assert!(close(a.walls[0].area, 4.0 * 6.0));
    assert!(a.junctions.is_empty() && a.corners.is_empty());
    assert_eq!(a.cube_label_counts[1], 2);
    assert_eq!(a.cube_label_counts[2], 1);
    assert_eq!(a.cell_pairs(), vec![[2, 3]]);
    assert_eq!(a.border_labels, vec![2, 3]);
    assert!(a.multi_component_labels.is_empty());
    assert_eq!(a.cell(2).unwrap().components, 1);
}

#[test]
fn box_in_background_analytic_values() {
    // 6x7x3 background 1, label 2 on x 1..=3, y 2..=5, z 0..=1; voxel 0.5 x 2 x 3 µm.
    let shape = [6, 7, 3];
    let mut data = vec![1u16; 6 * 7 * 3];
    for k in 0..2 {
        for j in 2..6 {
            for i in 1..4 {
                data[i + 6 * (j + 7 * k)] = 2;
            }
        }
    }
    let volume = volume_u16(shape, [0.5, 2.0, 3.0], 1, &data);
    let a = run(&volume);
    let c = a.cell(2).unwrap();
    assert_eq!(c.voxel_count, 24);
    assert!(close(c.volume, 72.0));
    assert_close3(c.barycenter, [1.0, 7.0, 1.5]);
    let w = a.wall(2, 1).unwrap();
    assert_eq!(w.face_counts, [16, 12, 12]);
    assert!(close(w.area, 16.0 * 6.0 + 12.0 * 1.5 + 12.0 * 1.0));
    assert_eq!(a.background_voxels, 6 * 7 * 3 - 24);
    assert_eq!(a.border_labels, vec![2]);
    // Margin 5 covers the whole image; margin 0 covers nothing, so the cell is L1.
    assert!(c.at_margin);
    assert_eq!(c.layer, 0);
    let no_margin = AnalysisOptions {
        margin_voxels: 0,
        components: true,
    };
    let b = analyze(&volume, &no_margin, &Progress::none()).unwrap();
    assert!(!b.cells[0].at_margin);
    assert_eq!(b.l1_cells(), vec![2]);
    assert_eq!(b.background_components, 1);
}

/// The four CGAL 2×2×2 cases of the data README, values in (z, y, x) nesting, label 0 as
/// the background, voxel size 100.
fn cgal_case(values: [u16; 8]) -> ImageAdjacency {
    run(&volume_u16([2, 2, 2], [100.0; 3], 0, &values))
}

#[test]
fn cgal_420_is_one_junction() {
    let a = cgal_case([4, 4, 4, 4, 2, 2, 0, 0]);
    assert_eq!(
        a.cells.iter().map(|c| c.label).collect::<Vec<_>>(),
        vec![2, 4]
    );
    assert_eq!(a.junctions.len(), 1);
    assert_eq!(a.junctions[0].labels, [0, 2, 4]);
    assert_eq!(a.junctions[0].cubes, 1);
    assert_close3(a.junctions[0].position, [50.0, 50.0, 50.0]);
    assert!(a.corners.is_empty());
    let counts: Vec<_> = a.walls.iter().map(|w| (w.labels, w.face_counts)).collect();
    assert_eq!(
        counts,
        vec![
            ([0, 2], [0, 2, 0]),
            ([0, 4], [0, 0, 2]),
            ([2, 4], [0, 0, 2])
        ]
    );
}

#[test]
fn cgal_40420_walls_per_axis() {
    let a = cgal_case([4, 0, 4, 4, 2, 2, 0, 0]);
    assert_eq!(a.junctions.len(), 1);
    assert_eq!(a.junctions[0].labels, [0, 2, 4]);
    let counts: Vec<_> = a.walls.iter().map(|w| (w.labels, w.face_counts)).collect();
    assert_eq!(
        counts,
        vec![
            ([0, 2], [0, 2, 1]),
            ([0, 4], [1, 1, 2]),
            ([2, 4], [0, 0, 1])
        ]
    );
    assert_eq!(a.cube_label_counts[3], 1);
}

#[test]
fn cgal_4_label_cases_are_corners_with_4_junctions() {
    for values in [[0, 0, 0, 1, 2, 3, 2, 3], [2, 0, 0, 1, 2, 3, 2, 3]] {
        let a = cgal_case(values);
        assert_eq!(a.corners.len(), 1);
        assert_eq!(a.corners[0].labels, [0, 1, 2, 3]);
        assert_eq!(a.corners[0].cubes, 1);
        assert_close3(a.corners[0].position, [50.0, 50.0, 50.0]);
        let triples: Vec<_> = a.junctions.iter().map(|j| j.labels).collect();
        assert_eq!(triples, vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]);
        assert_eq!(a.cube_label_counts[4], 1);
        // Every corner pair, the background included.
        assert_eq!(a.corner_cell_pairs().len(), 6);
    }
    // 20012323: label 0 sits on two diagonal voxels: 2 background components.
    let a = cgal_case([2, 0, 0, 1, 2, 3, 2, 3]);
    assert_eq!(a.background_components, 2);
    assert_eq!(a.cell(2).unwrap().components, 1);
}

#[test]
fn five_and_six_label_cubes_give_all_subsets() {
    let a = cgal_case([1, 2, 3, 4, 5, 5, 5, 5]);
    assert_eq!(a.corners.len(), 5);
    assert_eq!(a.junctions.len(), 10);
    assert_eq!(a.cube_label_counts[5], 1);
    let a = cgal_case([1, 2, 3, 4, 5, 6, 6, 6]);
    assert_eq!(a.corners.len(), 15);
    assert_eq!(a.junctions.len(), 20);
    let a = cgal_case([1, 2, 3, 4, 5, 6, 7, 8]);
    assert_eq!(a.corners.len(), 70);
    assert_eq!(a.cube_label_counts[8], 1);
}

#[test]
fn disconnected_labels_are_reported() {
    // 5x1x1 row 2 3 2 3 2, no background.
    let a = run(&volume_u16([5, 1, 1], [1.0; 3], 1, &[2, 3, 2, 3, 2]));
    assert_eq!(a.cell(2).unwrap().components, 3);
    assert_eq!(a.cell(3).unwrap().components, 2);
    assert_eq!(a.multi_component_labels, vec![2, 3]);
    assert_eq!(a.cell_component_count(), 5);
    // Thin shape: walls but no cube.
    assert_eq!(a.walls.len(), 1);
    assert_eq!(a.walls[0].face_counts, [4, 0, 0]);
    assert!(a.corners.is_empty() && a.junctions.is_empty());
    assert_eq!(a.cube_label_counts.iter().sum::<u64>(), 0);
}

#[test]
fn background_pocket_is_a_second_component() {
    // 5^3 background 1, label 2 on 1..=3 cubed, with a background voxel at its centre.
    let n = 5;
    let mut data = vec![1u16; n * n * n];
    for k in 1..4 {
        for j in 1..4 {
            for i in 1..4 {
                data[i + n * (j + n * k)] = 2;
            }
        }
    }
    data[2 + n * (2 + n * 2)] = 1;
    let a = run(&volume_u16([n, n, n], [1.0; 3], 1, &data));
    assert_eq!(a.background_components, 2);
    assert_eq!(a.cell(2).unwrap().components, 1);
    assert_eq!(a.wall(1, 2).unwrap().face_counts, [18 + 2, 18 + 2, 18 + 2]);
    assert!(a.border_labels.is_empty());
}

#[test]
fn layers_follow_the_reference_rule() {
    // 16^3 background 1; cell 2 = [4,12)^3 minus the core [6,10)^3 = cell 3; cell 4 a bar
    // at the x = 0 face touching cell 2; cell 5 inside the core of cell 3... keep 3 layers:
    let n = 16;
    let mut data = vec![1u16; n * n * n];
    let idx = |i: usize, j: usize, k: usize| i + n * (j + n * k);
    for k in 4..12 {
        for j in 4..12 {
            for i in 4..12 {
                data[idx(i, j, k)] = 2;
            }
        }
    }
    for k in 6..10 {
        for j in 6..10 {
            for i in 6..10 {
                data[idx(i, j, k)] = 3;
            }
        }
    }
    for k in 7..9 {
        for j in 7..9 {
            for i in 7..9 {
                data[idx(i, j, k)] = 5;
            }
        }
    }
    for k in 5..7 {
        for j in 5..7 {
            for i in 0..4 {
                data[idx(i, j, k)] = 4;
            }
        }
    }
    let options = AnalysisOptions {
        margin_voxels: 2,
        components: false,
    };
    let a = analyze(
        &volume_u16([n, n, n], [1.0; 3], 1, &data),
        &options,
        &Progress::none(),
    )
    .unwrap();
    assert_eq!(a.margin_cells(), vec![4]);
    assert_eq!(a.l1_cells(), vec![2]);
    assert_eq!(a.l2_cells(), vec![3]);
    assert_eq!(a.cell(5).unwrap().layer, 0);
    assert_eq!(a.cell(4).unwrap().layer, 0);
    assert_eq!(a.border_labels, vec![4]);
    assert_eq!(a.cell(2).unwrap().components, 0, "not counted");
    assert!(a.timing("components").is_none());
}

#[test]
fn empty_and_background_only_images_have_no_cells() {
    let empty = volume_u16([0, 3, 3], [1.0; 3], 1, &[]);
    let err = analyze(&empty, &AnalysisOptions::default(), &Progress::none()).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NoCells);
    let flat = volume_u16([2, 2, 2], [1.0; 3], 1, &[1; 8]);
    let err = analyze(&flat, &AnalysisOptions::default(), &Progress::none()).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NoCells);
    assert!(
        err.message.contains("only the background"),
        "{}",
        err.message
    );
}

#[test]
fn cancellation_is_reported() {
    let stop = |_: &str, _: f64| false;
    let progress = Progress::new(&stop);
    let v = volume_u16([2, 2, 2], [1.0; 3], 0, &[1, 2, 3, 4, 5, 6, 7, 8]);
    let err = analyze(&v, &AnalysisOptions::default(), &progress).unwrap_err();
    assert_eq!(err.kind, ErrorKind::Cancelled);
}

// ---------------------------------------------------------------------------------------
// Brute-force reference

/// A seeded Voronoi label volume with salt noise (so both the fast path and the voxel path
/// run), labels in `1..=cells`.
fn voronoi(shape: [usize; 3], cells: usize, noise: u64, seed: u64) -> Vec<u32> {
    let mut rng = Rng::new(seed);
    let seeds: Vec<[f64; 3]> = (0..cells)
        .map(|_| std::array::from_fn(|a| rng.uniform(0.0, shape[a] as f64)))
        .collect();
    let mut out = Vec::with_capacity(shape.iter().product());
    for k in 0..shape[2] {
        for j in 0..shape[1] {
            for i in 0..shape[0] {
                let p = [i as f64, j as f64, k as f64];
                let d = |s: &[f64; 3]| (0..3).map(|a| (p[a] - s[a]).powi(2)).sum::<f64>();
                let best = (0..cells)
                    .min_by(|&x, &y| d(&seeds[x]).total_cmp(&d(&seeds[y])))
                    .unwrap();
                let label = if rng.below(1000) < noise {
                    1 + rng.below(cells as u64) as u32
                } else {
                    1 + best as u32
                };
                out.push(label);
            }
        }
    }
    out
}

#[derive(Debug, PartialEq)]
struct Naive {
    cells: BTreeMap<u32, (u64, [u64; 3], bool, bool)>,
    walls: BTreeMap<[u32; 2], [u64; 3]>,
    junctions: BTreeMap<[u32; 3], (u64, [u64; 3])>,
    corners: BTreeMap<[u32; 4], (u64, [u64; 3])>,
    components: BTreeMap<u32, u32>,
}

fn naive(data: &[u32], shape: [usize; 3], margin: usize) -> Naive {
    let [nx, ny, nz] = shape;
    let at = |i: usize, j: usize, k: usize| data[i + nx * (j + ny * k)];
    let mut r = Naive {
        cells: BTreeMap::new(),
        walls: BTreeMap::new(),
        junctions: BTreeMap::new(),
        corners: BTreeMap::new(),
        components: BTreeMap::new(),
    };
    let near = |x: usize, n: usize, m: usize| x < m || x + m >= n;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let l = at(i, j, k);
                let e = r.cells.entry(l).or_insert((0, [0; 3], false, false));
                e.0 += 1;
                e.1[0] += i as u64;
                e.1[1] += j as u64;
                e.1[2] += k as u64;
                e.2 |= near(i, nx, margin) || near(j, ny, margin) || near(k, nz, margin);
                e.3 |= near(i, nx, 1) || near(j, ny, 1) || near(k, nz, 1);
                let nbrs = [(i + 1, j, k), (i, j + 1, k), (i, j, k + 1)];
                for (axis, &(a, b, c)) in nbrs.iter().enumerate() {
                    if a < nx && b < ny && c < nz && at(a, b, c) != l {
                        let m = at(a, b, c);
                        r.walls.entry([l.min(m), l.max(m)]).or_default()[axis] += 1;
                    }
                }
                if i + 1 < nx && j + 1 < ny && k + 1 < nz {
                    let set: BTreeSet<u32> = (0..8)
                        .map(|o| at(i + (o & 1), j + (o >> 1 & 1), k + (o >> 2)))
                        .collect();
                    let v: Vec<u32> = set.into_iter().collect();
                    let base = [i as u64, j as u64, k as u64];
                    let add = |e: &mut (u64, [u64; 3])| {
                        e.0 += 1;
                        (0..3).for_each(|a| e.1[a] += base[a]);
                    };
                    for a in 0..v.len() {
                        for b in a + 1..v.len() {
                            for c in b + 1..v.len() {
                                add(r.junctions.entry([v[a], v[b], v[c]]).or_default());
                                for d in c + 1..v.len() {
                                    add(r.corners.entry([v[a], v[b], v[c], v[d]]).or_default());
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    // Flood fill components.
    let mut seen = vec![false; data.len()];
    for start in 0..data.len() {
        if seen[start] {
            continue;
        }
        let l = data[start];
        *r.components.entry(l).or_default() += 1;
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(p) = stack.pop() {
            let (i, j, k) = (p % nx, p / nx % ny, p / (nx * ny));
            let mut visit = |q: usize| {
                if !seen[q] && data[q] == l {
                    seen[q] = true;
                    stack.push(q);
                }
            };
            if i > 0 {
                visit(p - 1);
            }
            if i + 1 < nx {
                visit(p + 1);
            }
            if j > 0 {
                visit(p - nx);
            }
            if j + 1 < ny {
                visit(p + nx);
            }
            if k > 0 {
                visit(p - nx * ny);
            }
            if k + 1 < nz {
                visit(p + nx * ny);
            }
        }
    }
    r
}

fn check_against_naive(a: &ImageAdjacency, n: &Naive, bg: u32, vs: [f64; 3]) {
    let cells: BTreeMap<u32, _> = n
        .cells
        .iter()
        .filter(|(l, _)| **l != bg)
        .map(|(l, v)| (*l, *v))
        .collect();
    assert_eq!(a.cells.len(), cells.len());
    for (c, (label, (count, sums, margin, _))) in a.cells.iter().zip(&cells) {
        assert_eq!(c.label, *label);
        assert_eq!(c.voxel_count, *count);
        assert_eq!(c.at_margin, *margin);
        let expect = std::array::from_fn(|i| sums[i] as f64 / *count as f64 * vs[i]);
        assert_close3(c.barycenter, expect);
        assert_eq!(c.components, n.components[label]);
    }
    let border: Vec<u32> = cells.iter().filter(|(_, v)| v.3).map(|(l, _)| *l).collect();
    assert_eq!(a.border_labels, border);
    let walls: BTreeMap<[u32; 2], [u64; 3]> =
        a.walls.iter().map(|w| (w.labels, w.face_counts)).collect();
    assert_eq!(walls, n.walls);
    let pos = |(cubes, sums): &(u64, [u64; 3])| -> [f64; 3] {
        std::array::from_fn(|i| (sums[i] as f64 / *cubes as f64 + 0.5) * vs[i])
    };
    assert_eq!(a.junctions.len(), n.junctions.len());
    for (j, (labels, e)) in a.junctions.iter().zip(&n.junctions) {
        assert_eq!(&j.labels, labels);
        assert_eq!(j.cubes as u64, e.0);
        assert_close3(j.position, pos(e));
    }
    assert_eq!(a.corners.len(), n.corners.len());
    for (c, (labels, e)) in a.corners.iter().zip(&n.corners) {
        assert_eq!(&c.labels, labels);
        assert_eq!(c.cubes as u64, e.0);
        assert_close3(c.position, pos(e));
    }
    assert_eq!(
        a.background_components,
        n.components.get(&bg).copied().unwrap_or(0)
    );
}

fn volume_of(shape: [usize; 3], vs: [f64; 3], bg: u32, data: &[u32], width: u8) -> LabelVolume {
    let data = match width {
        8 => LabelData::U8(data.iter().map(|&l| l as u8).collect()),
        16 => LabelData::U16(data.iter().map(|&l| l as u16).collect()),
        _ => LabelData::U32(data.iter().map(|&l| l * 65_599).collect()),
    };
    LabelVolume::new(shape, vs, bg, data).unwrap()
}

#[test]
fn matches_brute_force_on_random_voronoi_volumes() {
    let cases = [
        ([37usize, 23, 19], 14, 20u64, 1u64),
        ([64, 5, 7], 6, 0, 2),
        ([17, 40, 3], 30, 100, 3),
        ([1, 9, 8], 5, 50, 4),
        ([31, 31, 1], 8, 10, 5),
    ];
    let vs = [0.3, 0.5, 0.7];
    for (shape, cells, noise, seed) in cases {
        let labels = voronoi(shape, cells, noise, seed);
        for width in [8u8, 16, 32] {
            let scale = if width == 32 { 65_599 } else { 1 };
            let scaled: Vec<u32> = labels.iter().map(|&l| l * scale).collect();
            let reference = naive(&scaled, shape, 3);
            let options = AnalysisOptions {
                margin_voxels: 3,
                components: true,
            };
            let bg = scale;
            let volume = volume_of(shape, vs, bg, &labels, width);
            let a = analyze(&volume, &options, &Progress::none()).unwrap();
            check_against_naive(&a, &reference, bg, vs);
        }
    }
}

#[test]
fn same_result_at_any_thread_count() {
    let shape = [45, 30, 26];
    let labels = voronoi(shape, 25, 5, 9);
    let volume = volume_of(shape, [0.2, 0.2, 0.25], 1, &labels, 16);
    let results: Vec<ImageAdjacency> = [1, 2, 5]
        .iter()
        .map(|&threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut a = pool
                .install(|| analyze(&volume, &AnalysisOptions::default(), &Progress::none()))
                .unwrap();
            a.timings.clear();
            a
        })
        .collect();
    assert!(results[0].corners.len() > 10, "a meaningful test volume");
    assert_eq!(results[0], results[1]);
    assert_eq!(results[0], results[2]);
}
