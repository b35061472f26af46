//! Scenario files: a wall, its roadmap parameters, wind and climbers, in RON.
//!
//! The format is versioned (`version: 1`) and described field by field in
//! `docs/wall-format.md`. Loading checks syntax (errors carry the file, line and column)
//! and meaning (errors name the hold, obstacle or agent at fault).

use std::path::{Path, PathBuf};

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::AgentError;
use crate::error::{Invalid, Item};

/// The scenario format version this crate reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// The most milestones a scenario may ask the roadmap to sample.
pub const MAX_SAMPLES: usize = 1_000_000;

/// The most roadmap edges a scenario's build may be expected to make (with
/// `extra_edges`, see [`Scenario::validate`]).
pub const MAX_EDGES: usize = 20_000_000;

/// The largest coordinate a wall may use: its bounds lie within `±MAX_COORD` on both axes.
pub const MAX_COORD: f32 = 1e6;

/// The most climbers a scenario may hold.
pub const MAX_AGENTS: usize = 100_000;

/// The most energy a climber may start with.
pub const MAX_ENERGY: f32 = 1e6;

/// The strongest wind, steady or in gusts (strength 1 sways a body by `tuning.sway`).
pub const MAX_WIND: f32 = 100.0;

/// The longest simulated time a run or a render may ask for, in seconds (a day).
pub const MAX_SECONDS: f32 = 86_400.0;

/// The fastest a limb may turn, in rad/s (one radian a tick).
pub const MAX_LIMB_SPEED: f32 = 60.0;

/// A point, written `(x, y)`.
pub type Point = (f32, f32);

/// A number for a message: plain, or in exponent form when it is very large or tiny.
fn num(x: f32) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

pub(crate) fn v(p: Point) -> Vec2 {
    Vec2::new(p.0, p.1)
}

/// What a hold is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum HoldKind {
    /// An ordinary hold.
    #[default]
    Normal,
    /// A hold that makes a climber slip; climbers do not know until they grab it.
    Slippery,
    /// The finish: the climb ends when a hand (or the free end) reaches it.
    Finish,
}

/// One hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldSpec {
    /// Where it is.
    pub pos: Point,
    /// What it is (default: `Normal`).
    #[serde(default)]
    pub kind: HoldKind,
}

/// One obstacle, with its margin (the climbers' extent).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A segment from `a` to `b`.
    Segment {
        /// One end.
        a: Point,
        /// The other end.
        b: Point,
        /// Margin around it (default: `0`).
        #[serde(default)]
        margin: f32,
    },
    /// A disc.
    Circle {
        /// Centre.
        center: Point,
        /// Radius.
        radius: f32,
        /// Margin around it (default: `0`).
        #[serde(default)]
        margin: f32,
    },
}

impl ObstacleSpec {
    /// Its margin.
    ///
    /// ```
    /// use agents::ObstacleSpec;
    /// let c = ObstacleSpec::Circle { center: (0.0, 0.0), radius: 2.0, margin: 1.0 };
    /// assert_eq!(c.with_margin(3.0).margin(), 3.0);
    /// assert_eq!(c.translated((1.0, -1.0)), ObstacleSpec::Circle { center: (1.0, -1.0), radius: 2.0, margin: 1.0 });
    /// ```
    #[must_use]
    pub fn margin(&self) -> f32 {
        match *self {
            Self::Segment { margin, .. } | Self::Circle { margin, .. } => margin,
        }
    }

    /// The same shape with another margin.
    #[must_use]
    pub fn with_margin(mut self, margin: f32) -> Self {
        match &mut self {
            Self::Segment { margin: m, .. } | Self::Circle { margin: m, .. } => *m = margin,
        }
        self
    }

    /// The same obstacle moved by `d`.
    #[must_use]
    pub fn translated(self, d: Point) -> Self {
        let shift = |p: Point| (p.0 + d.0, p.1 + d.1);
        match self {
            Self::Segment { a, b, margin } => Self::Segment {
                a: shift(a),
                b: shift(b),
                margin,
            },
            Self::Circle {
                center,
                radius,
                margin,
            } => Self::Circle {
                center: shift(center),
                radius,
                margin,
            },
        }
    }
}

/// How the roadmap is made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoadmapSpec {
    /// Milestones sampled besides the holds (default: `0`).
    pub samples: usize,
    /// Least distance between sampled milestones (default: `3`).
    pub min_spacing: f32,
    /// Shortest edge (default: `2`).
    pub min_edge: f32,
    /// Longest edge (default: `15`).
    pub max_edge: f32,
    /// Connect every pair within `max_edge`, not only Delaunay neighbours (default: `false`).
    pub extra_edges: bool,
    /// Seed of the sampling (default: `1`).
    pub seed: u64,
}

impl Default for RoadmapSpec {
    fn default() -> Self {
        Self {
            samples: 0,
            min_spacing: 3.0,
            min_edge: 2.0,
            max_edge: 15.0,
            extra_edges: false,
            seed: 1,
        }
    }
}

