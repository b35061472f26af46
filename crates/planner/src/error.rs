//! The one error type of the crate.

use glam::Vec2;
use thiserror::Error;

use crate::MilestoneId;

/// Which end of a route a point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The start of a route.
    Start,
    /// The goal of a route.
    Goal,
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Start => "start",
            Self::Goal => "goal",
        })
    }
}

/// Everything that can be wrong with a wall, roadmap parameters or a query.
///
/// Errors carry the offending data. "No route" is not an error: searches return `None`.
///
/// ```
/// use planner::{Obstacle, PlannerError};
/// use glam::Vec2;
/// let err = Obstacle::circle(Vec2::ZERO, 1.0, -0.5).unwrap_err();
/// assert_eq!(err, PlannerError::NegativeMargin { margin: -0.5 });
/// assert_eq!(err.to_string(), "obstacle margin -0.5 is negative or not finite");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum PlannerError {
    /// A coordinate is NaN or infinite.
    #[error("{what} ({}, {}) is not finite", .point.x, .point.y)]
    NonFinite {
        /// What the point is: "hold", "obstacle point", "start", ...
        what: &'static str,
        /// The offending point.
        point: Vec2,
    },
    /// A scalar parameter is NaN, infinite, or out of its range.
    #[error("parameter `{name}` is {value}; it must be {expected}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// The offending value.
        value: f32,
        /// What it must be.
        expected: &'static str,
    },
    /// The edge length range is empty.
    #[error("edge length range [{min}, {max}] is empty: min must not exceed max")]
    EmptyEdgeRange {
        /// Minimum edge length.
        min: f32,
        /// Maximum edge length.
        max: f32,
    },
    /// An obstacle margin is negative or not finite.
    #[error("obstacle margin {margin} is negative or not finite")]
    NegativeMargin {
        /// The offending margin.
        margin: f32,
    },
    /// A circle's radius is not finite and positive.
    #[error("circle radius {radius} must be finite and greater than zero")]
    InvalidRadius {
        /// The offending radius.
        radius: f32,
    },
    /// A hold or milestone has a coordinate that is not zero but smaller in size than the
    /// triangulation can place (about 1.8e-43: an `f32` subnormal).
    #[error("{what} {index} at ({}, {}) has a coordinate too near zero for the triangulation (nonzero but below 1.8e-43 in size); use 0", .point.x, .point.y)]
    TinyCoordinate {
        /// "hold" or "milestone".
        what: &'static str,
        /// The hold's index in the wall's list, or the milestone's id.
        index: usize,
        /// Its position.
        point: Vec2,
    },
    /// A [`crate::DStarLite`] planner was used with a roadmap other than the one it was
    /// made on (or a clone or edit of it).
    #[error(
        "this D* Lite planner was made on roadmap {planner}, not on roadmap {roadmap}; make a planner per roadmap"
    )]
    ForeignRoadmap {
        /// The planner's roadmap lineage.
        planner: u64,
        /// The roadmap's.
        roadmap: u64,
    },
    /// More milestones asked for than a roadmap holds.
    #[error("{count} milestones asked for (holds and samples); a roadmap holds at most {max}")]
    TooManyMilestones {
        /// How many were asked for (saturating).
        count: usize,
        /// [`crate::MAX_MILESTONES`].
        max: usize,
    },
    /// The wall has no milestones at all.
    #[error("the wall is empty: it has no holds and sampling placed no milestones")]
    EmptyWall,
    /// A hand-placed hold lies inside an (inflated) obstacle.
    #[error("hold {hold} at ({}, {}) lies inside obstacle {obstacle} (margin included)", .point.x, .point.y)]
    HoldInsideObstacle {
        /// Index of the hold in the wall's list.
        hold: usize,
        /// Its position.
        point: Vec2,
        /// Index of the obstacle.
        obstacle: usize,
    },
    /// Two holds share a position.
    #[error("hold {hold} at ({}, {}) duplicates milestone {existing}", .point.x, .point.y)]
    DuplicateHold {
        /// Index of the hold in the wall's list, or the new milestone's would-be id.
        hold: usize,
        /// Its position.
        point: Vec2,
        /// The milestone already there.
        existing: MilestoneId,
    },
    /// A milestone would sit inside an (inflated) obstacle.
    #[error("({}, {}) lies inside obstacle {obstacle} (margin included)", .point.x, .point.y)]
    InsideObstacle {
        /// The point.
        point: Vec2,
        /// Index of the obstacle.
        obstacle: usize,
    },
    /// A route's start or goal point lies inside an (inflated) obstacle.
    #[error("the {role} ({}, {}) lies inside obstacle {obstacle} (margin included)", .point.x, .point.y)]
    EndpointInsideObstacle {
        /// Start or goal.
        role: Role,
        /// The point.
        point: Vec2,
        /// Index of the obstacle.
        obstacle: usize,
    },
    /// No milestone has this id (never existed, or was removed).
    #[error("there is no milestone {0}")]
    UnknownMilestone(MilestoneId),
    /// No obstacle has this index.
    #[error("there is no obstacle {index}; the wall has {count}")]
    UnknownObstacle {
        /// The index asked for.
        index: usize,
        /// How many obstacles there are.
        count: usize,
    },
    /// The two milestones are not joined by a roadmap edge.
    #[error("milestones {0} and {1} are not joined by an edge")]
    NoSuchEdge(MilestoneId, MilestoneId),
    /// An edge cost is negative or not finite.
    #[error("edge cost {cost} between {from} and {to} must be finite and >= 0")]
    InvalidEdgeCost {
        /// One end.
        from: MilestoneId,
        /// The other end.
        to: MilestoneId,
        /// The offending cost.
        cost: f32,
    },
}

/// A finite point whose coordinates spade's triangulation accepts.
pub(crate) fn check_placeable(
    what: &'static str,
    index: usize,
    point: Vec2,
) -> Result<(), PlannerError> {
    check_point(what, point)?;
    if spade::validate_coordinate(point.x).is_err() || spade::validate_coordinate(point.y).is_err()
    {
        return Err(PlannerError::TinyCoordinate { what, index, point });
    }
    Ok(())
}

pub(crate) fn check_point(what: &'static str, point: Vec2) -> Result<(), PlannerError> {
    if point.is_finite() {
        Ok(())
    } else {
        Err(PlannerError::NonFinite { what, point })
    }
}
