//! The solvers, one file each, behind the [`Solver`] enum.
//!
//! Iterative solvers share one driver: it runs a solver's iteration until the free end is
//! within tolerance, detects a stalled solve (a bad local minimum, report figure 12, or a
//! singular pose where the update vanishes) and restarts deterministically from a mirrored
//! pose, then from sampled poses, keeping the best pose found.

use glam::Vec2;

use crate::chain::{end_local, fk_local, inner_reach, validate_point};
use crate::maths::{AIM_AHEAD, Gram, HALVINGS, ON_LIMIT, Scalar, ratio_or_zero};
use crate::{Chain, IkError, JointLimit, Posture};

pub mod ccd;
pub mod closed_form;
pub mod dls;
pub mod fabrik;
pub mod jacobian_transpose;
pub mod pseudo_inverse;

/// Which way a two-link chain bends, for the closed-form solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Elbow {
    /// The second joint's angle is positive (counter-clockwise bend).
    #[default]
    Positive,
    /// The second joint's angle is negative (clockwise bend).
    Negative,
}

impl Elbow {
    /// The other bend.
    #[inline]
    #[must_use]
    pub fn flipped(self) -> Self {
        match self {
            Self::Positive => Self::Negative,
            Self::Negative => Self::Positive,
        }
    }
}

/// An inverse-kinematics solver.
///
/// ```
/// use ik::{Chain, Solver, SolveParams};
/// use glam::Vec2;
///
/// for solver in Solver::ALL {
///     let mut chain = Chain::new(Vec2::ZERO, &[1.0, 1.0], &[0.3, 0.3]).unwrap();
///     let report = solver.solve(&mut chain, Vec2::new(1.2, 0.8), &SolveParams::default()).unwrap();
///     assert!(report.reached, "{solver} failed: {report:?}");
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Solver {
    /// Exact atan2/acos solution for two links ([`closed_form`]).
    ClosedForm,
    /// Gradient descent along `Jᵀe` with Buss's optimal step ([`jacobian_transpose`]).
    JacobianTranspose,
    /// Gauss-Newton with `Jᵀ(JJᵀ)⁻¹` ([`pseudo_inverse`]).
    PseudoInverse,
    /// Damped least squares, `Jᵀ(JJᵀ + λ²I)⁻¹` ([`dls`]).
    DampedLeastSquares,
    /// Cyclic coordinate descent ([`ccd`]).
    Ccd,
    /// Forward and backward reaching IK ([`fabrik`]).
    Fabrik,
}

impl Solver {
    /// Every solver, in a stable order (for pickers and tests).
    pub const ALL: [Self; 6] = [
        Self::ClosedForm,
        Self::JacobianTranspose,
        Self::PseudoInverse,
        Self::DampedLeastSquares,
        Self::Ccd,
        Self::Fabrik,
    ];

