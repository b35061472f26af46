//! Events for sound and particles.

use glam::Vec2;
use planner::MilestoneId;

/// Something that happened to a climber.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Simulated time, in seconds.
    pub time: f32,
    /// Index of the climber.
    pub agent: usize,
    /// What happened.
    pub kind: EventKind,
}

/// The kinds of [`Event`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// A limb's free end gripped a hold.
    Grab {
        /// The hold.
        hold: MilestoneId,
        /// Where it is.
        at: Vec2,
    },
    /// A limb let go to move.
    Release {
        /// Which limb.
        limb: usize,
    },
    /// The hold was slippery.
    Slip {
        /// The hold.
        hold: MilestoneId,
        /// Where it is.
        at: Vec2,
    },
    /// The climber falls towards a lower hold.
    Fall,
    /// The route was repaired.
    Replan,
    /// An IK solve or a limb move stalled.
    Stall,
    /// Out of energy: a rest begins.
    RestStart,
    /// The rest is over.
    RestEnd,
    /// The finish hold is reached.
    Finish,
    /// No route is left.
    Stuck,
}
