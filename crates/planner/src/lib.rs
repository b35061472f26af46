//! Global planning for climbers: obstacles with margins, a probabilistic roadmap on the
//! Delaunay neighbours of the wall's holds, A* and D* Lite.
//!
//! # Conventions
//! Positions are wall coordinates (`glam::Vec2`, +X right, +Y up; the shipped walls span
//! about -100..100). Costs are `f32` per edge and add up in `f64` along a path.
//!
//! # Modules
//! - [`obstacles`]: segments and circles inflated by a margin, with a grid broad phase;
//! - [`prm`]: the [`Roadmap`]: milestones, Delaunay candidate edges, components, edits;
//! - [`astar`]: exactly optimal A*, between milestones or free points;
//! - [`dstar_lite`]: [`DStarLite`], incremental repair after blocks and edits.
//!
//! # Example: build a wall, plan, block a hold, replan
//! ```
//! use glam::Vec2;
//! use planner::{DStarLite, Obstacle, Roadmap, RoadmapParams, Sampling, Wall};
//!
//! let wall = Wall {
//!     holds: vec![Vec2::new(0.0, -90.0), Vec2::new(0.0, 90.0)],
//!     obstacles: vec![Obstacle::circle(Vec2::ZERO, 20.0, 5.0)?],
//!     sampling: Some(Sampling {
//!         count: 800,
//!         min: Vec2::splat(-100.0),
//!         max: Vec2::splat(100.0),
//!         min_spacing: 2.0,
//!         seed: 7,
//!     }),
//! };
//! let roadmap = Roadmap::build(&wall, RoadmapParams { min_edge: 2.0, max_edge: 15.0, ..Default::default() })?;
//! let (start, finish) = (planner::MilestoneId(0), planner::MilestoneId(1));
//!
//! let path = roadmap.astar(start, finish)?.expect("a route around the boulder");
//! let mut replanner = DStarLite::new(&roadmap, start, finish)?;
//! assert!((replanner.path(&roadmap).unwrap().cost - path.cost).abs() < 1e-6);
//!
//! // Climb two moves, then find the next hold slippery.
//! replanner.move_to(&roadmap, path.milestones[2])?;
//! let slippery = path.milestones[3];
//! replanner.block(&roadmap, slippery)?;
//! let detour = replanner.path(&roadmap).expect("another way up");
//! assert!(!detour.milestones.contains(&slippery));
//!
//! // The repaired path is as short as A* from scratch with the hold avoided.
//! let fresh = roadmap.astar_avoiding(path.milestones[2], finish, |m| m == slippery)?.unwrap();
//! assert!((detour.cost - fresh.cost).abs() < 1e-6 * fresh.cost);
//! # Ok::<(), planner::PlannerError>(())
//! ```

pub mod astar;
pub mod dstar_lite;
mod error;
mod grid;
pub mod obstacles;
pub mod prm;

pub use astar::{Path, PointPath};
pub use dstar_lite::DStarLite;
pub use error::{PlannerError, Role};
pub use obstacles::{Obstacle, Obstacles, Shape};
pub use prm::{
    BuildStage, Changes, CostFn, Edge, MAX_MILESTONES, MilestoneId, Roadmap, RoadmapParams,
    Sampling, Wall, length_cost,
};

/// The README's example, run as a doctest so that it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