/// Wind: a steady force plus seeded gusts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindSpec {
    /// Steady strength, from 0 (calm) to about 1 (a gale) (default: `0`).
    pub strength: f32,
    /// Direction the wind blows towards, in radians from +X (default: `0`).
    pub direction: f32,
    /// Strength of the gusts on top, same scale (default: `0`).
    pub gusts: f32,
}

impl Default for WindSpec {
    fn default() -> Self {
        Self {
            strength: 0.0,
            direction: 0.0,
            gusts: 0.0,
        }
    }
}

/// A climber's body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BodySpec {
    /// A serial chain that cartwheels from hold to hold, switching pivot each move.
    /// One link is the report's simplest climber; two links with the closed-form solver
    /// its figure 6.
    Cartwheel {
        /// Link lengths, pivot end first.
        links: Vec<f32>,
    },
    /// A serial chain whose head leads and whose tail follows onto the head's hold.
    Worm {
        /// Link lengths, tail first.
        links: Vec<f32>,
    },
    /// Two arms on a common neck.
    TwoArm {
        /// Link lengths of each arm, shoulder first.
        arm: Vec<f32>,
        /// How far below the latest hand the neck hangs.
        neck_offset: f32,
        /// Joint ranges in place of the human ones (default: all human).
        #[serde(default, skip_serializing_if = "JointRanges::is_human")]
        limits: JointRanges,
    },
    /// Arms on a neck, legs on a tail, the body between them.
    FourLimb {
        /// Link lengths of each arm, shoulder first.
        arm: Vec<f32>,
        /// Link lengths of each leg, hip first.
        leg: Vec<f32>,
        /// Neck-to-tail length.
        body: f32,
        /// How far below the latest hand the neck hangs.
        neck_offset: f32,
        /// Where a foot goes relative to the tail: `(sideways, down)`, mirrored for the
        /// other foot.
        leg_offset: Point,
        /// Joint ranges in place of the human ones (default: all human).
        #[serde(default, skip_serializing_if = "JointRanges::is_human")]
        limits: JointRanges,
    },
}

/// Joint ranges that a two-arm or four-limb body sets in place of the human ones of
/// [`crate::anatomical_limits`], in degrees, each `(min, max)`; a range left out stays
/// human.
///
/// Each range is the right limb's, for a body standing upright; the left limb's is its
/// mirror image.
/// - `shoulder` and `hip` are the direction of the upper arm or thigh, counter-clockwise
///   from the body's right: 0 points straight out to the right, 90 up, -90 down.
/// - `elbow` and `knee` are the fold of every later joint from straight: 0 is straight,
///   positive folds the joint out, away from the body's midline, and negative in, towards
///   it.
///
/// ```
/// use agents::{JointRanges, LimbRole, Side};
/// // Elbows that fold at most 90 degrees; the rest human.
/// let stiff = JointRanges { elbow: Some((0.0, 90.0)), ..JointRanges::default() };
/// let right = stiff.limits(LimbRole::Arm(Side::Right), 2);
/// let elbow = right[1].unwrap();
/// assert!((elbow.max - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
/// assert_eq!(stiff.limits(LimbRole::Leg(Side::Left), 2), agents::anatomical_limits(LimbRole::Leg(Side::Left), 2));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointRanges {
    /// The shoulder's range (human: about -119 to 142).
    pub shoulder: Option<Point>,
    /// The elbow's fold (human: 0 to about 149).
    pub elbow: Option<Point>,
    /// The hip's range (human: about -113 to 52).
    pub hip: Option<Point>,
    /// The knee's fold (human: 0 to about 149).
    pub knee: Option<Point>,
}

impl JointRanges {
    /// Whether every range is left human.
    #[must_use]
    pub fn is_human(&self) -> bool {
        *self == Self::default()
    }
}

impl BodySpec {
    /// Every kind of body, by [`BodySpec::kind_name`], in the order an inspector lists
    /// them.
    pub const KINDS: [&'static str; 4] = ["cartwheel", "worm", "two_arm", "four_limb"];

    /// A body of a kind (one of [`BodySpec::KINDS`]) with sizes that climb the shipped
    /// walls; `None` for an unknown kind.
    ///
    /// ```
    /// use agents::BodySpec;
    /// for kind in BodySpec::KINDS {
    ///     assert_eq!(BodySpec::example(kind).unwrap().kind_name(), kind);
    /// }
    /// assert!(BodySpec::example("octopus").is_none());
    /// ```
    #[must_use]
    pub fn example(kind: &str) -> Option<Self> {
        Some(match kind {
            "cartwheel" => Self::Cartwheel {
                links: vec![8.0, 8.0],
            },
            "worm" => Self::Worm {
                links: vec![4.0; 5],
            },
            "two_arm" => Self::TwoArm {
                arm: vec![10.0, 10.0],
                neck_offset: 10.0,
                limits: JointRanges::default(),
            },
            "four_limb" => Self::FourLimb {
                arm: vec![10.0, 10.0],
                leg: vec![10.0, 10.0],
                body: 10.0,
                neck_offset: 8.0,
                leg_offset: (5.0, 5.0),
                limits: JointRanges::default(),
            },
            _ => return None,
        })
    }

    /// A short name: `cartwheel`, `worm`, `two_arm`, `four_limb`.
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match self {
            Self::Cartwheel { .. } => "cartwheel",
            Self::Worm { .. } => "worm",
            Self::TwoArm { .. } => "two_arm",
            Self::FourLimb { .. } => "four_limb",
        }
    }

