//! The probabilistic roadmap: milestones on the wall's holds, connected along the edges of
//! their Delaunay triangulation.
//!
//! PRM after Kavraki, Švestka, Latombe and Overmars, "Probabilistic Roadmaps for Path
//! Planning in High-Dimensional Configuration Spaces" (1996). Instead of testing every pair
//! of milestones (the original's O(n²) build), candidate edges are the edges of the
//! Delaunay triangulation (computed by the `spade` crate), which link each milestone to its
//! natural neighbours: O(n log n) to build, about 3n edges, and, among them, the short
//! moves a climber makes. An edge is kept when its length lies in `[min_edge, max_edge]`
//! (the report's cure for unreachable moves) and no obstacle's margin touches it.
//!
//! With [`RoadmapParams::extra_edges`] on, every pair of milestones within `max_edge` of
//! each other is also a candidate, so the roadmap holds every feasible move the reach
//! allows (longer moves across a hold that the triangulation routes around). It is off by
//! default: Delaunay neighbours already give near-shortest routes (the Delaunay graph is a
//! 2-spanner of the plane) with a third of the edges.
//!
//! Milestone ids are stable: they are kept in the vertex data, since spade's removal
//! renumbers its own handles, and are never reused. Edits (adding, moving and removing
//! holds and obstacles) update only the affected edges and return the [`Changes`] that an
//! incremental planner ([`crate::DStarLite`]) needs.

//!
//! # Layout
//! The roadmap's parts each have a file: the types and the [`Roadmap`] itself here, its
//! build in `build`, its queries in `query` and its edits in `edit`; the edges (lists, flat
//! arrays and components) in `edges`, the spade adapter in `triangulation`, the sampler in
//! `sample`, and serde in `serde_impl`. Searches over the roadmap are [`crate::astar`] and
//! [`crate::dstar_lite`].

mod build;
mod edges;
mod edit;
mod query;
mod sample;
#[cfg(feature = "serde")]
mod serde_impl;
mod triangulation;

use glam::Vec2;
use spade::DelaunayTriangulation;
use spade::handles::FixedVertexHandle;

use crate::grid::Grid;
use crate::{Obstacle, Obstacles, PlannerError};
use edges::Edges;
pub use sample::Sampling;
use triangulation::Vertex;

/// A milestone's stable identifier. Hand-placed holds get ids `0..holds.len()` in order,
/// sampled milestones the ids after them, and added milestones fresh ids; ids are never
/// reused after a removal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MilestoneId(pub u32);

impl MilestoneId {
    /// The id as an index into per-milestone arrays.
    #[inline]
    #[must_use]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for MilestoneId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// How edges are chosen. Build with struct update syntax:
/// `RoadmapParams { max_edge: 12.0, ..Default::default() }`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct RoadmapParams {
    /// Shortest edge kept, in wall units (default: `0.0`).
    pub min_edge: f32,
    /// Longest edge kept, in wall units: about the agent's reach (default: `25.0`).
    pub max_edge: f32,
    /// Also connect milestones within `max_edge` that are not Delaunay neighbours
    /// (default: `false`; see the module docs).
    pub extra_edges: bool,
}

impl Default for RoadmapParams {
    fn default() -> Self {
        Self {
            min_edge: 0.0,
            max_edge: 25.0,
            extra_edges: false,
        }
    }
}

impl RoadmapParams {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`PlannerError::InvalidParameter`] or [`PlannerError::EmptyEdgeRange`].
    pub fn validate(&self) -> Result<(), PlannerError> {
        if !(self.min_edge.is_finite() && self.min_edge >= 0.0) {
            return Err(PlannerError::InvalidParameter {
                name: "min_edge",
                value: self.min_edge,
                expected: "finite and >= 0",
            });
        }
        if !(self.max_edge.is_finite() && self.max_edge > 0.0) {
            return Err(PlannerError::InvalidParameter {
                name: "max_edge",
                value: self.max_edge,
                expected: "finite and > 0",
            });
        }
        if self.min_edge > self.max_edge {
            return Err(PlannerError::EmptyEdgeRange {
                min: self.min_edge,
                max: self.max_edge,
            });
        }
        Ok(())
    }
}

/// The most milestones (holds, samples and added ones) a roadmap holds: 16,777,216.
pub const MAX_MILESTONES: usize = 1 << 24;

/// What a roadmap is built from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Wall {
    /// Hand-placed holds (milestone ids `0..holds.len()`).
    pub holds: Vec<Vec2>,
    /// Obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Sampled milestones, if any.
    pub sampling: Option<Sampling>,
}

/// A stage of [`Roadmap::build_reporting`], told as it begins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum BuildStage {
    /// Sampling milestones in the bounds, clear of the obstacles.
    Sampling,
    /// The Delaunay triangulation of the milestones (spade), the longest stage.
    Triangulating,
    /// Checking the candidate edges against the obstacles, and the components.
    Connecting,
}

impl std::fmt::Display for BuildStage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Sampling => "sampling milestones",
            Self::Triangulating => "triangulating",
            Self::Connecting => "connecting edges",
        })
    }
}

/// An edge cost function: the cost of moving from one milestone position to another.
/// It must return a finite value >= 0; A* stays exact for any such function (its heuristic
/// is scaled by the smallest cost-to-length ratio on the roadmap).
pub type CostFn = fn(Vec2, Vec2) -> f32;

/// The default edge cost: Euclidean length (worked out in f64, so holds more than
/// 1.8e19 apart get their length, not infinity).
#[must_use]
pub fn length_cost(a: Vec2, b: Vec2) -> f32 {
    span(a, b)
}