    /// A short stable identifier: `closed_form`, `jacobian_transpose`, `pseudo_inverse`,
    /// `dls`, `ccd`, `fabrik`. [`str::parse`] reads it back.
    ///
    /// ```
    /// use ik::Solver;
    /// for s in Solver::ALL {
    ///     assert_eq!(s.id().parse::<Solver>().unwrap(), s);
    /// }
    /// ```
    #[must_use]
    pub fn id(self) -> &'static str {
        match self {
            Self::ClosedForm => "closed_form",
            Self::JacobianTranspose => "jacobian_transpose",
            Self::PseudoInverse => "pseudo_inverse",
            Self::DampedLeastSquares => "dls",
            Self::Ccd => "ccd",
            Self::Fabrik => "fabrik",
        }
    }

    /// A human-readable name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::ClosedForm => "Closed form (2 links)",
            Self::JacobianTranspose => "Jacobian transpose",
            Self::PseudoInverse => "Pseudo-inverse",
            Self::DampedLeastSquares => "Damped least squares",
            Self::Ccd => "CCD",
            Self::Fabrik => "FABRIK",
        }
    }

    /// Whether the solver can solve a chain of `links` links (the closed form needs 2).
    #[must_use]
    pub fn fits(self, links: usize) -> bool {
        match self {
            Self::ClosedForm => links == 2,
            _ => links >= 1,
        }
    }

    /// Whether the solver iterates (all but the closed form).
    #[must_use]
    pub fn is_iterative(self) -> bool {
        self != Self::ClosedForm
    }

    /// Solves `chain` so that its free end reaches `target` (world coordinates), starting
    /// from its current pose, and leaves it in the solved pose. An unreachable target leaves
    /// the chain as close as the solver got, reported as not reached.
    ///
    /// # Errors
    /// [`IkError::NonFiniteTarget`], [`IkError::InvalidParameter`] for bad `params`, and
    /// [`IkError::ClosedFormNeedsTwoLinks`].
    pub fn solve(
        self,
        chain: &mut Chain,
        target: Vec2,
        params: &SolveParams,
    ) -> Result<SolveReport, IkError> {
        validate_point(target, false)?;
        params.validate()?;
        let base = chain.base();
        let local = target - base;
        let (links, angles) = chain.split_mut();
        let mut report = if self == Self::ClosedForm {
            closed_form::solve(links, angles, local, params)?
        } else {
            if let Some(posture) = links.posture {
                start_at_rest(links, angles, posture);
            }
            let mut report = drive(self, links, angles, local, params);
            settle(links, angles, local, params, &mut report);
            report
        };
        report.end += base;
        Ok(report)
    }

    /// Runs exactly `iterations` plain iterations of the solver on `chain` towards `target`
    /// (world coordinates) and leaves it in the last pose: the textbook update and nothing
    /// else, for a fixed per-frame budget. There is no convergence test, no stall detection
    /// or restart, no best-pose tracking and no line search:
    ///
    /// - FABRIK: one backward and forward pass per iteration;
    /// - CCD: one sweep from the free end to the base (no pattern move);
    /// - Jacobian transpose: the step `α Jᵀe` with Buss's `α`;
    /// - damped least squares and pseudo-inverse: `Jᵀ(JJᵀ + λ²I)⁻¹e` (λ = 0 for the
    ///   pseudo-inverse) towards at most a quarter of the reach ahead, or the transpose
    ///   step where that matrix is singular.
    ///
    /// Every step is scaled so that no joint turns more than `params.max_step`, and every
    /// joint is kept in its limits; the Jacobian solvers aim at the closest reachable point
    /// as [`Solver::solve`] does. A chain with a [`Posture`] then takes
    /// `params.settle_iterations` settle steps towards its rest pose (see [`crate::posture`]),
    /// counted in the report's iterations. The closed form is not iterative: it is solved as by
    /// [`Solver::solve`]. [`ChainBatch::iterate`](crate::batch::ChainBatch::iterate) runs the
    /// same iterations on many chains at once.
    ///
    /// # Errors
    /// As [`Solver::solve`].
    ///
    /// ```
    /// use ik::{Chain, Solver, SolveParams};
    /// use glam::Vec2;
    /// let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
    /// let report = Solver::Fabrik.iterate(&mut chain, Vec2::new(1.0, 2.0), 20, &SolveParams::default()).unwrap();
    /// assert_eq!(report.iterations, 20);
    /// assert!(report.distance < 1e-3);
    /// ```
    pub fn iterate(
        self,
        chain: &mut Chain,
        target: Vec2,
        iterations: u32,
        params: &SolveParams,
    ) -> Result<SolveReport, IkError> {
        if self == Self::ClosedForm {
            return self.solve(chain, target, params);
        }
        validate_point(target, false)?;
        params.validate()?;
        let base = chain.base();
        let local = target - base;
        let (links, angles) = chain.split_mut();
        let (aim, _) = aim_of(self, links, local);
        let mut scratch = Scratch::default();
        for _ in 0..iterations {
            plain_iteration(self, links, angles, aim, params, &mut scratch);
        }
        let end = end_local(links.lengths, angles);
        let distance = end.distance(local);
        let mut report = SolveReport {
            iterations,
            restarts: 0,
            stalls: 0,
            distance,
            reached: distance <= params.tolerance * links.reach(),
            end,
        };
        settle(links, angles, local, params, &mut report);
        report.end += base;
        Ok(report)
    }

    /// One animation step towards `target`: solves a copy of the chain from its current
    /// pose, then moves the chain towards that solution at no more than `max_speed`
    /// rad/s for `dt` seconds (see [`Chain::step_towards`]). Returns the report of the
    /// solve (the goal pose) and whether the chain has arrived at it.
    ///
    /// # Errors
    /// As [`Solver::solve`] and [`Chain::step_towards`].
    ///
    /// ```
    /// use ik::{Chain, Solver, SolveParams};
    /// use glam::Vec2;
    /// let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
    /// let target = Vec2::new(0.5, 2.0);
    /// let mut frames = 0;
    /// while !Solver::Fabrik.step(&mut chain, target, &SolveParams::default(), 3.0, 1.0 / 60.0).unwrap().1 {
    ///     frames += 1;
    ///     assert!(frames < 600);
    /// }
    /// assert!(chain.end_effector().distance(target) < 1e-3);
    /// ```
    pub fn step(
        self,
        chain: &mut Chain,
        target: Vec2,
        params: &SolveParams,
        max_speed: f32,
        dt: f32,
    ) -> Result<(SolveReport, bool), IkError> {
        let mut goal = chain.clone();
        let report = self.solve(&mut goal, target, params)?;
        let arrived = chain.step_towards(goal.angles(), max_speed, dt)?;
        Ok((report, arrived))
    }
}