    /// The longest a single move can be: the reach of the limb that makes it.
    #[must_use]
    pub fn reach(&self) -> f32 {
        match self {
            Self::Cartwheel { links } | Self::Worm { links } => links.iter().sum(),
            Self::TwoArm { arm, .. } | Self::FourLimb { arm, .. } => arm.iter().sum(),
        }
    }
}

/// Tuned constants of a climber; every field has a default that climbs well.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tuning {
    /// Limb speed at full energy, in rad/s (default: `3.0`).
    pub limb_speed: f32,
    /// Neck and tail speed at full energy, in units/s (default: `25.0`).
    pub body_speed: f32,
    /// Fraction of full speed left when energy is at the rest threshold (default: `0.35`).
    pub tired_speed: f32,
    /// Fraction of the current energy each limb move costs (default: `0.05`, the report's).
    pub move_cost: f32,
    /// Energy at which the climber stops to rest (default: `5`).
    pub rest_threshold: f32,
    /// Energy recovered per second of rest (default: `30`).
    pub recovery: f32,
    /// Whether moves cost energy at all (default: `true`).
    pub energy_enabled: bool,
    /// How far a slip drops the climber before it regrips (default: `12`).
    pub slip_drop: f32,
    /// Fall speed during a slip, units/s (default: `60`).
    pub fall_speed: f32,
    /// How far wind at strength 1 pushes the neck and tail sideways (default: `3`).
    pub sway: f32,
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            limb_speed: 3.0,
            body_speed: 25.0,
            tired_speed: 0.35,
            move_cost: 0.05,
            rest_threshold: 5.0,
            recovery: 30.0,
            energy_enabled: true,
            slip_drop: 12.0,
            fall_speed: 60.0,
            sway: 3.0,
        }
    }
}

fn default_energy() -> f32 {
    100.0
}

fn default_solver() -> ik::Solver {
    ik::Solver::JacobianTranspose
}

/// A solver as its id in the file (`dls`, `ccd`, see [`ik::Solver::id`]).
mod solver_id {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    // serde's `with` passes a reference.
    #[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's signature")]
    pub(super) fn serialize<S: Serializer>(solver: &ik::Solver, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(solver.id())
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ik::Solver, D::Error> {
        let id = std::borrow::Cow::<str>::deserialize(d)?;
        id.parse().map_err(D::Error::custom)
    }
}

/// One climber.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSpec {
    /// Its name, unique in the scenario.
    pub name: String,
    /// Its body.
    pub body: BodySpec,
    /// IK solver id: `closed_form`, `jacobian_transpose`, `pseudo_inverse`, `dls`, `ccd`,
    /// `fabrik` (default: `jacobian_transpose`).
    #[serde(default = "default_solver", with = "solver_id")]
    pub solver: ik::Solver,
    /// The hold it starts on (must be one of the holds).
    pub start: Point,
    /// Starting (and full) energy (default: `100`).
    #[serde(default = "default_energy")]
    pub energy: f32,
    /// Colour at full energy, RGB in 0..1 (default: chosen from the agent's index).
    #[serde(default)]
    pub color: Option<[f32; 3]>,
    /// Tuned constants.
    #[serde(default)]
    pub tuning: Tuning,
}

/// The wall's extent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower-left corner.
    pub min: Point,
    /// Upper-right corner.
    pub max: Point,
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Format version: must be [`FORMAT_VERSION`].
    pub version: u32,
    /// A short name.
    pub name: String,
    /// What it shows (default: empty).
    #[serde(default)]
    pub description: String,
    /// The wall's extent; sampled milestones fall inside it.
    pub bounds: Bounds,
    /// Hand-placed holds; exactly one is the finish.
    pub holds: Vec<HoldSpec>,
    /// Obstacles (default: none).
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Roadmap parameters.
    #[serde(default)]
    pub roadmap: RoadmapSpec,
    /// Chance that a sampled milestone is slippery, drawn with the seed (default: `0`).
    #[serde(default)]
    pub slip_probability: f32,
    /// Wind (default: calm).
    #[serde(default)]
    pub wind: WindSpec,
    /// The climbers; more than one makes a race.
    pub agents: Vec<AgentSpec>,
    /// Whether a hold takes one climber's hands at a time (default: `true`); `false` lets
    /// climbers pass through each other, as in separate lanes.
    #[serde(default = "default_true")]
    pub exclusive_holds: bool,
}

fn default_true() -> bool {
    true
}

