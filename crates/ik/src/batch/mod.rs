//! Many chains solved together: a structure-of-arrays batch, one chain per SIMD lane.
//!
//! Solving one chain at a time is a serial chain of square roots, divides and sines; the
//! report named IK the bottleneck "as the scale reaches thousands". A [`ChainBatch`] holds
//! chains of one link count in blocks of [`ChainBatch::LANES`] chains: every field of a
//! block (lengths, pose, limits, base, target, results) is one array with a lane per chain,
//! and the solvers run a whole block at a time with the block's state in registers, so each
//! instruction works on 16 chains (one AVX-512 register) or 8 (one AVX2 register), and every
//! block is two or four such groups, whose independent arithmetic hides each other's latency.
//!
//! # Two entry points
//! - [`ChainBatch::iterate`] runs a fixed number of plain iterations (the textbook update of
//!   each solver, nothing else; see [`Solver::iterate`]): the real-time path, for a per-frame
//!   budget, and the fast one.
//! - [`ChainBatch::solve`] runs the whole robust driver of [`Solver::solve`].
//!
//! # The same answers as the scalar solvers
//! [`ChainBatch::solve`] runs the same algorithm as [`Solver::solve`] on each chain: the same
//! iterations, the same target projection, stall detection, deterministic restarts and
//! best-pose tracking, and the same closed form with its elbow choice. Inside, a joint's
//! pose is kept as a unit complex number (cosine and sine) instead of an angle, so forward
//! kinematics needs no trigonometry, joint limits are tested with cross products, and sines
//! are only needed where a solver turns a joint by an angle (Jacobian steps, CCD's pattern
//! move), where a vector polynomial gives them. The results agree with the scalar solver's to
//! within rounding (the tests ask for `1e-3` of the reach for 99% of the chains after 10
//! iterations, 97% after full solves with restarts; the rest took the other branch of a
//! line search or a limit), and are bit-identical whatever the number of threads: every
//! chain's arithmetic is independent of the others. The widest instruction set the CPU has
//! is picked at run time (AVX-512, AVX2, else SSE2); the AVX-512 and AVX2 paths normalise
//! vectors with the hardware reciprocal-square-root estimate and one Newton step, so the
//! three paths agree to rounding (about `1e-7` relative), not bit for bit. On AVX2 and
//! AVX-512 the plain FABRIK pass, the plain CCD sweep, the plain Jacobian-transpose,
//! pseudo-inverse and DLS steps (for a `max_step` up to π/4) and the two-link closed form
//! also work through a block one register of chains at a time (eight on AVX2, sixteen on
//! AVX-512), so that a step's values stay in registers, with a few steps reordered so that
//! fewer operations wait on each other (and the Jacobian steps bring their rotations back
//! to unit length every fourth step and after the last, not after every step); they too
//! agree with the other paths to rounding.
//!
//! The closed form gives positions with no trigonometry at all: angles are only computed
//! (one `atan2` per joint) when asked for with [`ChainBatch::angles`]. Limbs that need no
//! angles and no limits go faster still in a [`TwoLinkBatch`], which holds positions only.
//!
//! # Example
//! ```
//! use ik::{Chain, SolveParams, Solver};
//! use ik::batch::ChainBatch;
//! use glam::Vec2;
//!
//! let mut batch = ChainBatch::new(3)?;
//! for k in 0..100 {
//!     let chain = Chain::straight(Vec2::new(k as f32, 0.0), &[1.0, 1.0, 1.0])?;
//!     batch.push(&chain, Vec2::new(k as f32 + 1.0, 1.5))?;
//! }
//! batch.solve(Solver::Fabrik, &SolveParams::default())?;
//! let report = batch.report(42).unwrap();
//! assert!(report.reached);
//!
//! // The same answer as the scalar solver.
//! let mut chain = Chain::straight(Vec2::new(42.0, 0.0), &[1.0, 1.0, 1.0])?;
//! Solver::Fabrik.solve(&mut chain, Vec2::new(43.0, 1.5), &SolveParams::default())?;
//! assert!(batch.end_effector(42).unwrap().distance(chain.end_effector()) < 1e-4);
//! # Ok::<(), ik::IkError>(())
//! ```

use glam::Vec2;

use crate::chain::validate_point;
use crate::{Chain, IkError, JointLimit, SolveParams, SolveReport, Solver};