impl std::fmt::Display for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing a [`Solver`] from an unknown identifier.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown solver `{0}`; expected one of closed_form, jacobian_transpose, pseudo_inverse, dls, ccd, fabrik"
)]
pub struct UnknownSolver(pub String);

impl std::str::FromStr for Solver {
    type Err = UnknownSolver;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|solver| solver.id() == s)
            .ok_or_else(|| UnknownSolver(s.to_owned()))
    }
}

/// Parameters of a solve. Build with struct update syntax:
/// `SolveParams { max_iterations: 50, ..Default::default() }`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct SolveParams {
    /// Iterations per attempt; each restart gets as many again (default: `200`).
    pub max_iterations: u32,
    /// The target counts as reached within `tolerance * reach` of the free end, where
    /// `reach` is the chain's total length (default: `1e-4`).
    pub tolerance: f32,
    /// How many deterministic restarts a stalled solve may make (default: `8`).
    pub max_restarts: u32,
    /// A solve is stalled when the distance to the target shrinks by less than 1% over this
    /// many iterations (default: `24`).
    pub stall_window: u32,
    /// Which bend the closed form prefers; the other is used when joint limits exclude it
    /// (default: [`Elbow::Positive`]).
    pub elbow: Elbow,
    /// Damped least squares' damping `λ`, as a fraction of the chain's reach
    /// (default: `0.05`).
    pub damping: f32,
    /// The most any joint turns in one iteration of a Jacobian solver, in radians; larger
    /// steps are scaled down to keep the linearisation valid (default: `0.5`).
    pub max_step: f32,
    /// Settle steps towards the rest pose after an iterative solve, for a chain with a
    /// [`Posture`] (see [`crate::posture`]); ignored without one (default: `8`).
    pub settle_iterations: u32,
}

impl Default for SolveParams {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-4,
            max_restarts: 8,
            stall_window: 24,
            elbow: Elbow::Positive,
            damping: 0.05,
            max_step: 0.5,
            settle_iterations: 8,
        }
    }
}

