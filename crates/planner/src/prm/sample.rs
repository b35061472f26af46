//! Seeded sampling of milestones: rejection sampling with a minimum spacing, outside the
//! obstacles, on a second thread's obstacle tests for large walls.

use glam::Vec2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use super::build::two_cores;
use super::{MilestoneId, PARALLEL_BUILD, milestone_grid};
use crate::error::check_point;
use crate::grid::Grid;
use crate::{Obstacles, PlannerError};

/// Seeded uniform sampling of milestones in a rectangle, at least `min_spacing` apart
/// (from each other and from the hand-placed holds), outside every obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sampling {
    /// How many milestones to place. Fewer are placed when the region is full (after
    /// `30 * count` tries).
    pub count: usize,
    /// Lower-left corner of the region.
    pub min: Vec2,
    /// Upper-right corner of the region.
    pub max: Vec2,
    /// Least distance between milestones (0 for none).
    pub min_spacing: f32,
    /// Seed of the PCG-64 generator: the same seed gives the same milestones everywhere.
    pub seed: u64,
}

impl Sampling {
    pub(super) fn validate(&self) -> Result<(), PlannerError> {
        check_point("sampling corner", self.min)?;
        check_point("sampling corner", self.max)?;
        if self.min.x >= self.max.x || self.min.y >= self.max.y {
            return Err(PlannerError::InvalidParameter {
                name: "max",
                value: self.max.x.min(self.max.y),
                expected: "above and to the right of `min`",
            });
        }
        if !(self.min_spacing.is_finite() && self.min_spacing >= 0.0) {
            return Err(PlannerError::InvalidParameter {
                name: "min_spacing",
                value: self.min_spacing,
                expected: "finite and >= 0",
            });
        }
        Ok(())
    }
}

/// A grid for the spacing test while sampling: cells of `spacing / √2`, so each holds at
/// most one point, and a candidate only needs the 5x5 cells around its own. Not the
/// crate's [`Grid`]: one index per cell and no border cells (a point outside goes to a
/// coarse [`Grid`] instead) keep the sampler's inner loop to one load per cell.
struct SpacingGrid {
    origin: Vec2,
    cell: f32,
    cols: i32,
    rows: i32,
    cells: Vec<u32>,
}

impl SpacingGrid {
    fn new(lo: Vec2, hi: Vec2, spacing: f32) -> Option<Self> {
        let cell = spacing / std::f32::consts::SQRT_2;
        let span = hi - lo;
        let cols = (span.x / cell).floor() + 1.0;
        let rows = (span.y / cell).floor() + 1.0;
        if spacing.is_nan() || spacing <= 0.0 || cols * rows > 16.0e6 {
            return None;
        }
        Some(Self {
            origin: lo,
            cell,
            cols: cols as i32,
            rows: rows as i32,
            cells: vec![u32::MAX; (cols * rows) as usize],
        })
    }

    fn cell_of(&self, p: Vec2) -> Option<(i32, i32)> {
        let q = (p - self.origin) / self.cell;
        if q.x < 0.0 || q.y < 0.0 {
            return None;
        }
        // Non-negative, so truncation is floor.
        let (c, r) = (q.x as i32, q.y as i32);
        (c < self.cols && r < self.rows).then_some((c, r))
    }

    /// Whether `p` keeps `spacing` from every point placed (outside points are ignored
    /// here and checked by the caller).
    fn clear(&self, p: Vec2, spacing: f32, positions: &[Vec2]) -> bool {
        let Some((c, r)) = self.cell_of(p) else {
            return true;
        };
        for rr in (r - 2).max(0)..=(r + 2).min(self.rows - 1) {
            for cc in (c - 2).max(0)..=(c + 2).min(self.cols - 1) {
                let i = self.cells[(rr * self.cols + cc) as usize];
                if i != u32::MAX && positions[i as usize].distance(p) < spacing {
                    return false;
                }
            }
        }
        true
    }

    /// Stores point `index` in its cell; `false` when it is outside the grid or the cell
    /// is taken.
    fn try_insert(&mut self, index: usize, p: Vec2) -> bool {
        let Some((c, r)) = self.cell_of(p) else {
            return false;
        };
        let slot = &mut self.cells[(r * self.cols + c) as usize];
        if *slot != u32::MAX {
            return false;
        }
        *slot = index as u32;
        true
    }
}

/// The candidate points of a sampling, in order: the same seeded stream for the sampler and
/// for the thread that tests them against the obstacles ahead of it.
pub(super) fn candidates(sampling: &Sampling) -> impl Iterator<Item = Vec2> {
    let mut rng = Pcg64::seed_from_u64(sampling.seed);
    let (lo, hi) = (sampling.min, sampling.max);
    std::iter::repeat_with(move || {
        Vec2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y))
    })
}

/// The most candidates a sampling tries.
pub(super) fn max_tries(sampling: &Sampling) -> usize {
    30 * sampling.count.max(1)
}

/// Candidates tested against the obstacles per message, when a second thread does it.
const SAMPLE_CHUNK: usize = 1024;

