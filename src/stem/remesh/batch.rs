//! The deterministic parallel scheduler of the local operations.
//!
//! One round: the pending candidates, ranked (`rank`, then their key), claim boxes
//! ([`super::grid::Grid::color`]); colour by colour, the candidates of one colour are
//! evaluated in parallel against the same mesh (read-only) and the accepted plans applied
//! sequentially in rank order. Deferred candidates (box changed, colours exhausted) and the
//! follow-ups the applied plans report go to the next round. Nothing depends on the
//! thread count: colours come from a sequential pass in rank order, evaluations are pure,
//! applications are sequential.

use rayon::prelude::*;

use super::check::Refusal;
use super::grid::{Box3, Grid, NO_COLOR};
use super::ops::Outcome;
use super::work::Work;

/// Counts of one stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Tally {
    /// Plans applied.
    pub applied: usize,
    /// Refusals by reason: degenerate, fold, crossing, topology, shape.
    pub refused: [usize; 5],
    /// Rounds run.
    pub rounds: usize,
}

/// Whether a refusal is by a rule of the operation itself (topology, shape), which is
/// likely to hold again later, rather than by the geometry around it.
pub(crate) fn by_rule(r: Refusal) -> bool {
    matches!(r, Refusal::Topology | Refusal::Shape)
}

impl Tally {
    fn refuse(&mut self, r: Refusal) {
        self.refused[match r {
            Refusal::Degenerate => 0,
            Refusal::Fold => 1,
            Refusal::Crossing => 2,
            Refusal::Topology => 3,
            Refusal::Shape => 4,
        }] += 1;
    }
}

/// The callbacks of one stage over candidates of type `K`.
pub(crate) struct Stage<R, B, E, A> {
    /// Rank of a candidate (lower first), `None` when it is no longer one.
    pub rank: R,
    /// The claim box of a candidate, `None` when it is no longer one.
    pub claim: B,
    /// Evaluates a candidate inside its claimed box.
    pub eval: E,
    /// Applies a plan, pushing follow-up candidates.
    pub apply: A,
}

/// Runs up to `max_rounds` rounds over `candidates` (see the module documentation);
/// returns the tally and the candidates refused by a rule ([`by_rule`]), ascending.
pub(crate) fn run<K, P, R, B, E, A>(
    work: &mut Work,
    grid: &mut Grid,
    candidates: Vec<K>,
    max_rounds: usize,
    stage: &mut Stage<R, B, E, A>,
) -> (Tally, Vec<K>)
where
    K: Copy + Ord + Send + Sync,
    P: Send,
    R: Fn(&Work, K) -> Option<f64> + Sync,
    B: Fn(&Work, K) -> Option<Box3> + Sync,
    E: Fn(&Work, &Grid, K, &Box3) -> Outcome<P> + Sync,
    A: FnMut(&mut Work, &mut Grid, P, &mut Vec<K>),
{
    let mut tally = Tally::default();
    let mut refused = Vec::new();
    let mut pending = candidates;
    while !pending.is_empty() && tally.rounds < max_rounds {
        tally.rounds += 1;
        let ranked = rank(work, pending, &stage.rank);
        let boxes: Vec<Option<Box3>> = ranked.par_iter().map(|&k| (stage.claim)(work, k)).collect();
        let (colors, used) = grid.color(&boxes);
        let mut next: Vec<K> = Vec::new();
        let mut batches: Vec<Vec<usize>> = vec![Vec::new(); used];
        for (i, &c) in colors.iter().enumerate() {
            if c != NO_COLOR {
                batches[c as usize].push(i);
            }
        }
        for batch in batches {
            let outcomes: Vec<Outcome<P>> = {
                let (work, grid): (&Work, &Grid) = (work, grid);
                batch
                    .par_iter()
                    .map(|&i| match &boxes[i] {
                        Some(b) => (stage.eval)(work, grid, ranked[i], b),
                        None => Outcome::Stale,
                    })
                    .collect()
            };
            for (&i, outcome) in batch.iter().zip(outcomes) {
                match outcome {
                    Outcome::Apply(plan) => {
                        tally.applied += 1;
                        (stage.apply)(work, grid, plan, &mut next);
                    }
                    Outcome::Defer => next.push(ranked[i]),
                    Outcome::Refuse(r) => {
                        tally.refuse(r);
                        if by_rule(r) {
                            refused.push(ranked[i]);
                        }
                    }
                    Outcome::Stale => {}
                }
            }
        }
        next.extend(
            (0..ranked.len())
                .filter(|&i| colors[i] == NO_COLOR && boxes[i].is_some())
                .map(|i| ranked[i]),
        );
        pending = next;
    }
    refused.par_sort_unstable();
    refused.dedup();
    (tally, refused)
}

/// The distinct candidates that still rank, in (rank, key) order.
fn rank<K, R>(work: &Work, mut pending: Vec<K>, rank: &R) -> Vec<K>
where
    K: Copy + Ord + Send + Sync,
    R: Fn(&Work, K) -> Option<f64> + Sync,
{
    pending.par_sort_unstable();
    pending.dedup();
    let mut keyed: Vec<(f64, K)> = pending
        .par_iter()
        .filter_map(|&k| rank(work, k).map(|r| (r, k)))
        .collect();
    keyed.par_sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    keyed.into_iter().map(|(_, k)| k).collect()
}
