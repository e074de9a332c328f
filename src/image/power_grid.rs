//! Nearest-site queries for power diagrams (weighted Voronoi: site i minimises
//! |q − sᵢ|² − wᵢ) on a uniform grid of buckets, used by the synthetic tissue generator.
//!
//! Every bucket stores the conservative list of sites that can win for some point of the
//! bucket (lower bound of the site's power distance over the bucket ≤ the best upper bound),
//! so a query evaluates only a handful of sites. Ties go to the lowest site index, so the
//! result is deterministic.

use std::sync::OnceLock;

/// A bucket grid over a box, answering "which site has the smallest power distance".
///
/// A bucket's candidate list is built at its first query (thread-safe, a pure function of
/// the sites): the buckets never queried (the corners of the box around a dome, far from
/// every site, where the ring search would visit most of the grid) cost nothing.
#[derive(Debug, Clone)]
pub struct PowerGrid {
    sites: Vec<[f64; 3]>,
    weights: Vec<f64>,
    origin: [f64; 3],
    step: f64,
    dims: [usize; 3],
    /// The sites whose clamped bucket is each bucket.
    members: Vec<Vec<u32>>,
    /// The largest weight.
    w_max: f64,
    candidates: Vec<OnceLock<Vec<u32>>>,
}

impl PowerGrid {
    /// Builds the grid for `sites` with `weights` over the box [`lo`, `hi`] with buckets of
    /// side `step` (at most 512 per axis). Queries and sites must lie in the box: answers are
    /// exact there (points outside are clamped to the border buckets and answered
    /// approximately). `sites` must not be empty.
    pub fn new(sites: &[[f64; 3]], weights: &[f64], lo: [f64; 3], hi: [f64; 3], step: f64) -> Self {
        let step = (0..3).map(|a| (hi[a] - lo[a]) / 512.0).fold(step, f64::max);
        let dims: [usize; 3] =
            std::array::from_fn(|a| (((hi[a] - lo[a]) / step).ceil() as usize).max(1));
        let mut grid = PowerGrid {
            sites: sites.to_vec(),
            weights: weights.to_vec(),
            origin: lo,
            step,
            dims,
            members: Vec::new(),
            w_max: weights.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            candidates: Vec::new(),
        };
        grid.members = grid.bucket_members();
        grid.candidates = (0..dims[0] * dims[1] * dims[2])
            .map(|_| OnceLock::new())
            .collect();
        grid
    }

    /// Index of the site with the smallest power distance to `q` (ties: lowest index).
    pub fn nearest(&self, q: [f64; 3]) -> u32 {
        let b = self.flatten(self.bucket_of(q));
        let mut best = (f64::INFINITY, u32::MAX);
        let candidates = self.candidates[b]
            .get_or_init(|| self.candidates_of(self.unflatten(b), &self.members, self.w_max));
        for &i in candidates {
            let d = self.power(q, i as usize);
            if d < best.0 || (d == best.0 && i < best.1) {
                best = (d, i);
            }
        }
        best.1
    }

    /// |q − sᵢ|² − wᵢ.
    fn power(&self, q: [f64; 3], i: usize) -> f64 {
        let s = self.sites[i];
        let d = [q[0] - s[0], q[1] - s[1], q[2] - s[2]];
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - self.weights[i]
    }

    fn bucket_of(&self, q: [f64; 3]) -> [usize; 3] {
        std::array::from_fn(|a| {
            let t = ((q[a] - self.origin[a]) / self.step).floor();
            (t.max(0.0) as usize).min(self.dims[a] - 1)
        })
    }

    fn flatten(&self, b: [usize; 3]) -> usize {
        b[0] + self.dims[0] * (b[1] + self.dims[1] * b[2])
    }

    fn unflatten(&self, i: usize) -> [usize; 3] {
        [
            i % self.dims[0],
            (i / self.dims[0]) % self.dims[1],
            i / (self.dims[0] * self.dims[1]),
        ]
    }

