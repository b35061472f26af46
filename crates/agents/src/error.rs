//! The one error type of the crate, and the validation error it carries.

use std::fmt;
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
    /// The scenario is well-formed but wrong: which item, which field, which value, and why.
    #[error(transparent)]
    Invalid(Box<Invalid>),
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

impl AgentError {
    /// The validation error, if this is one.
    ///
    /// ```
    /// use agents::{Item, Scenario};
    /// let text = r#"(version: 1, name: "w", bounds: (min: (-10, -10), max: (10, 10)),
    ///     holds: [(pos: (0, -8)), (pos: (0, 8), kind: Finish)], roadmap: (max_edge: 20),
    ///     agents: [(name: "a", body: Cartwheel(links: [5, 5]), start: (0, -8),
    ///               energy: -1)])"#;
    /// let err = Scenario::from_ron(text, "w.ron").unwrap_err();
    /// let invalid = err.invalid().unwrap();
    /// assert_eq!(invalid.item, Item::Agent { index: 0, name: "a".into() });
    /// assert_eq!(invalid.field.as_deref(), Some("energy"));
    /// assert_eq!(invalid.value.as_deref(), Some("-1"));
    /// // The file gives the place: the line and column of `energy`.
    /// let at = invalid.at.as_ref().unwrap();
    /// assert_eq!((at.line, at.column), (4, 15));
    /// assert!(err.to_string().starts_with("w.ron:4:15: agent 'a': energy -1 must be"));
    /// ```
    #[must_use]
    pub fn invalid(&self) -> Option<&Invalid> {
        match self {
            Self::Invalid(invalid) => Some(invalid),
            _ => None,
        }
    }
}

/// [`AgentError::Invalid`] about `item`, with no one field at fault.
pub(crate) fn invalid(item: Item, problem: impl Into<Problem>) -> AgentError {
    Invalid::new(item, problem).into()
}

impl From<Invalid> for AgentError {
    fn from(invalid: Invalid) -> Self {
        Self::Invalid(Box::new(invalid))
    }
}

/// A scenario that parses but breaks a rule: the item, the field and value at fault, what is
/// wrong, and where the file says it when it came from one.
///
/// Its message reads `[file:line:column: ]item: field value problem`, each part present only
/// where it applies: `w.ron:4:16: agent 'a': energy -1 must be above 0 and at most 1000000`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Invalid {
    /// The part of the scenario at fault.
    pub item: Item,
    /// The field within the item, as the file names it (`energy`, `tuning.limb_speed`,
    /// `body.arm`), where one field is at fault.
    pub field: Option<String>,
    /// The value at fault, written as the message shows it.
    pub value: Option<String>,
    /// What is wrong.
    pub problem: Problem,
    /// Where the file gives the item or field ([`Scenario::from_ron`](crate::Scenario::from_ron)
    /// and [`Scenario::load`](crate::Scenario::load) fill it in).
    pub at: Option<Location>,
}

impl Invalid {
    /// An error about `item`.
    pub(crate) fn new(item: Item, problem: impl Into<Problem>) -> Self {
        Self {
            item,
            field: None,
            value: None,
            problem: problem.into(),
            at: None,
        }
    }

    /// The field at fault.
    pub(crate) fn field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }

    /// The value at fault.
    pub(crate) fn value(mut self, value: impl fmt::Display) -> Self {
        self.value = Some(value.to_string());
        self
    }

    /// The path of the item and field in the scenario file (`agents[2].tuning.sway`), for
    /// finding its place in the text.
    pub(crate) fn path(&self) -> String {
        let mut path = match &self.item {
            Item::Scenario | Item::Generator => String::new(),
            Item::Bounds => "bounds".to_owned(),
            Item::Roadmap => "roadmap".to_owned(),
            Item::Wind => "wind".to_owned(),
            Item::Hold(i) => format!("holds[{i}]"),
            Item::Obstacle(i) => format!("obstacles[{i}]"),
            Item::Agent { index, .. } => format!("agents[{index}]"),
        };
        if let Some(field) = &self.field {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(field);
        }
        path
    }
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(at) = &self.at {
            write!(f, "{}:{}:{}: ", at.file.display(), at.line, at.column)?;
        }
        let item = self.item.to_string();
        if !item.is_empty() {
            write!(f, "{item}: ")?;
        }
        for part in [&self.field, &self.value].into_iter().flatten() {
            write!(f, "{part} ")?;
        }
        write!(f, "{}", self.problem)
    }
}

impl std::error::Error for Invalid {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.problem {
            Problem::Rule(_) => None,
            Problem::Planner(e) => Some(e),
            Problem::Ik(e) => Some(e),
            Problem::Solver(e) => Some(e),
        }
    }
}

/// The part of a scenario a validation error is about.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Item {
    /// The scenario as a whole (its version, its list of agents, its slip probability).
    Scenario,
    /// The wall's bounds.
    Bounds,
    /// The roadmap's parameters.
    Roadmap,
    /// The wind.
    Wind,
    /// A hold, by its index in `holds`.
    Hold(usize),
    /// An obstacle, by its index in `obstacles`.
    Obstacle(usize),
    /// A climber, by its index in `agents` and its name.
    Agent {
        /// Its index in `agents`.
        index: usize,
        /// Its name.
        name: String,
    },
    /// The parameters of a generated wall ([`crate::generate`]).
    Generator,
}

impl fmt::Display for Item {
    /// How a message names the item (nothing for the whole scenario).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Scenario => Ok(()),
            Self::Bounds => f.write_str("bounds"),
            Self::Roadmap => f.write_str("roadmap"),
            Self::Wind => f.write_str("wind"),
            Self::Hold(i) => write!(f, "hold {i}"),
            Self::Obstacle(i) => write!(f, "obstacle {i}"),
            Self::Agent { name, .. } => write!(f, "agent '{name}'"),
            Self::Generator => f.write_str("generator"),
        }
    }
}

/// What is wrong with an item: a rule of the format, or what the planner or IK crate said.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Problem {
    /// A rule of the format, as a sentence (`must be above 0 and at most 1`).
    Rule(String),
    /// The planner refused the item (an obstacle's shape, a hold inside an obstacle).
    Planner(planner::PlannerError),
    /// The IK crate refused the item.
    Ik(ik::IkError),
    /// A solver id that names no solver.
    Solver(ik::UnknownSolver),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Rule(rule) => f.write_str(rule),
            Self::Planner(e) => e.fmt(f),
            Self::Ik(e) => e.fmt(f),
            Self::Solver(e) => e.fmt(f),
        }
    }
}

impl From<String> for Problem {
    fn from(rule: String) -> Self {
        Self::Rule(rule)
    }
}

impl From<&str> for Problem {
    fn from(rule: &str) -> Self {
        Self::Rule(rule.to_owned())
    }
}

impl From<planner::PlannerError> for Problem {
    fn from(e: planner::PlannerError) -> Self {
        Self::Planner(e)
    }
}

impl From<ik::IkError> for Problem {
    fn from(e: ik::IkError) -> Self {
        Self::Ik(e)
    }
}

impl From<ik::UnknownSolver> for Problem {
    fn from(e: ik::UnknownSolver) -> Self {
        Self::Solver(e)
    }
}

/// A place in a scenario file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file (or the origin given to [`Scenario::from_ron`](crate::Scenario::from_ron)).
    pub file: PathBuf,
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1 (in characters).
    pub column: usize,
}