impl Scenario {
    /// A crowd for benchmarks and stress tests: `agents` four-limb climbers (arms and
    /// legs of 10 + 10, body 10, Jacobian transpose) started from a grid of holds along
    /// the bottom of a 200 x 200 wall, one finish hold at the top, and a 3,000-milestone
    /// roadmap. With `exclusive_holds`, one climber's hands per hold.
    ///
    /// ```
    /// let s = agents::Scenario::crowd(10, false);
    /// assert_eq!(s.agents.len(), 10);
    /// assert!(s.validate().is_ok());
    /// ```
    #[must_use]
    pub fn crowd(agents: usize, exclusive_holds: bool) -> Scenario {
        let cols = 100;
        let rows = agents.div_ceil(cols);
        let mut holds: Vec<HoldSpec> = Vec::new();
        for i in 0..agents {
            let (c, r) = ((i % cols) as f32, (i / cols) as f32);
            holds.push(HoldSpec {
                pos: (-99.0 + c * 1.98, -99.0 + r * (20.0 / rows as f32)),
                kind: HoldKind::Normal,
            });
        }
        holds.push(HoldSpec {
            pos: (0.0, 95.0),
            kind: HoldKind::Finish,
        });
        let body = BodySpec::FourLimb {
            arm: vec![10.0, 10.0],
            leg: vec![10.0, 10.0],
            body: 10.0,
            neck_offset: 8.0,
            leg_offset: (5.0, 5.0),
            limits: JointRanges::default(),
        };
        Scenario {
            version: 1,
            name: format!("{agents} climbers"),
            description: String::new(),
            bounds: Bounds {
                min: (-100.0, -100.0),
                max: (100.0, 100.0),
            },
            agents: holds[..agents]
                .iter()
                .enumerate()
                .map(|(i, h)| AgentSpec {
                    name: format!("c{i}"),
                    body: body.clone(),
                    solver: ik::Solver::JacobianTranspose,
                    start: h.pos,
                    energy: 100.0,
                    color: None,
                    tuning: Tuning::default(),
                })
                .collect(),
            holds,
            obstacles: Vec::new(),
            roadmap: RoadmapSpec {
                samples: 3000,
                min_spacing: 1.5,
                min_edge: 1.0,
                max_edge: 7.0,
                extra_edges: false,
                seed: 1,
            },
            slip_probability: 0.02,
            wind: WindSpec::default(),
            exclusive_holds,
        }
    }

    /// Parses RON text. `origin` names the source in errors (a file name, `"<input>"`).
    ///
    /// # Errors
    /// [`AgentError::Parse`] with the line and column, or a semantic error from
    /// [`Scenario::validate`].
    ///
    /// ```
    /// let text = r#"(
    ///     version: 1,
    ///     name: "tiny",
    ///     bounds: (min: (-10, -10), max: (10, 10)),
    ///     holds: [(pos: (0, -8)), (pos: (0, 0)), (pos: (0, 8), kind: Finish)],
    ///     roadmap: (max_edge: 9),
    ///     agents: [(name: "stick", body: Cartwheel(links: [5, 5]), start: (0, -8))],
    /// )"#;
    /// let scenario = agents::Scenario::from_ron(text, "tiny.ron").unwrap();
    /// assert_eq!(scenario.agents[0].energy, 100.0);
    /// let err = agents::Scenario::from_ron("(version: 1, nme: \"x\")", "bad.ron").unwrap_err();
    /// assert!(err.to_string().starts_with("bad.ron:1:"));
    /// ```
    pub fn from_ron(text: &str, origin: &str) -> Result<Self, AgentError> {
        // A UTF-8 byte-order mark (some Windows editors write one) is not RON.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let scenario: Self = ron::from_str(text).map_err(|e| AgentError::Parse {
            file: PathBuf::from(origin),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        scenario.validate().map_err(|e| match e {
            AgentError::Invalid(mut invalid) => {
                // The file gives the place: the field's key, or the item's first character.
                if let Some((line, column)) = crate::locate::locate(text, &invalid.path()) {
                    invalid.at = Some(crate::Location {
                        file: PathBuf::from(origin),
                        line,
                        column,
                    });
                }
                AgentError::Invalid(invalid)
            }
            other => other,
        })?;
        Ok(scenario)
    }