#[cfg(target_arch = "x86_64")]
mod groups;
mod kernel;
mod lanes;
mod simd;
pub mod two_link;

pub use two_link::TwoLinkBatch;

use lanes::{F, WIDTH};

/// Offsets of a block's fields in its slab, for a chain of `n` links: per-joint fields take
/// `n` lanes each, per-chain fields one.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub n: usize,
}

// One accessor per field, all alike; `length` just does not need the link count.
#[allow(clippy::unused_self)]
impl Layout {
    pub const fn length(self, j: usize) -> usize {
        j
    }
    pub const fn rot_re(self, j: usize) -> usize {
        self.n + j
    }
    pub const fn rot_im(self, j: usize) -> usize {
        2 * self.n + j
    }
    pub const fn lo_re(self, j: usize) -> usize {
        3 * self.n + j
    }
    pub const fn lo_im(self, j: usize) -> usize {
        4 * self.n + j
    }
    pub const fn hi_re(self, j: usize) -> usize {
        5 * self.n + j
    }
    pub const fn hi_im(self, j: usize) -> usize {
        6 * self.n + j
    }
    pub const fn mid_re(self, j: usize) -> usize {
        7 * self.n + j
    }
    pub const fn mid_im(self, j: usize) -> usize {
        8 * self.n + j
    }
    /// 0: free, 1: limited to an arc of at most π, 2: limited to a wider arc.
    pub const fn mode(self, j: usize) -> usize {
        9 * self.n + j
    }
    pub const fn min(self, j: usize) -> usize {
        10 * self.n + j
    }
    pub const fn max(self, j: usize) -> usize {
        11 * self.n + j
    }
    pub const fn base_x(self) -> usize {
        12 * self.n
    }
    pub const fn base_y(self) -> usize {
        12 * self.n + 1
    }
    pub const fn target_x(self) -> usize {
        12 * self.n + 2
    }
    pub const fn target_y(self) -> usize {
        12 * self.n + 3
    }
    pub const fn distance(self) -> usize {
        12 * self.n + 4
    }
    /// Counters are stored as the bits of a `u32` in an `f32` lane.
    pub const fn iterations(self) -> usize {
        12 * self.n + 5
    }
    pub const fn restarts(self) -> usize {
        12 * self.n + 6
    }
    pub const fn stalls(self) -> usize {
        12 * self.n + 7
    }
    pub const fn reached(self) -> usize {
        12 * self.n + 8
    }
    pub const fn stride(self) -> usize {
        12 * self.n + 9
    }
}

/// Offsets of a block's posture fields (see [`crate::posture`]) in the batch's posture
/// slab, kept apart from the main slab so that a batch without postures reads nothing more.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PostureLayout {
    pub n: usize,
}

// One accessor per field, as for `Layout`.
#[allow(clippy::unused_self)]
impl PostureLayout {
    pub const fn rest_re(self, j: usize) -> usize {
        j
    }
    pub const fn rest_im(self, j: usize) -> usize {
        self.n + j
    }
    pub const fn weight(self, j: usize) -> usize {
        2 * self.n + j
    }
    /// +1 for [`Elbow::Positive`](crate::Elbow), -1 for negative, 0 for no preference.
    pub const fn bend(self) -> usize {
        3 * self.n
    }
    /// 1 where the lane's chain has a posture.
    pub const fn on(self) -> usize {
        3 * self.n + 1
    }
    pub const fn stride(self) -> usize {
        3 * self.n + 2
    }
}

/// A batch of chains with the same number of links, each with its own lengths, base, pose,
/// joint limits and target, solved together (see the [module docs](self)).
///
/// Chains are added with [`push`](Self::push) and addressed by the index it returns; after
/// [`solve`](Self::solve), [`report`](Self::report), [`angles`](Self::angles),
/// [`end_effector`](Self::end_effector) and [`write_to`](Self::write_to) read the results.
/// Solving again starts from the solved poses.
#[derive(Debug, Clone)]
pub struct ChainBatch {
    layout: Layout,
    len: usize,
    slab: Vec<F>,
    /// The chains' postures, one block per block of `slab`; empty while no chain has one.
    postures: Vec<F>,
}

impl ChainBatch {
    /// The most links a batched chain may have.
    pub const MAX_LINKS: usize = 32;

