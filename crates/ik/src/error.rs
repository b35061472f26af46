//! The one error type of the crate.

use thiserror::Error;

/// Everything that can be wrong with a chain, a target or solver parameters.
///
/// Errors carry the offending data, so a caller can say exactly what to fix.
///
/// # Example
/// ```
/// use ik::{Chain, IkError};
/// use glam::Vec2;
///
/// let err = Chain::straight(Vec2::ZERO, &[1.0, 0.0]).unwrap_err();
/// assert_eq!(err, IkError::NonPositiveLength { index: 1, length: 0.0 });
/// assert_eq!(err.to_string(), "link 1 has length 0; link lengths must be greater than zero");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum IkError {
    /// The chain has no links.
    #[error("a chain needs at least one link")]
    EmptyChain,
    /// A link length is NaN or infinite.
    #[error("link {index} has length {length}; link lengths must be finite")]
    NonFiniteLength {
        /// Index of the link.
        index: usize,
        /// The offending length.
        length: f32,
    },
    /// A link length is zero or negative.
    #[error("link {index} has length {length}; link lengths must be greater than zero")]
    NonPositiveLength {
        /// Index of the link.
        index: usize,
        /// The offending length.
        length: f32,
    },
    /// A joint angle is NaN or infinite.
    #[error("joint {index} has angle {angle}; joint angles must be finite")]
    NonFiniteAngle {
        /// Index of the joint.
        index: usize,
        /// The offending angle, in radians.
        angle: f32,
    },
    /// The base point is NaN or infinite.
    #[error("the chain's base ({x}, {y}) is not finite")]
    NonFiniteBase {
        /// X coordinate.
        x: f32,
        /// Y coordinate.
        y: f32,
    },
    /// The target point is NaN or infinite.
    #[error("the target ({x}, {y}) is not finite")]
    NonFiniteTarget {
        /// X coordinate.
        x: f32,
        /// Y coordinate.
        y: f32,
    },
    /// A per-joint list (angles, limits, a pose) does not have one entry per link.
    #[error("expected {expected} {what} (one per link), got {found}")]
    CountMismatch {
        /// What was counted: "angles", "limits", ...
        what: &'static str,
        /// The number of links of the chain.
        expected: usize,
        /// The number given.
        found: usize,
    },
    /// A joint limit is not a finite interval `min <= max` narrower than a full turn.
    #[error(
        "joint {index} has limits [{min}, {max}]; limits must be finite with min <= max and max - min < 2π"
    )]
    InvalidLimit {
        /// Index of the joint.
        index: usize,
        /// Lower bound, in radians.
        min: f32,
        /// Upper bound, in radians.
        max: f32,
    },
    /// The closed-form solver was asked to solve a chain that does not have two links.
    #[error("the closed-form solver needs a chain of exactly 2 links; this chain has {links}")]
    ClosedFormNeedsTwoLinks {
        /// The number of links of the chain.
        links: usize,
    },
    /// A solver or animation parameter is out of its range.
    #[error("parameter `{name}` is {value}; it must be {expected}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// The offending value.
        value: f32,
        /// What it must be.
        expected: &'static str,
    },
}
