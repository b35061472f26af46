//! Planar serial chains and their inverse-kinematics solvers.
//!
//! # Conventions
//! - Units: lengths in any unit you like (the walls use about -100..100); angles in
//!   radians.
//! - Axes: +X right, +Y up; positive angles turn counter-clockwise.
//! - A [`Chain`] has `N >= 1` rigid links joined by revolute joints. Joint `i` sits at the
//!   start of link `i`; its angle is relative to link `i - 1`, and joint 0's angle is
//!   measured from +X. Free joints keep their angle in `(-π, π]`.
//! - A [`JointLimit`] bounds a relative angle; every solver stays within the limits.
//!
//! # Solvers
//! [`Solver`] enumerates them ([`Solver::ALL`]); each lives in its own module:
//! [`solvers::closed_form`], [`solvers::jacobian_transpose`], [`solvers::pseudo_inverse`],
//! [`solvers::dls`], [`solvers::ccd`], [`solvers::fabrik`]. A solve reports its iterations,
//! restarts, final distance and whether it reached the target ([`SolveReport`]); an
//! unreachable target leaves the chain stretched towards it, never NaN.
//!
//! # Posture
//! A [`Posture`] on a chain (a rest pose, each joint's pull towards it, a preferred bend)
//! makes every solver return the most comfortable of the poses that reach: the closed form
//! picks its elbow by it, the iterative solvers start from the rest pose and settle
//! towards it in the null space of the free end's Jacobian ([`posture`]).
//!
//! # Many chains at once
//! [`batch::ChainBatch`] solves thousands of chains of one link count together, one chain
//! per SIMD lane, with the same results as the scalar solvers; with the default `rayon`
//! feature, [`batch::ChainBatch::solve_parallel`] spreads the blocks over threads.
//!
//! # Animation
//! [`Chain::step_towards`] moves a chain towards a pose with an angular speed cap,
//! independent of frame rate; [`Solver::step`] does one such step towards a target;
//! [`Chain::interpolate`] blends two poses.
//!
//! ```
//! use ik::{Chain, Solver, SolveParams};
//! use glam::Vec2;
//!
//! let mut arm = Chain::straight(Vec2::new(0.0, 10.0), &[5.0, 10.0, 5.0, 10.0])?;
//! let hold = Vec2::new(12.0, 25.0);
//! let report = Solver::Fabrik.solve(&mut arm, hold, &SolveParams::default())?;
//! assert!(report.reached);
//! assert_eq!(report.end, arm.end_effector());
//! # Ok::<(), ik::IkError>(())
//! ```

pub mod batch;
mod chain;
mod error;
mod maths;
pub mod posture;
pub mod solvers;

pub use chain::{Chain, JointLimit, wrap_angle};
pub use error::IkError;
pub use posture::Posture;
pub use solvers::{Elbow, SolveParams, SolveReport, Solver, UnknownSolver};

/// The README's example, run as a doctest so that it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
