//! Two-link limbs solved in closed form, positions only: the cheapest IK there is.
//!
//! A [`TwoLinkBatch`] keeps only what the closed form needs, one array per field and one
//! lane per limb: the lengths, and the target, elbow and end as offsets from the limb's
//! base. The bases (and the targets as given) lie apart, where the solve does not read
//! them: once a batch outgrows the second-level cache the solve is bound by the bytes it
//! moves, now 48 a limb (16 read, 16 written, and the 16 the written lines are read for
//! first) where it was 56 with the bases in the blocks. A point is read back as its base
//! plus its offset.
//!
//! The law of cosines and Heron's formula give the elbow as a step along the line to the
//! target and one across it, from the squared distance alone, so the whole solve is
//! multiplies, adds and two reciprocal square roots that do not wait for each other (no
//! divide, no `atan2`, no `acos`), for limbs that are drawn from their joint positions and
//! never need an angle.
//!
//! The poses are those of [`Solver::ClosedForm`](crate::Solver::ClosedForm) on chains without
//! joint limits: stretched towards a target out of reach, folded when it is too near, and
//! with the first link kept (the second folded back) when the target sits on the base. Joint
//! limits are not applied here: a limb with limits goes through
//! [`ChainBatch::solve`](super::ChainBatch::solve), which keeps the closed form's elbow choice
//! and refines where neither bend fits.
//!
//! ```
//! use ik::batch::TwoLinkBatch;
//! use ik::{Chain, Elbow, SolveParams, Solver};
//! use glam::Vec2;
//!
//! let mut limbs = TwoLinkBatch::new();
//! for k in 0..100 {
//!     let arm = Chain::straight(Vec2::new(k as f32, 0.0), &[1.0, 0.8])?;
//!     limbs.push(&arm, Vec2::new(k as f32 + 0.5, 1.2))?;
//! }
//! limbs.solve(Elbow::Positive);
//!
//! // The same pose as the scalar closed form.
//! let mut arm = Chain::straight(Vec2::new(42.0, 0.0), &[1.0, 0.8])?;
//! Solver::ClosedForm.solve(&mut arm, Vec2::new(42.5, 1.2), &SolveParams::default())?;
//! let joints = arm.joint_positions();
//! assert!(limbs.elbow(42).unwrap().distance(joints[1]) < 1e-5);
//! assert!(limbs.end(42).unwrap().distance(joints[2]) < 1e-5);
//! # Ok::<(), ik::IkError>(())
//! ```

use glam::Vec2;

use super::kernel;
use super::lanes::{F, WIDTH};
use crate::chain::validate_point;
use crate::{Chain, Elbow, IkError};

/// Where each field lives in a block of [`field::STRIDE`] lane arrays. The points are
/// offsets from the limb's base.
pub(crate) mod field {
    pub const TO_X: usize = 0;
    pub const TO_Y: usize = 1;
    pub const UPPER: usize = 2;
    pub const LOWER: usize = 3;
    pub const ELBOW_X: usize = 4;
    pub const ELBOW_Y: usize = 5;
    pub const END_X: usize = 6;
    pub const END_Y: usize = 7;
    pub const STRIDE: usize = 8;
}

/// Many two-link limbs for the closed form, positions in and positions out. See the
/// [module docs](self).
#[derive(Debug, Clone, Default)]
pub struct TwoLinkBatch {
    /// The blocks the kernels solve.
    slab: Vec<F>,
    /// Each limb's base and target, as given.
    bases: Vec<Vec2>,
    targets: Vec<Vec2>,
}

impl TwoLinkBatch {
    /// Limbs per block (SIMD lanes).
    pub const LANES: usize = WIDTH;

    /// An empty batch.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty batch with room for `limbs` limbs.
    #[must_use]
    pub fn with_capacity(limbs: usize) -> Self {
        Self {
            slab: Vec::with_capacity(limbs.div_ceil(WIDTH) * field::STRIDE),
            bases: Vec::with_capacity(limbs),
            targets: Vec::with_capacity(limbs),
        }
    }