    /// The sites whose clamped bucket is each bucket.
    fn bucket_members(&self) -> Vec<Vec<u32>> {
        let mut members = vec![Vec::new(); self.dims.iter().product()];
        for (i, &s) in self.sites.iter().enumerate() {
            members[self.flatten(self.bucket_of(s))].push(i as u32);
        }
        members
    }

    /// Sites that may be nearest (in power distance) for some point of bucket `b`.
    fn candidates_of(&self, b: [usize; 3], members: &[Vec<u32>], w_max: f64) -> Vec<u32> {
        let core: [(f64, f64); 3] = std::array::from_fn(|a| {
            let lo = self.origin[a] + b[a] as f64 * self.step;
            (lo, lo + self.step)
        });
        let max_dist2 = |s: [f64; 3]| -> f64 {
            (0..3)
                .map(|a| {
                    let d = (s[a] - core[a].0).abs().max((s[a] - core[a].1).abs());
                    d * d
                })
                .sum()
        };
        let min_dist2 = |s: [f64; 3]| -> f64 {
            (0..3)
                .map(|a| {
                    let d = (core[a].0 - s[a]).max(s[a] - core[a].1).max(0.0);
                    d * d
                })
                .sum()
        };
        let max_ring = *self.dims.iter().max().unwrap_or(&1);
        let mut visited: Vec<u32> = Vec::new();
        let mut upper = f64::INFINITY;
        for k in 0..=max_ring {
            if k >= 1 {
                let gap = (k - 1) as f64 * self.step;
                if gap * gap - w_max > upper {
                    break;
                }
            }
            self.for_ring(b, k, |n| {
                for &i in &members[self.flatten(n)] {
                    let s = self.sites[i as usize];
                    upper = upper.min(max_dist2(s) - self.weights[i as usize]);
                    visited.push(i);
                }
            });
        }
        let mut list: Vec<u32> = visited
            .into_iter()
            .filter(|&i| min_dist2(self.sites[i as usize]) - self.weights[i as usize] <= upper)
            .collect();
        list.sort_unstable();
        list
    }

    /// Calls `f` on every bucket at Chebyshev distance exactly `k` from `b`.
    fn for_ring(&self, b: [usize; 3], k: usize, mut f: impl FnMut([usize; 3])) {
        let k = k as isize;
        let range = |a: usize| {
            let c = b[a] as isize;
            (c - k).max(0)..=(c + k).min(self.dims[a] as isize - 1)
        };
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let d = (x - b[0] as isize)
                        .abs()
                        .max((y - b[1] as isize).abs())
                        .max((z - b[2] as isize).abs());
                    if d == k {
                        f([x as usize, y as usize, z as usize]);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn brute(sites: &[[f64; 3]], weights: &[f64], q: [f64; 3]) -> u32 {
        let mut best = (f64::INFINITY, u32::MAX);
        for (i, s) in sites.iter().enumerate() {
            let d = (0..3).map(|a| (q[a] - s[a]).powi(2)).sum::<f64>() - weights[i];
            if d < best.0 {
                best = (d, i as u32);
            }
        }
        best.1
    }

    #[test]
    fn agrees_with_brute_force_inside_the_box() {
        let mut rng = Rng::new(5);
        let sites: Vec<[f64; 3]> = (0..300)
            .map(|_| {
                [
                    rng.uniform(0.0, 20.0),
                    rng.uniform(0.0, 20.0),
                    rng.uniform(0.0, 10.0),
                ]
            })
            .collect();
        let weights: Vec<f64> = (0..300).map(|_| rng.uniform(0.0, 3.0)).collect();
        let grid = PowerGrid::new(&sites, &weights, [0.0; 3], [20.0, 20.0, 10.0], 1.5);
        for _ in 0..20_000 {
            let q = [
                rng.uniform(0.0, 20.0),
                rng.uniform(0.0, 20.0),
                rng.uniform(0.0, 10.0),
            ];
            assert_eq!(grid.nearest(q), brute(&sites, &weights, q), "{q:?}");
        }
    }
}