/// Seeded rejection sampling with a minimum spacing, outside obstacles. On a large wall a
/// second thread tests the candidates against the obstacles ahead of the spacing test
/// here; which candidates are kept is the same either way.
pub(super) fn sample(sampling: &Sampling, obstacles: &Obstacles, positions: &mut Vec<Vec2>) {
    let parallel = sampling.count >= PARALLEL_BUILD && !obstacles.is_empty() && two_cores();
    // The obstacle test on this thread, only where the spacing test let `p` through.
    let test_here = |p: Vec2, needed: bool| needed && obstacles.containing(p).is_some();
    if !parallel {
        sample_with(sampling, positions, false, test_here);
        return;
    }
    std::thread::scope(|scope| {
        let (send, receive) = std::sync::mpsc::sync_channel::<Vec<bool>>(4);
        let tester = std::thread::Builder::new().spawn_scoped(scope, move || {
            let mut stream = candidates(sampling).take(max_tries(sampling));
            loop {
                let chunk: Vec<bool> = stream
                    .by_ref()
                    .take(SAMPLE_CHUNK)
                    .map(|p| obstacles.containing(p).is_some())
                    .collect();
                // Stops when the stream ends or the sampler has hung up.
                if chunk.is_empty() || send.send(chunk).is_err() {
                    break;
                }
            }
        });
        if tester.is_err() {
            // No thread to be had: test each candidate here.
            sample_with(sampling, positions, false, test_here);
            return;
        }
        let (mut chunk, mut at, mut piped) = (Vec::new(), 0, true);
        // The tester's answers cost nothing here, so they are asked first.
        sample_with(sampling, positions, true, |p, needed| {
            if piped && at == chunk.len() {
                // The tester sends every candidate the sampler can ask for, unless it
                // failed: then the rest are tested here.
                match receive.recv() {
                    Ok(next) if !next.is_empty() => (chunk, at) = (next, 0),
                    _ => piped = false,
                }
            }
            if !piped {
                return test_here(p, needed);
            }
            at += 1;
            chunk[at - 1]
        });
        // Hang up, so that the tester stops.
        drop(receive);
    });
}

/// The sampler: `inside(p, needed)` is asked about every candidate in order and says
/// whether `p` is inside an obstacle (it may answer `false` when `needed` is `false`:
/// the spacing test has rejected `p` already). With `inside_first` it is asked before
/// the spacing test, always with `needed`, and the spacing test is skipped for a point
/// inside; the points kept are the same either way.
pub(super) fn sample_with(
    sampling: &Sampling,
    positions: &mut Vec<Vec2>,
    inside_first: bool,
    mut inside: impl FnMut(Vec2, bool) -> bool,
) {
    let spacing = sampling.min_spacing;
    // One point per cell where the region allows; holds outside the region, and any that
    // share a cell, go to a coarse list grid, as does everything for very fine spacings.
    let mut fine = SpacingGrid::new(sampling.min, sampling.max, spacing);
    let mut coarse: Option<Grid<MilestoneId>> = None;
    let to_coarse = |coarse: &mut Option<Grid<MilestoneId>>, i: usize, p: Vec2| {
        coarse
            .get_or_insert_with(|| milestone_grid(spacing.max(1e-3), &[sampling.min, sampling.max]))
            .insert(MilestoneId(i as u32), p);
    };
    for (i, &p) in positions.iter().enumerate() {
        if !fine.as_mut().is_some_and(|g| g.try_insert(i, p)) {
            to_coarse(&mut coarse, i, p);
        }
    }
    let mut near = Vec::new();
    let target = positions.len() + sampling.count;
    for p in candidates(sampling).take(max_tries(sampling)) {
        if positions.len() >= target {
            break;
        }
        let mut spaced = || {
            if spacing > 0.0 {
                fine.as_ref().is_none_or(|g| g.clear(p, spacing, positions))
                    && coarse.as_ref().is_none_or(|c| {
                        c.near(p, spacing, &mut near);
                        near.iter()
                            .all(|id| positions[id.index()].distance(p) >= spacing)
                    })
            } else {
                positions.last() != Some(&p)
            }
        };
        let keep = if inside_first {
            !inside(p, true) && spaced()
        } else {
            let spaced = spaced();
            !inside(p, spaced) && spaced
        };
        if !keep {
            continue;
        }
        let i = positions.len();
        if !fine.as_mut().is_some_and(|g| g.try_insert(i, p)) {
            to_coarse(&mut coarse, i, p);
        }
        positions.push(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Obstacle;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    /// On a large wall a second thread tests the candidates against the obstacles; the
    /// points kept must be the ones the one-thread sampler keeps.
    #[test]
    fn piped_sampling_keeps_the_same_points() {
        let mut rng = Pcg64::seed_from_u64(9);
        let list: Vec<Obstacle> = (0..200)
            .map(|_| {
                let c = Vec2::new(rng.random_range(-90.0..90.0), rng.random_range(-90.0..90.0));
                Obstacle::circle(c, rng.random_range(1.0..6.0), 0.5).unwrap()
            })
            .collect();
        let obstacles = Obstacles::new(list).unwrap();
        for count in [PARALLEL_BUILD, 3 * PARALLEL_BUILD + 17] {
            let sampling = Sampling {
                count,
                min: Vec2::splat(-100.0),
                max: Vec2::splat(100.0),
                min_spacing: 0.8,
                seed: count as u64,
            };
            let holds = vec![Vec2::new(1.0, 2.0), Vec2::new(150.0, 0.0)];
            let mut piped = holds.clone();
            sample(&sampling, &obstacles, &mut piped);
            assert!(piped.len() > count / 2);
            for inside_first in [false, true] {
                let mut alone = holds.clone();
                sample_with(&sampling, &mut alone, inside_first, |p, needed| {
                    needed && obstacles.containing(p).is_some()
                });
                assert_eq!(piped, alone, "inside_first {inside_first}");
            }
        }
    }
}