impl SolveParams {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`IkError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), IkError> {
        let positive = |name: &'static str, value: f32| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(IkError::InvalidParameter {
                    name,
                    value,
                    expected: "finite and > 0",
                })
            }
        };
        if self.max_iterations == 0 {
            return Err(IkError::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                expected: ">= 1",
            });
        }
        if self.stall_window == 0 {
            return Err(IkError::InvalidParameter {
                name: "stall_window",
                value: 0.0,
                expected: ">= 1",
            });
        }
        positive("tolerance", self.tolerance)?;
        positive("damping", self.damping)?;
        positive("max_step", self.max_step)
    }
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveReport {
    /// Iterations run, over all attempts (1 for the closed form).
    pub iterations: u32,
    /// Restarts made after a stall.
    pub restarts: u32,
    /// Stalls detected (a restart follows each, while restarts remain).
    pub stalls: u32,
    /// Final distance from the free end to the target.
    pub distance: f32,
    /// Whether `distance <= tolerance * reach`.
    pub reached: bool,
    /// The free end, in world coordinates; equal to forward kinematics of the final pose.
    pub end: Vec2,
}

/// The fixed parts of a chain, borrowed by the solvers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Links<'a> {
    pub lengths: &'a [f32],
    pub limits: &'a [Option<JointLimit>],
    pub posture: Option<&'a Posture>,
}

impl Links<'_> {
    pub fn reach(&self) -> f32 {
        self.lengths.iter().sum()
    }
}

/// Reusable buffers for one solve.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    pub positions: Vec<Vec2>,
    pub columns: Vec<Vec2>,
    pub step: Vec<f32>,
    /// Solver history carried between iterations (conjugate directions, pattern moves);
    /// cleared on a restart.
    pub gradient: Vec<f32>,
    pub direction: Vec<f32>,
    pub anchor: Vec<f32>,
    pub saved: Vec<f32>,
    pub history_steps: u32,
}

impl Scratch {
    /// Forgets what earlier iterations left, for a fresh start.
    pub fn clear_history(&mut self) {
        self.gradient.clear();
        self.direction.clear();
        self.anchor.clear();
        self.history_steps = 0;
    }
}

fn iterate(
    solver: Solver,
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    params: &SolveParams,
    scratch: &mut Scratch,
) {
    match solver {
        Solver::JacobianTranspose => {
            jacobian_transpose::iterate(links, angles, target, params, scratch);
        }
        Solver::PseudoInverse => pseudo_inverse::iterate(links, angles, target, params, scratch),
        Solver::DampedLeastSquares | Solver::ClosedForm => {
            dls::iterate(links, angles, target, params, scratch);
        }
        Solver::Ccd => ccd::iterate(links, angles, target, scratch),
        Solver::Fabrik => fabrik::iterate(links, angles, target, scratch),
    }
}

/// The iterative driver: iterations, convergence, stall detection and restarts.
///
/// For the Jacobian solvers, a target outside the annulus `[inner reach, reach]` is
/// replaced by its projection onto the annulus: the closest the free end can get, as a
/// stretched or folded chain. Chasing the unreachable point itself makes them crawl (the
/// error is radial and the chain can barely move that way). CCD and FABRIK stretch towards
/// far targets by construction. The report gives the distance to the real target.
pub(crate) fn drive(
    solver: Solver,
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    params: &SolveParams,
) -> SolveReport {
    let tolerance = params.tolerance * links.reach();
    let (aim, floor) = aim_of(solver, links, target);
    let excess = |angles: &[f32]| end_local(links.lengths, angles).distance(aim) - floor;
    let mut scratch = Scratch::default();
    let mut best = angles.to_vec();
    let mut best_excess = excess(angles);
    let mut iterations = 0;
    let mut restarts = 0;
    let mut stalls = 0;
    let mut current = best_excess;
    loop {
        let mut window_start = current;
        let mut stalled = false;
        for i in 0..params.max_iterations {
            if current <= tolerance {
                break;
            }
            iterate(solver, links, angles, aim, params, &mut scratch);
            iterations += 1;
            current = excess(angles);
            if current < best_excess {
                best_excess = current;
                best.copy_from_slice(angles);
            }
            // Less than 1% progress over a window is a stall worth a restart.
            if (i + 1) % params.stall_window == 0 {
                if current > 0.99 * window_start {
                    stalled = true;
                    break;
                }
                window_start = current;
            }
        }
        if best_excess <= tolerance {
            break;
        }
        if stalled {
            stalls += 1;
        }
        if restarts >= params.max_restarts {
            break;
        }
        restart_pose(links, angles, aim, restarts);
        scratch.clear_history();
        restarts += 1;
        current = excess(angles);
    }
    angles.copy_from_slice(&best);
    let end = end_local(links.lengths, angles);
    let distance = end.distance(target);
    SolveReport {
        iterations,
        restarts,
        stalls,
        distance,
        reached: distance <= tolerance,
        end,
    }
}

/// Where a solver aims for `target`, and the least distance to it without joint limits.
///
/// For the Jacobian solvers, a target outside the annulus `[inner reach, reach]` is replaced
/// by its projection onto the annulus (the floor is then 0); CCD and FABRIK aim at the target
/// itself, whose floor is its distance outside the annulus.
fn aim_of(solver: Solver, links: Links<'_>, target: Vec2) -> (Vec2, f32) {
    let reach = links.reach();
    let inner = inner_reach(links.lengths);
    let r = target.length();
    let jacobian_based = matches!(
        solver,
        Solver::JacobianTranspose | Solver::PseudoInverse | Solver::DampedLeastSquares
    );
    let inside = r <= reach && r >= inner;
    if !jacobian_based || inside || r == 0.0 {
        // The solve is judged by its excess over the floor, so an unreachable target is
        // done once the chain is stretched.
        (target, (r - reach).max(inner - r).max(0.0))
    } else {
        (target * (reach.min(r.max(inner)) / r), 0.0)
    }
}

/// One plain iteration for [`Solver::iterate`]: the update alone (see there).
fn plain_iteration(
    solver: Solver,
    links: Links<'_>,
    angles: &mut [f32],
    aim: Vec2,
    params: &SolveParams,
    scratch: &mut Scratch,
) {
    match solver {
        Solver::Fabrik => fabrik::iterate(links, angles, aim, scratch),
        Solver::Ccd => ccd::sweep(links, angles, aim, scratch),
        Solver::JacobianTranspose => {
            let e = jacobian(links, angles, aim, scratch);
            transpose_step(e, scratch);
            apply_plain_step(links, angles, params.max_step, scratch);
        }
        Solver::DampedLeastSquares | Solver::PseudoInverse | Solver::ClosedForm => {
            let e = jacobian(links, angles, aim, scratch);
            let reach = links.reach();
            let lambda_sq = if solver == Solver::PseudoInverse {
                0.0
            } else {
                (params.damping * reach).powi(2)
            };
            if !damped_step(e.clamp_length_max(AIM_AHEAD * reach), lambda_sq, scratch) {
                transpose_step(e, scratch);
            }
            apply_plain_step(links, angles, params.max_step, scratch);
        }
    }
}

/// Applies `scratch.step`, scaled so that no joint turns more than `max_step`, moving every
/// angle into its limits (no line search).
fn apply_plain_step(links: Links<'_>, angles: &mut [f32], max_step: f32, scratch: &Scratch) {
    use crate::chain::constrain;
    let largest = scratch.step.iter().fold(0.0_f32, |m, s| m.max(s.abs()));
    let scale = if largest > max_step {
        max_step / largest
    } else {
        1.0
    };
    for ((a, &s), &l) in angles.iter_mut().zip(&scratch.step).zip(links.limits) {
        *a = constrain(l, *a + s * scale);
    }
}

/// A deterministic fresh start: the first restart mirrors the current pose across the
/// line from the base to the target (the other "elbow" of the whole chain); later ones
/// sample each joint from a fixed sequence (SplitMix64 seeded by the attempt number).
fn restart_pose(links: Links<'_>, angles: &mut [f32], target: Vec2, attempt: u32) {
    use crate::chain::constrain;
    if attempt == 0 {
        let axis = target.y.atan2(target.x);
        for (i, (a, &l)) in angles.iter_mut().zip(links.limits).enumerate() {
            let mirrored = if i == 0 { 2.0 * axis - *a } else { -*a };
            *a = constrain(l, mirrored);
        }
        return;
    }
    let mut state = 0x9E37_79B9_7F4A_7C15_u64.wrapping_mul(u64::from(attempt) + 1);
    for (a, &l) in angles.iter_mut().zip(links.limits) {
        let u = split_mix(&mut state);
        *a = match l {
            Some(limit) => limit.min + (limit.max - limit.min) * u,
            None => std::f32::consts::PI * (2.0 * u - 1.0),
        };
    }
}

/// SplitMix64 (Steele, Lea and Flood 2014) mapped to `[0, 1)`.
pub(crate) fn split_mix(state: &mut u64) -> f32 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 40) as f32 / (1u64 << 24) as f32
}

/// The columns of the free end's Jacobian, `ẑ × (end - pᵢ)`, with the columns of joints
/// that sit on a limit and would be pushed past it by the error `e` zeroed (the active
/// set of projected gradient descent). Also returns the error `target - end`.
pub(crate) fn jacobian(
    links: Links<'_>,
    angles: &[f32],
    target: Vec2,
    scratch: &mut Scratch,
) -> Vec2 {
    fk_local(links.lengths, angles, &mut scratch.positions);
    let end = scratch.positions[links.lengths.len()];
    let e = target - end;
    scratch.columns.clear();
    for (i, (&a, &l)) in angles.iter().zip(links.limits).enumerate() {
        let column = (end - scratch.positions[i]).perp();
        let blocked = l.is_some_and(|limit| {
            let g = column.dot(e);
            (g > 0.0 && a >= limit.max - ON_LIMIT) || (g < 0.0 && a <= limit.min + ON_LIMIT)
        });
        scratch
            .columns
            .push(if blocked { Vec2::ZERO } else { column });
    }
    e
}

/// The Jacobian columns and error as [`jacobian`] gives them, and the error clamped to
/// [`AIM_AHEAD`] of the reach: what the Gauss-Newton steps aim at.
pub(crate) fn aimed_error(
    links: Links<'_>,
    angles: &[f32],
    target: Vec2,
    scratch: &mut Scratch,
) -> (Vec2, Vec2) {
    let e = jacobian(links, angles, target, scratch);
    (e, e.clamp_length_max(AIM_AHEAD * links.reach()))
}

/// Applies `scratch.step` (one entry per joint), scaled down so that no joint turns by more
/// than `max_step`, moving every angle into its limits. The linearised step can overshoot
/// (a far target makes the free end swing past it), so the step is halved until it brings
/// the free end closer than `error` (backtracking line search); after [`HALVINGS`] halvings the pose
/// is left as it was and `false` returned.
pub(crate) fn apply_step(
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    error: f32,
    max_step: f32,
    scratch: &mut Scratch,
) -> bool {
    use crate::chain::constrain;
    let largest = scratch.step.iter().fold(0.0_f32, |m, s| m.max(s.abs()));
    let mut scale = if largest > max_step {
        max_step / largest
    } else {
        1.0
    };
    scratch.saved.clear();
    scratch.saved.extend_from_slice(angles);
    for _ in 0..HALVINGS {
        for ((a, (&old, &s)), &l) in angles
            .iter_mut()
            .zip(scratch.saved.iter().zip(&scratch.step))
            .zip(links.limits)
        {
            *a = constrain(l, old + s * scale);
        }
        if end_local(links.lengths, angles).distance(target) < error {
            return true;
        }
        scale *= 0.5;
    }
    angles.copy_from_slice(&scratch.saved);
    false
}

/// `Jᵀ (JJᵀ + λ²I)⁻¹ e` into `scratch.step`, with the 2x2 inverse in closed form.
/// Returns `false` (and leaves no step) when the matrix is numerically singular.
pub(crate) fn damped_step(e: Vec2, lambda_sq: f32, scratch: &mut Scratch) -> bool {
    let Some(w) = gram_solve(&scratch.columns, lambda_sq, e) else {
        return false;
    };
    scratch.step.clear();
    scratch
        .step
        .extend(scratch.columns.iter().map(|col| col.dot(w)));
    true
}

/// `(JJᵀ + λ²I)⁻¹ v` for the Jacobian columns `columns`, with the 2x2 inverse in closed
/// form; `None` where the matrix is numerically singular.
pub(crate) fn gram_solve(columns: &[Vec2], lambda_sq: f32, v: Vec2) -> Option<Vec2> {
    let mut gram = Gram::damped(lambda_sq, 0.0);
    for col in columns {
        gram.add_column(col.x, col.y);
    }
    let det = gram.det();
    if !gram.regular(Scalar, det) {
        return None;
    }
    let (wx, wy) = gram.adjugate_times(v.x, v.y);
    Some(Vec2::new(wx, wy) / det)
}

/// `α Jᵀ e` with Buss's optimal `α = ⟨e, JJᵀe⟩ / ⟨JJᵀe, JJᵀe⟩` into `scratch.step`: the
/// step that minimises the linearised error along the gradient.
pub(crate) fn transpose_step(e: Vec2, scratch: &mut Scratch) {
    scratch.step.clear();
    let mut jjte = Vec2::ZERO;
    for col in &scratch.columns {
        let g = col.dot(e);
        scratch.step.push(g);
        jjte += *col * g;
    }
    let alpha = ratio_or_zero(Scalar, e.dot(jjte), jjte.length_squared());
    for s in &mut scratch.step {
        *s *= alpha;
    }
}

/// Moves every joint to its rest angle, inside its limits: where an iterative solve of a
/// chain with a posture starts.
pub(crate) fn start_at_rest(links: Links<'_>, angles: &mut [f32], posture: &Posture) {
    use crate::chain::constrain;
    for ((a, &rest), &l) in angles.iter_mut().zip(posture.rest()).zip(links.limits) {
        *a = constrain(l, rest);
    }
}

/// How far the settle steps' pseudo-inverse is damped, as a fraction of the reach: barely,
/// so that their null-space projection is nearly exact and only a singular pose is tamed.
pub(crate) const SETTLE_DAMPING: f32 = 1e-3;

/// Gauss-Newton corrections that bring the free end back after each null-space move.
pub(crate) const SETTLE_CORRECTIONS: u32 = 2;

/// What a posture asks of a solved pose (see [`crate::posture`]): first the comfortable
/// branch, the pose or its mirror across the line from the base to the free end (which
/// puts the end on the same spot) when that lies inside the limits and bends as preferred
/// or costs less; then up to `params.settle_iterations` settle steps. Each moves the joints
/// by `(I - J⁺J) z`, `zᵢ = wᵢ sin(ρᵢ - θᵢ)`, towards the rest pose in the null space of the
/// free end's Jacobian, then takes [`SETTLE_CORRECTIONS`] Gauss-Newton steps back towards
/// the aim; the move is halved until the end comes out nearer the aim than it was (or than
/// half the tolerance), and the first move that cannot be kept ends the settling. The
/// report's iterations grow by `settle_iterations`; its end and distance are the settled
/// pose's.
pub(crate) fn settle(
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    params: &SolveParams,
    report: &mut SolveReport,
) {
    use crate::chain::constrain;
    let Some(posture) = links.posture else {
        return;
    };
    let mut scratch = Scratch::default();
    take_comfortable_branch(links, angles, posture, &mut scratch);
    let reach = links.reach();
    let (aim, _) = aim_of(Solver::DampedLeastSquares, links, target);
    let mu_sq = (SETTLE_DAMPING * reach).powi(2);
    let floor = 0.5 * params.tolerance * reach;
    for _ in 0..params.settle_iterations {
        let error = jacobian(links, angles, aim, &mut scratch).length();
        if !null_step(posture, angles, mu_sq, &mut scratch) {
            break;
        }
        let largest = scratch
            .direction
            .iter()
            .fold(0.0_f32, |m, s| m.max(s.abs()));
        if largest < 1e-6 {
            break;
        }
        let mut scale = (params.max_step / largest).min(1.0);
        scratch.saved.clear();
        scratch.saved.extend_from_slice(angles);
        let mut kept = false;
        for _ in 0..HALVINGS {
            for (j, (a, &l)) in angles.iter_mut().zip(links.limits).enumerate() {
                *a = constrain(l, scratch.saved[j] + scratch.direction[j] * scale);
            }
            for _ in 0..SETTLE_CORRECTIONS {
                let e = jacobian(links, angles, aim, &mut scratch);
                if !damped_step(e.clamp_length_max(AIM_AHEAD * reach), mu_sq, &mut scratch) {
                    break;
                }
                apply_plain_step(links, angles, params.max_step, &scratch);
            }
            if end_local(links.lengths, angles).distance(aim) < error.max(floor) {
                kept = true;
                break;
            }
            scale *= 0.5;
        }
        if !kept {
            angles.copy_from_slice(&scratch.saved);
            break;
        }
    }
    let end = end_local(links.lengths, angles);
    report.iterations += params.settle_iterations;
    report.distance = end.distance(target);
    report.reached = report.distance <= params.tolerance * reach;
    report.end = end;
}

/// The pose or its mirror across the line from the base to the free end, whichever a
/// posture prefers: bending the preferred way first, then the lower cost. The mirror
/// counts only inside the joint limits.
pub(crate) fn take_comfortable_branch(
    links: Links<'_>,
    angles: &mut [f32],
    posture: &Posture,
    scratch: &mut Scratch,
) {
    let end = end_local(links.lengths, angles);
    if angles.len() < 2 || end.length() <= 1e-6 * links.reach() {
        return;
    }
    let axis = end.y.atan2(end.x);
    let mirrored = &mut scratch.anchor;
    mirrored.clear();
    mirrored.extend(
        angles
            .iter()
            .enumerate()
            .map(|(i, &a)| crate::wrap_angle(if i == 0 { 2.0 * axis - a } else { -a })),
    );
    let inside = mirrored
        .iter()
        .zip(links.limits)
        .all(|(&a, l)| l.is_none_or(|l| l.contains(a)));
    let key = |p: &[f32]| (!posture.bends_as_preferred(p), posture.cost(p));
    if inside && key(mirrored).partial_cmp(&key(angles)) == Some(std::cmp::Ordering::Less) {
        for (a, (&m, &l)) in angles.iter_mut().zip(mirrored.iter().zip(links.limits)) {
            *a = crate::chain::constrain(l, m);
        }
    }
}

/// The null-space move towards the rest pose into `scratch.direction`:
/// `z - J⁺(Jz)` with `zᵢ = wᵢ sin(ρᵢ - θᵢ)` and `J⁺ = Jᵀ(JJᵀ + μ²I)⁻¹` (the columns in
/// `scratch.columns`). `false` (no move) where the matrix is singular.
pub(crate) fn null_step(
    posture: &Posture,
    angles: &[f32],
    mu_sq: f32,
    scratch: &mut Scratch,
) -> bool {
    let mut jz = Vec2::ZERO;
    scratch.direction.clear();
    for ((col, (&rest, &w)), &a) in scratch
        .columns
        .iter()
        .zip(posture.rest().iter().zip(posture.weights()))
        .zip(angles)
    {
        let z = w * (rest - a).sin();
        jz += *col * z;
        scratch.direction.push(z);
    }
    let Some(w) = gram_solve(&scratch.columns, mu_sq, jz) else {
        return false;
    };
    for (s, col) in scratch.direction.iter_mut().zip(&scratch.columns) {
        *s -= col.dot(w);
    }
    true
}
