//! DRACO on a sheet: simulated annealing of the edge flips of the triangle complex
//! against the image's L1 corners (3 cells and the background), the 2D counterpart of the
//! tetrahedral optimization (`draco::optimize`). A flip replaces the triangles (a, b, c)
//! and (b, a, d) of an inner edge ab by (a, d, c) and (d, b, c); it is valid when cd is not
//! an edge yet and both new triangles face the side of the old ones (the quadrilateral
//! acbd is convex seen along the sheet normal).
//!
//! ΔE = ω_image·(L1 corners lost − gained) + 0.1·ω_image·(image walls lost − gained as
//! edges) + ω_geometry·(longest edge of the new triangles − of the old), with the weights,
//! temperatures and cycles of [`OptimizeOptions`]; each pass evaluates every inner edge,
//! visits them by ascending ΔE (re-evaluated when visited) and accepts by Metropolis with
//! the seeded generator. Sequential and seeded: the result depends on the input and the
//! seed only.

use std::collections::{BTreeMap, HashSet};

use super::{SheetComplex, sorted3};
use crate::draco::optimize::OptimizeOptions;
use crate::geometry::vec::{Vec3, add, distance, dot, normalize, triangle_cross};
use crate::rng::Rng;

/// Figures of the sheet optimization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SheetOptimizeReport {
    /// Temperature steps made (all cycles).
    pub steps: usize,
    /// Accepted flips.
    pub flips: usize,
    /// L1 corners matched by a triangle before and after.
    pub matched_corners: (usize, usize),
}

/// The triangles with their edge incidences.
struct Flipper<'a> {
    triangles: Vec<[u32; 3]>,
    edges: BTreeMap<[u32; 2], Vec<usize>>,
    positions: &'a [Vec3],
    corners: &'a HashSet<[u32; 3]>,
    walls: &'a HashSet<[u32; 2]>,
    options: &'a OptimizeOptions,
}

fn key(a: u32, b: u32) -> [u32; 2] {
    [a.min(b), a.max(b)]
}

/// A flip: the edge, its two triangles, the new ones, ΔE.
struct Flip {
    edge: [u32; 2],
    old: [usize; 2],
    new: [[u32; 3]; 2],
    delta: f64,
}

impl Flipper<'_> {
    fn p(&self, v: u32) -> Vec3 {
        self.positions[v as usize]
    }

    fn longest(&self, t: [u32; 3]) -> f64 {
        (0..3)
            .map(|k| distance(self.p(t[k]), self.p(t[(k + 1) % 3])))
            .fold(0.0, f64::max)
    }

    fn matched(&self, t: [u32; 3]) -> f64 {
        f64::from(u8::from(self.corners.contains(&sorted3(t))))
    }

    fn wall(&self, a: u32, b: u32) -> f64 {
        f64::from(u8::from(self.walls.contains(&key(a, b))))
    }

    /// The flip of inner edge `edge`, if valid.
    fn evaluate(&self, edge: [u32; 2]) -> Option<Flip> {
        let list = self.edges.get(&edge)?;
        if list.len() != 2 {
            return None;
        }
        let (i, j) = (list[0], list[1]);
        let t1 = self.triangles[i];
        let k = (0..3).find(|&k| {
            let (u, v) = (t1[k], t1[(k + 1) % 3]);
            key(u, v) == edge
        })?;
        let (a, b, c) = (t1[k], t1[(k + 1) % 3], t1[(k + 2) % 3]);
        let d = *self.triangles[j].iter().find(|&&v| v != a && v != b)?;
        if c == d || self.edges.contains_key(&key(c, d)) {
            return None;
        }
        let new = [[a, d, c], [d, b, c]];
        let normal = normalize(add(
            triangle_cross(self.p(a), self.p(b), self.p(c)),
            triangle_cross(self.p(b), self.p(a), self.p(d)),
        ));
        for t in new {
            if dot(
                triangle_cross(self.p(t[0]), self.p(t[1]), self.p(t[2])),
                normal,
            ) <= 0.0
            {
                return None;
            }
        }
        let t2 = self.triangles[j];
        let image =
            self.matched(t1) + self.matched(t2) - self.matched(new[0]) - self.matched(new[1]);
        let walls = self.wall(a, b) - self.wall(c, d);
        let geometry =
            self.longest(new[0]).max(self.longest(new[1])) - self.longest(t1).max(self.longest(t2));
        let w = self.options;
        Some(Flip {
            edge,
            old: [i, j],
            new,
            delta: w.omega_image * image
                + 0.1 * w.omega_image * walls
                + w.omega_geometry * geometry,
        })
    }

    fn apply(&mut self, flip: &Flip) {
        for (slot, &t) in flip.old.iter().zip(&flip.new) {
            let old = self.triangles[*slot];
            for k in 0..3 {
                let e = key(old[k], old[(k + 1) % 3]);
                if let Some(list) = self.edges.get_mut(&e) {
                    list.retain(|&x| x != *slot);
                    if list.is_empty() {
                        self.edges.remove(&e);
                    }
                }
            }
            self.triangles[*slot] = t;
        }
        for &slot in &flip.old {
            let t = self.triangles[slot];
            for k in 0..3 {
                self.edges
                    .entry(key(t[k], t[(k + 1) % 3]))
                    .or_default()
                    .push(slot);
            }
        }
    }
}