    /// Chains per block (SIMD lanes).
    pub const LANES: usize = WIDTH;

    /// An empty batch of `links`-link chains.
    ///
    /// # Errors
    /// [`IkError::EmptyChain`] for `links == 0`, [`IkError::InvalidParameter`] for more than
    /// [`MAX_LINKS`](Self::MAX_LINKS).
    ///
    /// ```
    /// use ik::batch::ChainBatch;
    /// assert!(ChainBatch::new(3).is_ok());
    /// assert!(ChainBatch::new(0).is_err());
    /// assert!(ChainBatch::new(33).is_err());
    /// ```
    pub fn new(links: usize) -> Result<Self, IkError> {
        if links == 0 {
            return Err(IkError::EmptyChain);
        }
        if links > Self::MAX_LINKS {
            return Err(IkError::InvalidParameter {
                name: "links",
                value: links as f32,
                expected: "at most 32 links in a batch",
            });
        }
        Ok(Self {
            layout: Layout { n: links },
            len: 0,
            slab: Vec::new(),
            postures: Vec::new(),
        })
    }

    /// An empty batch with room for `chains` chains.
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn with_capacity(links: usize, chains: usize) -> Result<Self, IkError> {
        let mut batch = Self::new(links)?;
        let stride = batch.layout.stride();
        batch.slab.reserve(chains.div_ceil(WIDTH) * stride);
        Ok(batch)
    }

    /// Links per chain.
    #[must_use]
    pub fn links(&self) -> usize {
        self.layout.n
    }

    /// Number of chains.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the batch holds no chain.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Removes every chain, keeping the memory.
    pub fn clear(&mut self) {
        self.len = 0;
        self.slab.clear();
        self.postures.clear();
    }

    /// Adds a copy of `chain` (its lengths, base, pose and limits) with the target its free
    /// end should reach, and returns its index.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] when the chain's link count is not the batch's, and
    /// [`IkError::NonFiniteTarget`].
    pub fn push(&mut self, chain: &Chain, target: Vec2) -> Result<usize, IkError> {
        self.push_with_base(chain, chain.base(), target)
    }

    /// As [`push`](Self::push), with the chain's base moved to `base` (a body that moves
    /// while its hands hold on), without copying the chain first.
    ///
    /// # Errors
    /// As [`push`](Self::push), and [`IkError::NonFiniteBase`].
    pub fn push_with_base(
        &mut self,
        chain: &Chain,
        base: Vec2,
        target: Vec2,
    ) -> Result<usize, IkError> {
        validate_point(base, true)?;
        let n = self.layout.n;
        if chain.len() != n {
            return Err(IkError::CountMismatch {
                what: "links",
                expected: n,
                found: chain.len(),
            });
        }
        validate_point(target, false)?;
        let index = self.len;
        let (block, lane) = (index / WIDTH, index % WIDTH);
        let stride = self.layout.stride();
        if lane == 0 {
            // A new block: every lane starts as a copy of this chain, so the unused lanes
            // of a last, partly filled block solve something harmless.
            self.slab.resize((block + 1) * stride, F::ZERO);
            self.write_lane(block, 0, chain, base, target);
            for field in &mut self.slab[block * stride..] {
                field.0 = [field.0[0]; WIDTH];
            }
        } else {
            self.write_lane(block, lane, chain, base, target);
        }
        self.len += 1;
        if chain.posture().is_some() || !self.postures.is_empty() {
            self.write_posture(index, chain.posture());
        }
        Ok(index)
    }