    /// Reads and parses a scenario file.
    ///
    /// # Errors
    /// [`AgentError::Io`], and as [`Scenario::from_ron`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, AgentError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| AgentError::Io {
            file: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_ron(&text, &path.display().to_string())
    }

    /// The scenario as pretty RON.
    ///
    /// # Errors
    /// [`AgentError::Io`] if serialization fails (it does not for valid scenarios).
    pub fn to_ron(&self) -> Result<String, AgentError> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new().struct_names(false)).map_err(
            |e| AgentError::Io {
                file: PathBuf::from("<scenario>"),
                message: e.to_string(),
            },
        )
    }

    /// Writes the scenario atomically: to a temporary file beside `path`, then renamed over
    /// it, so a crash never leaves half a file.
    ///
    /// # Errors
    /// [`AgentError::Io`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), AgentError> {
        self.save_with_header(path, "")
    }

    /// As [`Scenario::save`], with `header` (comment lines, each starting `//`) written
    /// before the scenario.
    ///
    /// ```
    /// let dir = std::env::temp_dir().join("stick-solo-doc-header");
    /// std::fs::create_dir_all(&dir)?;
    /// let path = dir.join("wall.ron");
    /// let wall = agents::generate::generate(&agents::generate::WallParams {
    ///     kind: agents::generate::WallKind::Open,
    ///     direction: agents::generate::Direction::Up,
    ///     seed: 1,
    ///     reach: 14.0,
    /// })?;
    /// wall.save_with_header(&path, "// A generated wall.\n")?;
    /// assert!(std::fs::read_to_string(&path)?.starts_with("// A generated wall.\n("));
    /// assert_eq!(agents::Scenario::load(&path)?, wall);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// [`AgentError::Io`].
    pub fn save_with_header(&self, path: impl AsRef<Path>, header: &str) -> Result<(), AgentError> {
        let path = path.as_ref();
        let io = |e: std::io::Error| AgentError::Io {
            file: path.to_path_buf(),
            message: e.to_string(),
        };
        let text = format!("{header}{}\n", self.to_ron()?);
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Checks what the syntax cannot: versions, finite numbers, one finish hold, known
    /// solvers that fit the body, agents starting on holds and outside obstacles.
    ///
    /// # Errors
    /// The first problem found, naming the item.
    pub fn validate(&self) -> Result<(), AgentError> {
        if self.version != FORMAT_VERSION {
            return Err(Invalid::new(
                Item::Scenario,
                format!("is unsupported; this build reads version {FORMAT_VERSION}"),
            )
            .field("version")
            .value(self.version)
            .into());
        }
        let finite = |p: Point| p.0.is_finite() && p.1.is_finite();
        if !finite(self.bounds.min)
            || !finite(self.bounds.max)
            || self.bounds.min.0 >= self.bounds.max.0
            || self.bounds.min.1 >= self.bounds.max.1
        {
            return Err(Invalid::new(
                Item::Bounds,
                "`min` must be finite and below and left of `max`",
            )
            .into());
        }
        let (b0, b1) = (self.bounds.min, self.bounds.max);
        if [b0.0, b0.1, b1.0, b1.1].iter().any(|c| c.abs() > MAX_COORD) {
            return Err(Invalid::new(
                Item::Scenario,
                format!("reach past ±{MAX_COORD}, the largest coordinate a wall may use"),
            )
            .field("bounds")
            .value(format!(
                "({}, {}) to ({}, {})",
                num(b0.0),
                num(b0.1),
                num(b1.0),
                num(b1.1)
            ))
            .into());
        }
        let diagonal = v(b1).distance(v(b0));
        self.check_obstacles_near_bounds(diagonal)?;
        for (i, h) in self.holds.iter().enumerate() {
            if !finite(h.pos) {
                return Err(Invalid::new(Item::Hold(i), "is not finite")
                    .field("pos")
                    .value(format!("{:?}", h.pos))
                    .into());
            }
            if h.pos.0 < b0.0 || h.pos.0 > b1.0 || h.pos.1 < b0.1 || h.pos.1 > b1.1 {
                return Err(Invalid::new(
                    Item::Hold(i),
                    format!(
                        "lies outside the bounds ({}, {}) to ({}, {})",
                        b0.0, b0.1, b1.0, b1.1
                    ),
                )
                .field("pos")
                .value(format!("({}, {})", h.pos.0, h.pos.1))
                .into());
            }
        }
        match self
            .holds
            .iter()
            .filter(|h| h.kind == HoldKind::Finish)
            .count()
        {
            0 => {
                return Err(Invalid::new(
                    Item::Scenario,
                    "no finish hold: mark one hold `kind: Finish`",
                )
                .into());
            }
            1 => {}
            n => {
                return Err(Invalid::new(
                    Item::Scenario,
                    format!("{n} finish holds; a wall has exactly one"),
                )
                .into());
            }
        }
        if self.roadmap.samples > MAX_SAMPLES {
            return Err(Invalid::new(
                Item::Roadmap,
                format!("is more than the {MAX_SAMPLES} this build allows"),
            )
            .field("samples")
            .value(self.roadmap.samples)
            .into());
        }
        self.check_roadmap_size()?;
        if !(0.0..=1.0).contains(&self.slip_probability) {
            return Err(Invalid::new(Item::Scenario, "must be between 0 and 1")
                .field("slip_probability")
                .value(self.slip_probability)
                .into());
        }
        let w = self.wind;
        if !(w.strength.is_finite()
            && w.direction.is_finite()
            && w.gusts.is_finite()
            && (0.0..=MAX_WIND).contains(&w.strength)
            && (0.0..=MAX_WIND).contains(&w.gusts))
        {
            return Err(Invalid::new(
                Item::Wind,
                format!(
                    "strength {} and gusts {} must each be from 0 to {MAX_WIND}, direction {} finite",
                    num(w.strength),
                    num(w.gusts),
                    num(w.direction)
                ),
            )
            .into());
        }
        if self.agents.is_empty() {
            return Err(Invalid::new(Item::Scenario, "no agents: add at least one climber").into());
        }
        if self.agents.len() > MAX_AGENTS {
            return Err(Invalid::new(
                Item::Scenario,
                format!(
                    "{} agents is more than the {MAX_AGENTS} a scenario may hold",
                    self.agents.len()
                ),
            )
            .into());
        }
        let obstacles = self.planner_obstacles()?;
        let mut names = std::collections::HashSet::with_capacity(self.agents.len());
        let holds = HoldIndex::new(&self.holds);
        for (index, a) in self.agents.iter().enumerate() {
            let item = || Item::Agent {
                index,
                name: a.name.clone(),
            };
            if !names.insert(a.name.as_str()) {
                return Err(Invalid::new(item(), "the name is used twice").into());
            }
            check_body(&item(), &a.body, a.solver, diagonal)?;
            if !(a.energy.is_finite() && a.energy > 0.0 && a.energy <= MAX_ENERGY) {
                return Err(Invalid::new(
                    item(),
                    format!("must be above 0 and at most {}", num(MAX_ENERGY)),
                )
                .field("energy")
                .value(num(a.energy))
                .into());
            }
            check_tuning(&item(), &a.tuning, a.energy, diagonal)?;
            if let Some(c) = a.color
                && !c.iter().all(|x| (0.0..=1.0).contains(x))
            {
                return Err(Invalid::new(item(), "must have each part from 0 to 1")
                    .field("color")
                    .value(format!("({}, {}, {})", c[0], c[1], c[2]))
                    .into());
            }
            if !finite(a.start) {
                return Err(Invalid::new(item(), "is not finite")
                    .field("start")
                    .value(format!("{:?}", a.start))
                    .into());
            }
            if let Some(k) = obstacles.iter().position(|o| o.contains(v(a.start))) {
                return Err(Invalid::new(item(), format!("is inside obstacle {k}"))
                    .field("start")
                    .value(format!("{:?}", a.start))
                    .into());
            }
            if holds.at(a.start).is_none() {
                return Err(Invalid::new(item(), "is not one of the holds")
                    .field("start")
                    .value(format!("{:?}", a.start))
                    .into());
            }
        }
        Ok(())
    }

    /// With `extra_edges`, every pair of milestones within `max_edge` is an edge: a build
    /// whose expected edge count passes [`MAX_EDGES`] is refused up front, before it runs
    /// for minutes. The milestones counted are the holds and the samples that fit
    /// `min_spacing` apart (hexagonal packing) in the bounds.
    fn check_roadmap_size(&self) -> Result<(), AgentError> {
        let r = &self.roadmap;
        if !r.extra_edges || !r.max_edge.is_finite() || !r.min_spacing.is_finite() {
            return Ok(());
        }
        let (b0, b1) = (v(self.bounds.min), v(self.bounds.max));
        let area = f64::from(b1.x - b0.x) * f64::from(b1.y - b0.y);
        let spacing = f64::from(r.min_spacing);
        let fit = if spacing > 0.0 {
            area / (0.866 * spacing * spacing)
        } else {
            f64::INFINITY
        };
        let n = self.holds.len() as f64 + (r.samples as f64).min(fit);
        let reach = f64::from(r.max_edge);
        let disc = std::f64::consts::PI * reach * reach;
        let edges = n * (n / area * disc).min(n) / 2.0;
        if edges > MAX_EDGES as f64 {
            return Err(Invalid::new(
                Item::Roadmap,
                format!(
                    "with extra_edges, about {edges:.1e} edges (about {n:.0} milestones, each within max_edge {} of {:.0} others) is more than the {MAX_EDGES} this build allows; lower samples or max_edge, raise min_spacing, or set extra_edges: false",
                    r.max_edge,
                    (n / area * disc).min(n)
                ),
            )
            .into());
        }
        Ok(())
    }

    /// Every obstacle's ends or centre lie within the bounds grown by their own width and
    /// height on every side, and its radius and margin are at most the bounds' diagonal.
    fn check_obstacles_near_bounds(&self, diagonal: f32) -> Result<(), AgentError> {
        let (b0, b1) = (v(self.bounds.min), v(self.bounds.max));
        let size = b1 - b0;
        let (lo, hi) = (b0 - size, b1 + size);
        // A coordinate that is not finite is the planner's to name (`planner_obstacles`).
        let near = |p: Point| {
            let p = v(p);
            !p.is_finite() || (p.cmpge(lo).all() && p.cmple(hi).all())
        };
        for (i, o) in self.obstacles.iter().enumerate() {
            let (points, sizes): (&[Point], [f32; 2]) = match o {
                ObstacleSpec::Segment { a, b, margin } => (&[*a, *b][..], [*margin, 0.0]),
                ObstacleSpec::Circle {
                    center,
                    radius,
                    margin,
                } => (std::slice::from_ref(center), [*radius, *margin]),
            };
            if let Some(p) = points.iter().find(|&&p| !near(p)) {
                return Err(Invalid::new(
                    Item::Obstacle(i),
                    format!(
                        "lies far outside the bounds ({}, {}) to ({}, {}); obstacles must lie within one wall's width and height of them",
                        b0.x, b0.y, b1.x, b1.y
                    ),
                )
                .value(format!("({}, {})", num(p.0), num(p.1)))
                .into());
            }
            if let Some(r) = sizes.iter().find(|r| r.abs() > diagonal) {
                return Err(Invalid::new(
                    Item::Obstacle(i),
                    format!("is larger than the wall's diagonal {diagonal:.1}"),
                )
                .field("size")
                .value(num(*r))
                .into());
            }
        }
        Ok(())
    }

    /// The obstacles as the planner's.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] naming the obstacle, with the planner's reason.
    pub fn planner_obstacles(&self) -> Result<Vec<planner::Obstacle>, AgentError> {
        self.obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| {
                match *o {
                    ObstacleSpec::Segment { a, b, margin } => {
                        planner::Obstacle::segment(v(a), v(b), margin)
                    }
                    ObstacleSpec::Circle {
                        center,
                        radius,
                        margin,
                    } => planner::Obstacle::circle(v(center), radius, margin),
                }
                .map_err(|e| Invalid::new(Item::Obstacle(i), e).into())
            })
            .collect()
    }
}