    /// Number of limbs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.bases.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.bases.is_empty()
    }

    /// Adds a two-link `chain` (its base, lengths and current elbow, which fixes the
    /// direction when a target sits on the base) with its target; returns its index.
    ///
    /// # Errors
    /// [`IkError::ClosedFormNeedsTwoLinks`] for another link count,
    /// [`IkError::NonFiniteTarget`].
    pub fn push(&mut self, chain: &Chain, target: Vec2) -> Result<usize, IkError> {
        if chain.len() != 2 {
            return Err(IkError::ClosedFormNeedsTwoLinks { links: chain.len() });
        }
        validate_point(target, false)?;
        let joints = chain.joint_positions();
        let base = joints[0];
        let (to, elbow, end) = (target - base, joints[1] - base, joints[2] - base);
        let values = [
            to.x,
            to.y,
            chain.lengths()[0],
            chain.lengths()[1],
            elbow.x,
            elbow.y,
            end.x,
            end.y,
        ];
        let index = self.len();
        let (b, lane) = Self::slot(index);
        if lane == 0 {
            // A new block: every lane starts as this limb, so the unused lanes of a last,
            // partly filled block solve something harmless.
            self.slab.extend(values.map(F::splat));
        } else {
            for (f, v) in values.into_iter().enumerate() {
                self.slab[b + f].0[lane] = v;
            }
        }
        self.bases.push(base);
        self.targets.push(target);
        Ok(index)
    }

    /// Where limb `index` lives: its block's first field in the slab, and its lane.
    fn slot(index: usize) -> (usize, usize) {
        ((index / WIDTH) * field::STRIDE, index % WIDTH)
    }

    /// The offset from its base in fields `x` and `y` of limb `index`, which exists.
    fn offset(&self, index: usize, x: usize, y: usize) -> Vec2 {
        let (b, lane) = Self::slot(index);
        Vec2::new(self.slab[b + x].0[lane], self.slab[b + y].0[lane])
    }

    /// Sets limb `index`'s target offset from the base and target it holds.
    fn place_target(&mut self, index: usize) {
        let to = self.targets[index] - self.bases[index];
        let (b, lane) = Self::slot(index);
        self.slab[b + field::TO_X].0[lane] = to.x;
        self.slab[b + field::TO_Y].0[lane] = to.y;
    }

    /// Moves limb `index`'s target.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] for an index past the end, [`IkError::NonFiniteTarget`].
    pub fn set_target(&mut self, index: usize, target: Vec2) -> Result<(), IkError> {
        self.check(index)?;
        validate_point(target, false)?;
        self.targets[index] = target;
        self.place_target(index);
        Ok(())
    }

    /// Moves limb `index`'s base (a body that moves); the limb keeps its shape until the
    /// next solve, and its target stays where it is.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] for an index past the end, [`IkError::NonFiniteBase`].
    pub fn set_base(&mut self, index: usize, base: Vec2) -> Result<(), IkError> {
        self.check(index)?;
        validate_point(base, true)?;
        self.bases[index] = base;
        self.place_target(index);
        Ok(())
    }

    fn check(&self, index: usize) -> Result<(), IkError> {
        if index < self.len() {
            Ok(())
        } else {
            Err(IkError::CountMismatch {
                what: "limb index",
                expected: self.len(),
                found: index,
            })
        }
    }

    /// Limb `index`'s base.
    #[must_use]
    pub fn base(&self, index: usize) -> Option<Vec2> {
        self.bases.get(index).copied()
    }

    /// Limb `index`'s target.
    #[must_use]
    pub fn target(&self, index: usize) -> Option<Vec2> {
        self.targets.get(index).copied()
    }

    /// Limb `index`'s elbow (the joint between its links), as of the last solve.
    #[must_use]
    pub fn elbow(&self, index: usize) -> Option<Vec2> {
        let base = self.base(index)?;
        Some(base + self.offset(index, field::ELBOW_X, field::ELBOW_Y))
    }

    /// Limb `index`'s free end, as of the last solve: the target when in reach (exactly the
    /// target given), else the nearest point the limb reaches.
    #[must_use]
    pub fn end(&self, index: usize) -> Option<Vec2> {
        let base = self.base(index)?;
        let end = self.offset(index, field::END_X, field::END_Y);
        let to = self.offset(index, field::TO_X, field::TO_Y);
        // In reach the kernels copy the target's offset: give the target without the
        // rounding of adding the base back.
        let reached = end.x.to_bits() == to.x.to_bits() && end.y.to_bits() == to.y.to_bits();
        Some(if reached {
            self.targets[index]
        } else {
            base + end
        })
    }

    /// Solves every limb with the given bend, one thread.
    pub fn solve(&mut self, elbow: Elbow) {
        kernel::two_link_slab(&mut self.slab, elbow == Elbow::Positive);
    }

    /// As [`solve`](Self::solve), spread over rayon's thread pool; the results are the same
    /// bits whatever the number of threads.
    #[cfg(feature = "rayon")]
    pub fn solve_parallel(&mut self, elbow: Elbow) {
        use rayon::prelude::*;
        // A few hundred limbs per task keeps the scheduling cost small beside the work.
        self.slab
            .par_chunks_mut(8 * field::STRIDE)
            .for_each(|chunk| kernel::two_link_slab(chunk, elbow == Elbow::Positive));
    }
}