    /// Gives chain `index` a posture (`None`: none), as
    /// [`Chain::set_posture`](crate::Chain::set_posture) does for one chain. A chain pushed
    /// with a posture keeps it until changed here. Returns `Ok(false)` when there is no such
    /// chain.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] when the posture has another joint count.
    ///
    /// ```
    /// use ik::{Chain, Posture, SolveParams, Solver};
    /// use ik::batch::ChainBatch;
    /// use glam::Vec2;
    ///
    /// let rest = Posture::new(&[0.4, 0.5, 0.5])?;
    /// let mut batch = ChainBatch::new(3)?;
    /// let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0])?;
    /// let target = Vec2::new(1.5, 1.5);
    /// batch.push(&chain, target)?;
    /// assert!(batch.set_posture(0, Some(&rest))?);
    /// batch.solve(Solver::Fabrik, &SolveParams::default())?;
    ///
    /// // The same pose as the scalar solver's with the same posture.
    /// chain.set_posture(Some(rest))?;
    /// Solver::Fabrik.solve(&mut chain, target, &SolveParams::default())?;
    /// assert!(batch.end_effector(0).unwrap().distance(chain.end_effector()) < 1e-4);
    /// for (a, b) in batch.angles(0).unwrap().iter().zip(chain.angles()) {
    ///     assert!((a - b).abs() < 1e-3);
    /// }
    /// # Ok::<(), ik::IkError>(())
    /// ```
    pub fn set_posture(
        &mut self,
        index: usize,
        posture: Option<&crate::Posture>,
    ) -> Result<bool, IkError> {
        if let Some(p) = posture
            && p.len() != self.layout.n
        {
            return Err(IkError::CountMismatch {
                what: "posture angles",
                expected: self.layout.n,
                found: p.len(),
            });
        }
        if index >= self.len {
            return Ok(false);
        }
        if posture.is_some() || !self.postures.is_empty() {
            self.write_posture(index, posture);
        }
        Ok(true)
    }

    /// Writes chain `index`'s posture, making room for every block's first.
    fn write_posture(&mut self, index: usize, posture: Option<&crate::Posture>) {
        let lay = PostureLayout { n: self.layout.n };
        let blocks = self.slab.len() / self.layout.stride();
        self.postures.resize(blocks * lay.stride(), F::ZERO);
        let (block, lane) = (index / WIDTH, index % WIDTH);
        let p = &mut self.postures[block * lay.stride()..(block + 1) * lay.stride()];
        let Some(posture) = posture else {
            for field in p.iter_mut() {
                field.0[lane] = 0.0;
            }
            return;
        };
        for (j, (&rest, &weight)) in posture.rest().iter().zip(posture.weights()).enumerate() {
            let (sin, cos) = rest.sin_cos();
            p[lay.rest_re(j)].0[lane] = cos;
            p[lay.rest_im(j)].0[lane] = sin;
            p[lay.weight(j)].0[lane] = weight;
        }
        p[lay.bend()].0[lane] = match posture.bend() {
            None => 0.0,
            Some(crate::Elbow::Positive) => 1.0,
            Some(crate::Elbow::Negative) => -1.0,
        };
        p[lay.on()].0[lane] = 1.0;
    }

    /// Moves every chain with a posture to its rest pose, inside its limits: where an
    /// iterative solve starts (the scalar `start_at_rest`).
    fn start_at_rest(&mut self) {
        let (lay, plain) = (self.layout, PostureLayout { n: self.layout.n });
        for (s, p) in self
            .slab
            .chunks_exact_mut(lay.stride())
            .zip(self.postures.chunks_exact(plain.stride()))
        {
            for lane in 0..WIDTH {
                if p[plain.on()].0[lane] == 0.0 {
                    continue;
                }
                for j in 0..lay.n {
                    let rest = p[plain.rest_im(j)].0[lane].atan2(p[plain.rest_re(j)].0[lane]);
                    let limit = (s[lay.mode(j)].0[lane] != 0.0).then(|| JointLimit {
                        min: s[lay.min(j)].0[lane],
                        max: s[lay.max(j)].0[lane],
                    });
                    let (sin, cos) = crate::chain::constrain(limit, rest).sin_cos();
                    s[lay.rot_re(j)].0[lane] = cos;
                    s[lay.rot_im(j)].0[lane] = sin;
                }
            }
        }
    }