/// Anneals the edge flips of `sheet` (see the module comment) against the L1 `corners`
/// (sorted vertex triples) and the image `walls` (sorted vertex pairs).
pub(crate) fn optimize_flips(
    sheet: &mut SheetComplex,
    corners: &HashSet<[u32; 3]>,
    walls: &HashSet<[u32; 2]>,
    options: &OptimizeOptions,
) -> SheetOptimizeReport {
    let mut flipper = Flipper {
        triangles: sheet.triangles.clone(),
        edges: BTreeMap::new(),
        positions: &sheet.positions,
        corners,
        walls,
        options,
    };
    for (i, t) in flipper.triangles.iter().enumerate() {
        for k in 0..3 {
            flipper
                .edges
                .entry(key(t[k], t[(k + 1) % 3]))
                .or_default()
                .push(i);
        }
    }
    let mut report = SheetOptimizeReport::default();
    let mut rng = Rng::new(options.seed);
    for _ in 0..options.cycles {
        let mut temperature = options.initial_temperature;
        let mut flips = usize::MAX;
        while temperature > options.minimal_temperature && flips > 0 {
            temperature *= options.lambda;
            let mut moves: Vec<Flip> = flipper
                .edges
                .keys()
                .filter_map(|&e| flipper.evaluate(e))
                .collect();
            moves.sort_by(|a, b| a.delta.total_cmp(&b.delta));
            let mut touched: HashSet<[u32; 2]> = HashSet::new();
            flips = 0;
            for m in moves {
                if touched.contains(&m.edge) {
                    continue;
                }
                let Some(now) = flipper.evaluate(m.edge) else {
                    continue;
                };
                let u = rng.next_f64();
                if u >= (-now.delta / temperature).exp() {
                    continue;
                }
                for t in now
                    .new
                    .iter()
                    .chain(now.old.iter().map(|&i| &flipper.triangles[i]))
                {
                    for k in 0..3 {
                        touched.insert(key(t[k], t[(k + 1) % 3]));
                    }
                }
                flipper.apply(&now);
                flips += 1;
            }
            report.flips += flips;
            report.steps += 1;
        }
    }
    sheet.triangles = flipper.triangles;
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flip_recovers_the_corner_diagonal_of_a_square() {
        // Square 0 (0,0), 1 (1,0), 2 (1,1), 3 (0,1.05) triangulated along 0-2; the image's
        // corners are the triangles of the other diagonal 1-3.
        let mut sheet = SheetComplex {
            labels: vec![2, 3, 4, 5],
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.05, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            links: Vec::new(),
        };
        let corners: HashSet<[u32; 3]> = [[0, 1, 3], [1, 2, 3]].into_iter().collect();
        let walls: HashSet<[u32; 2]> = [[0, 1], [1, 2], [2, 3], [0, 3], [1, 3]]
            .into_iter()
            .collect();
        let report = optimize_flips(&mut sheet, &corners, &walls, &OptimizeOptions::default());
        assert!(report.flips >= 1);
        let mut got: Vec<[u32; 3]> = sheet.triangles.iter().map(|&t| sorted3(t)).collect();
        got.sort_unstable();
        assert_eq!(got, vec![[0, 1, 3], [1, 2, 3]]);
        // Orientation kept: both triangles face +z.
        for t in &sheet.triangles {
            let p = |v: u32| sheet.positions[v as usize];
            assert!(triangle_cross(p(t[0]), p(t[1]), p(t[2]))[2] > 0.0);
        }
    }
}