/// The distance between two points, without the f32 overflow of squaring large offsets
/// (f32 where that is finite, so ordinary walls keep their exact lengths).
#[expect(
    clippy::cast_possible_truncation,
    reason = "at most sqrt(2) times f32::MAX"
)]
pub(crate) fn span(a: Vec2, b: Vec2) -> f32 {
    let d = a.distance(b);
    if d.is_finite() {
        return d;
    }
    let (dx, dy) = (
        f64::from(b.x) - f64::from(a.x),
        f64::from(b.y) - f64::from(a.y),
    );
    (dx * dx + dy * dy).sqrt() as f32
}

/// One end of an edge, with the edge's cost.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Edge {
    /// The milestone at the other end.
    pub to: MilestoneId,
    /// The cost of the move.
    pub cost: f32,
}

/// What an edit changed, for incremental planners.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Changes {
    /// Edges added, removed, or whose cost changed, as unordered pairs.
    pub edges: Vec<(MilestoneId, MilestoneId)>,
    /// Milestones added, removed or moved.
    pub milestones: Vec<MilestoneId>,
}

impl Changes {
    /// Whether nothing changed.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty() && self.milestones.is_empty()
    }

    /// Appends another edit's changes.
    pub fn extend(&mut self, other: Changes) {
        self.edges.extend(other.edges);
        self.milestones.extend(other.milestones);
    }
}

/// `cost` for the edge `from`-`to` if it is finite and non-negative, else
/// [`PlannerError::InvalidEdgeCost`].
fn check_cost(from: MilestoneId, to: MilestoneId, cost: f32) -> Result<f32, PlannerError> {
    if cost.is_finite() && cost >= 0.0 {
        Ok(cost)
    } else {
        Err(PlannerError::InvalidEdgeCost { from, to, cost })
    }
}

/// An edge as the build finds it: both ends and the cost.
type FoundEdge = (MilestoneId, MilestoneId, f32);

/// Walls with at least this many milestones build their radius index and clearances on a
/// second thread while spade triangulates.
const PARALLEL_BUILD: usize = 4096;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Slot {
    position: Vec2,
    handle: FixedVertexHandle,
    /// Inside an obstacle added after it: kept (it is the user's hold) but isolated.
    inside_obstacle: bool,
}

/// A roadmap over a wall's milestones. See the module docs.
///
/// ```
/// use planner::{Roadmap, RoadmapParams, Wall, MilestoneId};
/// use glam::Vec2;
/// let wall = Wall {
///     holds: vec![Vec2::new(0.0, 0.0), Vec2::new(5.0, 5.0), Vec2::new(0.0, 10.0), Vec2::new(-5.0, 5.0)],
///     ..Default::default()
/// };
/// let roadmap = Roadmap::build(&wall, RoadmapParams { max_edge: 8.0, ..Default::default() })?;
/// assert_eq!(roadmap.milestone_count(), 4);
/// // The diagonals are 10 long: only the four sides (length 7.07) are kept.
/// assert_eq!(roadmap.edge_count(), 4);
/// assert!(roadmap.connected(MilestoneId(0), MilestoneId(2)));
/// # Ok::<(), planner::PlannerError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Roadmap {
    params: RoadmapParams,
    obstacles: Obstacles,
    triangulation: DelaunayTriangulation<Vertex>,
    slots: Vec<Option<Slot>>,
    /// The edges and the connected components.
    edges: Edges,
    /// The live milestones, for radius queries.
    buckets: Grid<MilestoneId>,
    cost_fn: CostFn,
    min_cost_ratio: f32,
    /// Which build this roadmap descends from (clones and edits keep it): a [`DStarLite`]
    /// planner is tied to it.
    ///
    /// [`DStarLite`]: crate::DStarLite
    lineage: u64,
}

/// A fresh [`Roadmap::lineage`] for each build.
fn next_lineage() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl PartialEq for Roadmap {
    /// Same parameters, obstacles, milestones (ids and positions) and edges (with costs),
    /// in any order.
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params
            && self.obstacles == other.obstacles
            && self.slots.len() == other.slots.len()
            && self.slots.iter().zip(&other.slots).all(|(a, b)| {
                a.map(|s| (s.position, s.inside_obstacle))
                    == b.map(|s| (s.position, s.inside_obstacle))
            })
            && (0..self.slots.len() as u32)
                .map(MilestoneId)
                .all(|id| sorted(self.edges.of(id)) == sorted(other.edges.of(id)))
    }
}

impl Roadmap {
    fn slot(&self, id: MilestoneId) -> Option<Slot> {
        self.slots.get(id.index()).copied().flatten()
    }
}

/// The grid of milestone positions for radius queries, over `points` with cells of about
/// `cell` (coarser if that would make more than a million cells).
fn milestone_grid(cell: f32, points: &[Vec2]) -> Grid<MilestoneId> {
    let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for &p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if points.is_empty() {
        (lo, hi) = (Vec2::ZERO, Vec2::ONE);
    }
    let span = (hi - lo).max(Vec2::splat(1e-3));
    let cell = cell.max(1e-3).max((span.x * span.y / 1.0e6).sqrt());
    Grid::new(lo, span, cell)
}

fn sorted(edges: &[Edge]) -> Vec<(MilestoneId, u32)> {
    let mut v: Vec<(MilestoneId, u32)> = edges.iter().map(|e| (e.to, e.cost.to_bits())).collect();
    v.sort_unstable();
    v
}