/// The most links a limb may have: what the batched IK takes.
pub const MAX_LINKS: usize = ik::batch::ChainBatch::MAX_LINKS;

fn check_links(item: &Item, what: &str, links: &[f32], diagonal: f32) -> Result<(), AgentError> {
    let invalid = |problem: String| Invalid::new(item.clone(), problem).field(what);
    if links.is_empty() {
        return Err(invalid("has no links".into()).into());
    }
    if links.len() > MAX_LINKS {
        return Err(invalid(format!(
            "has {} links; a limb has at most {MAX_LINKS}",
            links.len()
        ))
        .into());
    }
    if let Some((i, l)) = links
        .iter()
        .enumerate()
        .find(|(_, l)| !(l.is_finite() && **l > 0.0))
    {
        return Err(invalid(format!(
            "has link {i} of length {l}; lengths must be finite and > 0"
        ))
        .into());
    }
    let reach: f32 = links.iter().sum();
    if reach > diagonal {
        return Err(invalid(format!(
            "reaches {}, more than the wall's diagonal {diagonal:.1}",
            num(reach)
        ))
        .into());
    }
    Ok(())
}

fn check_body(
    item: &Item,
    body: &BodySpec,
    solver: ik::Solver,
    diagonal: f32,
) -> Result<(), AgentError> {
    let positive = |what: &str, x: f32| -> Result<(), AgentError> {
        let invalid =
            |problem: String| Invalid::new(item.clone(), problem).field(format!("body.{what}"));
        if !(x.is_finite() && x > 0.0) {
            Err(invalid("must be finite and > 0".into()).value(x).into())
        } else if x > diagonal {
            Err(
                invalid(format!("is more than the wall's diagonal {diagonal:.1}"))
                    .value(num(x))
                    .into(),
            )
        } else {
            Ok(())
        }
    };
    let limb = match body {
        BodySpec::Cartwheel { links } | BodySpec::Worm { links } => {
            check_links(item, "body.links", links, diagonal)?;
            links.len()
        }
        BodySpec::TwoArm {
            arm,
            neck_offset,
            limits,
        } => {
            check_links(item, "body.arm", arm, diagonal)?;
            positive("neck_offset", *neck_offset)?;
            check_ranges(item, limits, false)?;
            arm.len()
        }
        BodySpec::FourLimb {
            arm,
            leg,
            body,
            neck_offset,
            leg_offset,
            limits,
        } => {
            check_ranges(item, limits, true)?;
            check_links(item, "body.arm", arm, diagonal)?;
            check_links(item, "body.leg", leg, diagonal)?;
            positive("body", *body)?;
            positive("neck_offset", *neck_offset)?;
            let offset = || {
                Invalid::new(item.clone(), "")
                    .field("body.leg_offset")
                    .value(format!("({}, {})", num(leg_offset.0), num(leg_offset.1)))
            };
            if !(leg_offset.0.is_finite() && leg_offset.1.is_finite()) {
                return Err(Invalid {
                    problem: "is not finite".into(),
                    ..offset()
                }
                .into());
            }
            if leg_offset.0.abs() > diagonal || leg_offset.1.abs() > diagonal {
                return Err(Invalid {
                    problem: format!("reaches past the wall's diagonal {diagonal:.1}").into(),
                    ..offset()
                }
                .into());
            }
            if solver == ik::Solver::ClosedForm && leg.len() != 2 {
                return Err(Invalid::new(
                    item.clone(),
                    format!("needs 2-link limbs; the leg has {}", leg.len()),
                )
                .field("solver")
                .value(solver.id())
                .into());
            }
            arm.len()
        }
    };
    if !solver.fits(limb) {
        return Err(Invalid::new(
            item.clone(),
            format!("needs 2-link limbs; this body's limb has {limb}"),
        )
        .field("solver")
        .value(solver.id())
        .into());
    }
    Ok(())
}