    fn write_lane(&mut self, block: usize, lane: usize, chain: &Chain, base: Vec2, target: Vec2) {
        let lay = self.layout;
        let s = &mut self.slab[block * lay.stride()..(block + 1) * lay.stride()];
        for (j, ((&length, &angle), &limit)) in chain
            .lengths()
            .iter()
            .zip(chain.angles())
            .zip(chain.limits())
            .enumerate()
        {
            s[lay.length(j)].0[lane] = length;
            let (sin, cos) = angle.sin_cos();
            s[lay.rot_re(j)].0[lane] = cos;
            s[lay.rot_im(j)].0[lane] = sin;
            let (mode, min, max) = match limit {
                None => (0.0, -std::f32::consts::PI, std::f32::consts::PI),
                Some(JointLimit { min, max }) => {
                    let mode = if max - min <= std::f32::consts::PI {
                        1.0
                    } else {
                        2.0
                    };
                    (mode, min, max)
                }
            };
            // A free joint's arc is the whole turn: its ends are exactly (-1, 0) and its
            // middle (1, 0), without the sines.
            let rotations = if limit.is_some() {
                [min.sin_cos(), max.sin_cos(), (0.5 * (min + max)).sin_cos()]
            } else {
                [(0.0, -1.0), (0.0, -1.0), (0.0, 1.0)]
            };
            for ((re, im), (sin, cos)) in [
                (lay.lo_re(j), lay.lo_im(j)),
                (lay.hi_re(j), lay.hi_im(j)),
                (lay.mid_re(j), lay.mid_im(j)),
            ]
            .into_iter()
            .zip(rotations)
            {
                s[re].0[lane] = cos;
                s[im].0[lane] = sin;
            }
            s[lay.mode(j)].0[lane] = mode;
            s[lay.min(j)].0[lane] = min;
            s[lay.max(j)].0[lane] = max;
        }
        s[lay.base_x()].0[lane] = base.x;
        s[lay.base_y()].0[lane] = base.y;
        s[lay.target_x()].0[lane] = target.x;
        s[lay.target_y()].0[lane] = target.y;
        for field in [lay.iterations(), lay.restarts(), lay.stalls()] {
            s[field].0[lane] = 0.0;
        }
        // Until it is solved, a chain reports where it stands.
        let distance = chain.end_effector().distance(target + chain.base() - base);
        s[lay.distance()].0[lane] = distance;
        s[lay.reached()].0[lane] = 0.0;
    }

    fn lane(&self, index: usize) -> Option<(&[F], usize)> {
        (index < self.len).then(|| {
            let stride = self.layout.stride();
            let block = index / WIDTH;
            (
                &self.slab[block * stride..(block + 1) * stride],
                index % WIDTH,
            )
        })
    }

    /// Changes the target of chain `index`. Returns `Ok(false)` when there is no such chain.
    ///
    /// # Errors
    /// [`IkError::NonFiniteTarget`].
    pub fn set_target(&mut self, index: usize, target: Vec2) -> Result<bool, IkError> {
        validate_point(target, false)?;
        if index >= self.len {
            return Ok(false);
        }
        let lay = self.layout;
        let block = index / WIDTH;
        let s = &mut self.slab[block * lay.stride()..(block + 1) * lay.stride()];
        s[lay.target_x()].0[index % WIDTH] = target.x;
        s[lay.target_y()].0[index % WIDTH] = target.y;
        Ok(true)
    }

    /// The target of chain `index`.
    #[must_use]
    pub fn target(&self, index: usize) -> Option<Vec2> {
        let lay = self.layout;
        self.lane(index)
            .map(|(s, l)| Vec2::new(s[lay.target_x()].0[l], s[lay.target_y()].0[l]))
    }

    /// Solves every chain with `solver`, one thread, from the chains' current poses (see
    /// [`Solver::solve`]).
    ///
    /// # Errors
    /// [`IkError::InvalidParameter`] for bad `params`, and
    /// [`IkError::ClosedFormNeedsTwoLinks`].
    pub fn solve(&mut self, solver: Solver, params: &SolveParams) -> Result<(), IkError> {
        self.check(solver, params)?;
        if !self.postures.is_empty() && solver.is_iterative() {
            self.start_at_rest();
        }
        kernel::solve_slab(&mut self.slab, self.layout, solver, params);
        self.settle(solver, params);
        Ok(())
    }

    /// A posture's work after a solve or plain iterations, where some chain has one.
    fn settle(&mut self, solver: Solver, params: &SolveParams) {
        if !self.postures.is_empty() {
            kernel::settle_slab(&mut self.slab, &self.postures, self.layout, solver, params);
        }
    }

    /// As [`solve`](Self::solve), with the blocks spread over rayon's thread pool. The
    /// results are identical to `solve`'s whatever the number of threads.
    ///
    /// # Errors
    /// As [`solve`](Self::solve).
    #[cfg(feature = "rayon")]
    pub fn solve_parallel(&mut self, solver: Solver, params: &SolveParams) -> Result<(), IkError> {
        use rayon::prelude::*;
        self.check(solver, params)?;
        if !self.postures.is_empty() && solver.is_iterative() {
            self.start_at_rest();
        }
        let layout = self.layout;
        // A few blocks per task keeps the scheduling cost small beside the work.
        let per_task = 4 * layout.stride();
        self.slab
            .par_chunks_mut(per_task)
            .for_each(|chunk| kernel::solve_slab(chunk, layout, solver, params));
        self.settle_parallel(solver, params);
        Ok(())
    }

