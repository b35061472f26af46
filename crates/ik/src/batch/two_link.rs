//! Two-link limbs solved in closed form, positions only: the cheapest IK there is.
//!
//! A [`TwoLinkBatch`] keeps only what the closed form needs, one array per field and one
//! lane per limb: base, lengths, target, and the elbow and end positions it computes. The
//! law of cosines and Heron's formula give the elbow as a step along the line to the target
//! and one across it, from the squared distance alone, so the whole solve is multiplies,
//! adds and two reciprocal square roots that do not wait for each other (no divide, no
//! `atan2`, no `acos`), for limbs that are drawn from their joint positions and never need
//! an angle.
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

/// Where each field lives in a block of [`field::STRIDE`] lane arrays.
pub(crate) mod field {
    pub const BASE_X: usize = 0;
    pub const BASE_Y: usize = 1;
    pub const UPPER: usize = 2;
    pub const LOWER: usize = 3;
    pub const TARGET_X: usize = 4;
    pub const TARGET_Y: usize = 5;
    pub const ELBOW_X: usize = 6;
    pub const ELBOW_Y: usize = 7;
    pub const END_X: usize = 8;
    pub const END_Y: usize = 9;
    pub const STRIDE: usize = 10;
}

/// Many two-link limbs for the closed form, positions in and positions out. See the
/// [module docs](self).
#[derive(Debug, Clone, Default)]
pub struct TwoLinkBatch {
    slab: Vec<F>,
    len: usize,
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
            len: 0,
        }
    }

    /// Number of limbs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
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
        let (base, elbow, end) = (joints[0], joints[1], joints[2]);
        let values = [
            base.x,
            base.y,
            chain.lengths()[0],
            chain.lengths()[1],
            target.x,
            target.y,
            elbow.x,
            elbow.y,
            end.x,
            end.y,
        ];
        let index = self.len;
        let (block, lane) = (index / WIDTH, index % WIDTH);
        if lane == 0 {
            // A new block: every lane starts as this limb, so the unused lanes of a last,
            // partly filled block solve something harmless.
            self.slab.extend(values.map(F::splat));
        } else {
            for (f, v) in values.into_iter().enumerate() {
                self.slab[block * field::STRIDE + f].0[lane] = v;
            }
        }
        self.len += 1;
        Ok(index)
    }

    fn get(&self, index: usize, x: usize, y: usize) -> Option<Vec2> {
        (index < self.len).then(|| {
            let b = (index / WIDTH) * field::STRIDE;
            let lane = index % WIDTH;
            Vec2::new(self.slab[b + x].0[lane], self.slab[b + y].0[lane])
        })
    }

    fn set(&mut self, index: usize, x: usize, y: usize, p: Vec2) {
        let b = (index / WIDTH) * field::STRIDE;
        let lane = index % WIDTH;
        self.slab[b + x].0[lane] = p.x;
        self.slab[b + y].0[lane] = p.y;
    }

    /// Moves limb `index`'s target.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] for an index past the end, [`IkError::NonFiniteTarget`].
    pub fn set_target(&mut self, index: usize, target: Vec2) -> Result<(), IkError> {
        self.check(index)?;
        validate_point(target, false)?;
        self.set(index, field::TARGET_X, field::TARGET_Y, target);
        Ok(())
    }

    /// Moves limb `index`'s base (a body that moves); the limb keeps its shape until the
    /// next solve.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] for an index past the end, [`IkError::NonFiniteBase`].
    pub fn set_base(&mut self, index: usize, base: Vec2) -> Result<(), IkError> {
        self.check(index)?;
        validate_point(base, true)?;
        let old = self.base(index).unwrap_or(base);
        let shift = base - old;
        for (x, y) in [
            (field::BASE_X, field::BASE_Y),
            (field::ELBOW_X, field::ELBOW_Y),
            (field::END_X, field::END_Y),
        ] {
            let p = self.get(index, x, y).unwrap_or_default();
            self.set(index, x, y, p + shift);
        }
        Ok(())
    }

    fn check(&self, index: usize) -> Result<(), IkError> {
        if index < self.len {
            Ok(())
        } else {
            Err(IkError::CountMismatch {
                what: "limb index",
                expected: self.len,
                found: index,
            })
        }
    }

    /// Limb `index`'s base.
    #[must_use]
    pub fn base(&self, index: usize) -> Option<Vec2> {
        self.get(index, field::BASE_X, field::BASE_Y)
    }

    /// Limb `index`'s target.
    #[must_use]
    pub fn target(&self, index: usize) -> Option<Vec2> {
        self.get(index, field::TARGET_X, field::TARGET_Y)
    }

    /// Limb `index`'s elbow (the joint between its links), as of the last solve.
    #[must_use]
    pub fn elbow(&self, index: usize) -> Option<Vec2> {
        self.get(index, field::ELBOW_X, field::ELBOW_Y)
    }

    /// Limb `index`'s free end, as of the last solve: the target when in reach, else the
    /// nearest point the limb reaches.
    #[must_use]
    pub fn end(&self, index: usize) -> Option<Vec2> {
        self.get(index, field::END_X, field::END_Y)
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