/// Checks a body's joint ranges (see [`JointRanges`]): each finite with `min <= max`, a
/// shoulder or hip spanning at most a full turn, a fold from -180 to 180 degrees; a hip or
/// knee only on a body with legs.
fn check_ranges(item: &Item, r: &JointRanges, legs: bool) -> Result<(), AgentError> {
    let joints = [
        ("shoulder", r.shoulder, false),
        ("elbow", r.elbow, true),
        ("hip", r.hip, false),
        ("knee", r.knee, true),
    ];
    for (name, range, fold) in joints {
        let Some((min, max)) = range else { continue };
        let problem = if !legs && matches!(name, "hip" | "knee") {
            Some("is for a body with legs; a two-arm body has none".to_owned())
        } else if !(min.is_finite() && max.is_finite()) {
            Some("is not finite".to_owned())
        } else if min > max {
            Some("has its min above its max".to_owned())
        } else if fold && (min < -180.0 || max > 180.0) {
            Some("folds past 180 degrees either way".to_owned())
        } else if !fold && (max - min > 360.0 || min.abs() > 360.0 || max.abs() > 360.0) {
            Some("spans more than a full turn, or lies past 360 degrees".to_owned())
        } else {
            None
        };
        if let Some(problem) = problem {
            return Err(Invalid::new(item.clone(), problem)
                .field(format!("body.limits.{name}"))
                .value(format!("({}, {})", num(min), num(max)))
                .into());
        }
    }
    Ok(())
}