    /// [`settle`](Self::settle) with the blocks spread over rayon's thread pool.
    #[cfg(feature = "rayon")]
    fn settle_parallel(&mut self, solver: Solver, params: &SolveParams) {
        use rayon::prelude::*;
        if self.postures.is_empty() {
            return;
        }
        let layout = self.layout;
        let (per_task, per_posture) = (
            4 * layout.stride(),
            4 * PostureLayout { n: layout.n }.stride(),
        );
        self.slab
            .par_chunks_mut(per_task)
            .zip(self.postures.par_chunks(per_posture))
            .for_each(|(chunk, p)| kernel::settle_slab(chunk, p, layout, solver, params));
    }

    /// Runs exactly `iterations` plain iterations of `solver` on every chain, one thread, from
    /// the chains' current poses: the textbook update alone, with no convergence test,
    /// restart, best-pose tracking or line search, for a fixed per-frame budget (see
    /// [`Solver::iterate`], whose results these equal to rounding). This is the fast path:
    /// every lane runs the same instructions, and FABRIK carries its joint positions from one
    /// pass to the next. The closed form is solved as by [`solve`](Self::solve).
    ///
    /// # Errors
    /// As [`solve`](Self::solve).
    ///
    /// ```
    /// use ik::{Chain, SolveParams, Solver};
    /// use ik::batch::ChainBatch;
    /// use glam::Vec2;
    ///
    /// let mut batch = ChainBatch::new(3)?;
    /// for k in 0..40 {
    ///     let chain = Chain::straight(Vec2::new(k as f32, 0.0), &[1.0, 1.0, 1.0])?;
    ///     batch.push(&chain, Vec2::new(k as f32 + 1.0, 1.5))?;
    /// }
    /// batch.iterate(Solver::Fabrik, 20, &SolveParams::default())?;
    /// let mut chain = Chain::straight(Vec2::new(7.0, 0.0), &[1.0, 1.0, 1.0])?;
    /// Solver::Fabrik.iterate(&mut chain, Vec2::new(8.0, 1.5), 20, &SolveParams::default())?;
    /// assert!(batch.end_effector(7).unwrap().distance(chain.end_effector()) < 1e-4);
    /// assert_eq!(batch.report(7).unwrap().iterations, 20);
    /// # Ok::<(), ik::IkError>(())
    /// ```
    pub fn iterate(
        &mut self,
        solver: Solver,
        iterations: u32,
        params: &SolveParams,
    ) -> Result<(), IkError> {
        if solver == Solver::ClosedForm {
            return self.solve(solver, params);
        }
        self.check(solver, params)?;
        let prefetch = self.prefetches();
        kernel::iterate_slab(
            &mut self.slab,
            self.layout,
            solver,
            iterations,
            params,
            prefetch,
        );
        self.settle(solver, params);
        Ok(())
    }

    /// As [`iterate`](Self::iterate), with the blocks spread over rayon's thread pool; the
    /// results are identical to `iterate`'s whatever the number of threads.
    ///
    /// # Errors
    /// As [`solve`](Self::solve).
    #[cfg(feature = "rayon")]
    pub fn iterate_parallel(
        &mut self,
        solver: Solver,
        iterations: u32,
        params: &SolveParams,
    ) -> Result<(), IkError> {
        use rayon::prelude::*;
        if solver == Solver::ClosedForm {
            return self.solve_parallel(solver, params);
        }
        self.check(solver, params)?;
        let (layout, prefetch) = (self.layout, self.prefetches());
        let per_task = 4 * layout.stride();
        self.slab.par_chunks_mut(per_task).for_each(|chunk| {
            kernel::iterate_slab(chunk, layout, solver, iterations, params, prefetch);
        });
        self.settle_parallel(solver, params);
        Ok(())
    }

    /// Whether plain iterations ask for blocks' fields ahead of their turn: not for a
    /// batch the second-level cache holds.
    fn prefetches(&self) -> bool {
        self.slab.len() > kernel::Ahead::SMALL_BATCH
    }

