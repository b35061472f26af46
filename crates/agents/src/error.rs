//! The one error type of the crate.

use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong loading a scenario or building a world.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum AgentError {
    /// A file could not be read or written.
    #[error("{}: {message}", .file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// What the system said.
        message: String,
    },
    /// The text is not valid RON for a scenario.
    #[error("{}:{line}:{column}: {message}", .file.display())]
    Parse {
        /// The file (or `<input>`).
        file: PathBuf,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// The scenario is well-formed but wrong; the message names the item.
    #[error("{0}")]
    Invalid(String),
    /// The planner refused the wall.
    #[error("roadmap: {0}")]
    Planner(#[from] planner::PlannerError),
    /// The IK crate refused a limb.
    #[error("limb: {0}")]
    Ik(#[from] ik::IkError),
    /// No agent has this index.
    #[error("there is no agent {0}")]
    UnknownAgent(usize),
}