/// Checks each tuning value against its range (the table in `docs/wall-format.md`): speeds
/// above 0 and at most one radian, or one wall diagonal, a tick; fractions from 0 to 1; the
/// rest threshold below the climber's energy, so a rest ends.
fn check_tuning(item: &Item, t: &Tuning, energy: f32, diagonal: f32) -> Result<(), AgentError> {
    let per_tick = 60.0 * diagonal;
    // (field, value, lowest, whether the lowest is allowed, highest, whether it is allowed)
    let ranges = [
        ("limb_speed", t.limb_speed, 0.0, false, MAX_LIMB_SPEED, true),
        ("body_speed", t.body_speed, 0.0, false, per_tick, true),
        ("fall_speed", t.fall_speed, 0.0, false, per_tick, true),
        ("tired_speed", t.tired_speed, 0.0, false, 1.0, true),
        ("recovery", t.recovery, 0.0, false, MAX_ENERGY, true),
        ("move_cost", t.move_cost, 0.0, true, 1.0, false),
        ("rest_threshold", t.rest_threshold, 0.0, true, energy, false),
        ("slip_drop", t.slip_drop, 0.0, true, diagonal, true),
        ("sway", t.sway, 0.0, true, diagonal, true),
    ];
    for (field, x, lo, lo_ok, hi, hi_ok) in ranges {
        let above = if lo_ok { x >= lo } else { x > lo };
        let below = if hi_ok { x <= hi } else { x < hi };
        if !(x.is_finite() && above && below) {
            return Err(Invalid::new(
                item.clone(),
                format!(
                    "must be {} {} and {} {}",
                    if lo_ok { "at least" } else { "above" },
                    num(lo),
                    if hi_ok { "at most" } else { "below" },
                    num(hi)
                ),
            )
            .field(format!("tuning.{field}"))
            .value(num(x))
            .into());
        }
    }
    Ok(())
}

/// Finds the hold at a point (within `1e-3`, as a start must be) without a scan per
/// lookup: the exact position first, then the holds in the point's cell of a hashed grid.
pub(crate) struct HoldIndex {
    cells: std::collections::HashMap<(i64, i64), Vec<usize>>,
    holds: Vec<Vec2>,
}

impl HoldIndex {
    const CELL: f32 = 1.0;

    pub(crate) fn new(holds: &[HoldSpec]) -> Self {
        let mut cells: std::collections::HashMap<(i64, i64), Vec<usize>> =
            std::collections::HashMap::with_capacity(holds.len());
        let holds: Vec<Vec2> = holds.iter().map(|h| v(h.pos)).collect();
        for (i, p) in holds.iter().enumerate() {
            if p.is_finite() {
                cells.entry(Self::cell(*p)).or_default().push(i);
            }
        }
        Self { cells, holds }
    }

    fn cell(p: Vec2) -> (i64, i64) {
        // Saturating casts: a far coordinate only shares a cell with its neighbours.
        (
            (p.x / Self::CELL).floor() as i64,
            (p.y / Self::CELL).floor() as i64,
        )
    }

    /// The first hold within `1e-3` of `p`, by index.
    pub(crate) fn at(&self, p: Point) -> Option<usize> {
        let p = v(p);
        if !p.is_finite() {
            return None;
        }
        let (cx, cy) = Self::cell(p);
        let mut best: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(list) = self
                    .cells
                    .get(&(cx.saturating_add(dx), cy.saturating_add(dy)))
                else {
                    continue;
                };
                for &i in list {
                    if self.holds[i].distance(p) <= 1e-3 && best.is_none_or(|b| i < b) {
                        best = Some(i);
                    }
                }
            }
        }
        best
    }
}
