//! stick-solo: procedural climbing animation of 2D stick-figure climbers.
//!
//! This package re-exports the workspace's crates:
//! - [`ik`]: planar serial chains and every inverse-kinematics solver;
//! - [`planner`]: obstacles, a probabilistic roadmap on Delaunay neighbours, A* and D* Lite;
//! - [`agents`]: climbers, climb cycles and scenarios.
//!
//! ```
//! use stick_solo::ik::{Chain, Solver, SolveParams};
//! use glam::Vec2;
//! let mut arm = Chain::straight(Vec2::ZERO, &[1.0, 1.0])?;
//! assert!(Solver::ClosedForm.solve(&mut arm, Vec2::new(1.0, 1.0), &SolveParams::default())?.reached);
//! # Ok::<(), stick_solo::ik::IkError>(())
//! ```

pub use agents;
pub use ik;
pub use planner;

/// The README's code examples, run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