    fn check(&self, solver: Solver, params: &SolveParams) -> Result<(), IkError> {
        params.validate()?;
        if solver == Solver::ClosedForm && self.layout.n != 2 {
            return Err(IkError::ClosedFormNeedsTwoLinks {
                links: self.layout.n,
            });
        }
        Ok(())
    }

    /// What the last solve did for chain `index` (`None` for no such chain). Before the
    /// chain's first solve: no iterations, not reached, and the distance from where it
    /// stands to its target.
    #[must_use]
    pub fn report(&self, index: usize) -> Option<SolveReport> {
        let lay = self.layout;
        let (s, l) = self.lane(index)?;
        let end = self.end_effector(index)?;
        Some(SolveReport {
            iterations: s[lay.iterations()].0[l].to_bits(),
            restarts: s[lay.restarts()].0[l].to_bits(),
            stalls: s[lay.stalls()].0[l].to_bits(),
            distance: s[lay.distance()].0[l],
            reached: s[lay.reached()].0[l] != 0.0,
            end,
        })
    }

    /// The joint angles of chain `index` (relative, as [`Chain::angles`]).
    #[must_use]
    pub fn angles(&self, index: usize) -> Option<Vec<f32>> {
        let mut out = vec![0.0; self.layout.n];
        self.angles_into(index, &mut out).then_some(out)
    }

    /// Writes the joint angles of chain `index` into `out` (one per link); `false` when
    /// there is no such chain or `out` has the wrong length.
    pub fn angles_into(&self, index: usize, out: &mut [f32]) -> bool {
        let lay = self.layout;
        let Some((s, l)) = self.lane(index) else {
            return false;
        };
        if out.len() != lay.n {
            return false;
        }
        for (j, o) in out.iter_mut().enumerate() {
            let r = Vec2::new(s[lay.rot_re(j)].0[l], s[lay.rot_im(j)].0[l]);
            *o = if s[lay.mode(j)].0[l] == 0.0 {
                r.y.atan2(r.x)
            } else {
                // Measured from the middle of the limits, so the angle lies in [min, max].
                let m = Vec2::new(s[lay.mid_re(j)].0[l], s[lay.mid_im(j)].0[l]);
                let mid = 0.5 * (s[lay.min(j)].0[l] + s[lay.max(j)].0[l]);
                (mid + m.perp_dot(r).atan2(m.dot(r))).clamp(s[lay.min(j)].0[l], s[lay.max(j)].0[l])
            };
        }
        true
    }

    /// Sets `chain`'s angles to those of batch chain `index` (the chain it was pushed from,
    /// typically). Returns `Ok(false)` when there is no such chain.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] when `chain` has another link count.
    pub fn write_to(&self, index: usize, chain: &mut Chain) -> Result<bool, IkError> {
        let mut angles = [0.0_f32; Self::MAX_LINKS];
        let angles = &mut angles[..self.layout.n];
        if !self.angles_into(index, angles) {
            return Ok(false);
        }
        chain.set_angles(angles)?;
        Ok(true)
    }

    /// Forward kinematics of chain `index`: its base, every joint and the free end, in
    /// world coordinates. No trigonometry.
    #[must_use]
    pub fn joint_positions(&self, index: usize) -> Option<Vec<Vec2>> {
        let mut out = Vec::with_capacity(self.layout.n + 1);
        self.forward(index, |p| out.push(p))?;
        Some(out)
    }

    /// The free end of chain `index`, in world coordinates.
    #[must_use]
    pub fn end_effector(&self, index: usize) -> Option<Vec2> {
        self.forward(index, |_| {})
    }

    /// Visits the base and every joint of chain `index` in order; returns the free end.
    fn forward(&self, index: usize, mut visit: impl FnMut(Vec2)) -> Option<Vec2> {
        let lay = self.layout;
        let (s, l) = self.lane(index)?;
        let mut p = Vec2::new(s[lay.base_x()].0[l], s[lay.base_y()].0[l]);
        let mut u = Vec2::X;
        visit(p);
        for j in 0..lay.n {
            let r = Vec2::new(s[lay.rot_re(j)].0[l], s[lay.rot_im(j)].0[l]);
            u = u.rotate(r);
            p += u * s[lay.length(j)].0[l];
            visit(p);
        }
        Some(p)
    }
}
