//! Climbers for stick-solo: bodies, climb cycles, energy, slips, wind, races and the RON
//! scenario format.
//!
//! # Bodies
//! A [`BodySpec`] describes a climber: a serial chain that cartwheels (1 link, N links,
//! 2 links with the closed-form solver), a worm whose head leads, a two-arm climber on a
//! neck, and a four-limb climber with arms on a neck and legs on a tail.
//!
//! # Motion
//! [`World::step`] advances the simulation at a fixed 60 Hz tick ([`TICK`]), so the same
//! scenario and seed give the same motion bit for bit at any frame rate. Each climber
//! follows its route (D* Lite over the shared roadmap, repaired when it slips), moving one
//! limb at a time with its IK solver under a speed cap. Limb moves are checked link by link
//! along the way: no link passes through an obstacle. Energy drains with every move and
//! slows the limbs; at the threshold the climber rests. Wind slows moves against it and
//! sways the body.
//!
//! ```
//! use agents::{Scenario, World};
//! let text = r#"(
//!     version: 1,
//!     name: "ladder",
//!     bounds: (min: (-20, -40), max: (20, 40)),
//!     holds: [(pos: (0, -30)), (pos: (3, -20)), (pos: (-2, -10)), (pos: (2, 0)), (pos: (0, 10), kind: Finish)],
//!     roadmap: (max_edge: 12),
//!     agents: [(name: "stick", body: Cartwheel(links: [6, 6]), solver: "fabrik", start: (0, -30))],
//! )"#;
//! let mut world = World::new(Scenario::from_ron(text, "ladder.ron")?, 1)?;
//! while !world.is_over() && world.time() < 60.0 {
//!     world.step(1.0 / 30.0);
//! }
//! assert!(world.agents()[0].finished());
//! # Ok::<(), agents::AgentError>(())
//! ```

mod body;
mod error;
mod events;
mod gait;
pub mod generate;
mod locate;
mod motion;
pub mod pose;
pub mod scenario;
pub mod suite;
mod world;

pub use body::{Body, Grip, Limb, MAX_FOLD, anatomical_limits, reversed};
pub use error::{AgentError, Invalid, Item, Location, Problem};
pub use events::{Event, EventKind};
pub use gait::{HopRefusal, LimbRole, Side};
pub use motion::EASE_SECONDS;
pub use scenario::{
    AgentSpec, BodySpec, Bounds, HoldKind, HoldSpec, JointRanges, ObstacleSpec, RoadmapSpec,
    Scenario, Tuning, WindSpec,
};
pub use world::{
    Agent, AgentStats, MAX_JOINT_STEP, NO_PROGRESS_LIMIT, Phase, Progress, QUEUE_LIMIT,
    StuckReason, TICK, World, energy_color,
};

/// The README's example, run as a doctest so that it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
