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

use std::collections::HashMap;

use glam::Vec2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use spade::handles::FixedVertexHandle;
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use crate::error::{check_placeable, check_point};
use crate::{Obstacle, Obstacles, PlannerError};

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

/// Seeded uniform sampling of milestones in a rectangle, at least `min_spacing` apart
/// (from each other and from the hand-placed holds), outside every obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sampling {
    /// How many milestones to place. Fewer are placed when the region is full (after
    /// `30 * count` tries).
    pub count: usize,
    /// Lower-left corner of the region.
    pub min: Vec2,
    /// Upper-right corner of the region.
    pub max: Vec2,
    /// Least distance between milestones (0 for none).
    pub min_spacing: f32,
    /// Seed of the PCG-64 generator: the same seed gives the same milestones everywhere.
    pub seed: u64,
}

impl Sampling {
    fn validate(&self) -> Result<(), PlannerError> {
        check_point("sampling corner", self.min)?;
        check_point("sampling corner", self.max)?;
        if self.min.x >= self.max.x || self.min.y >= self.max.y {
            return Err(PlannerError::InvalidParameter {
                name: "max",
                value: self.max.x.min(self.max.y),
                expected: "above and to the right of `min`",
            });
        }
        if !(self.min_spacing.is_finite() && self.min_spacing >= 0.0) {
            return Err(PlannerError::InvalidParameter {
                name: "min_spacing",
                value: self.min_spacing,
                expected: "finite and >= 0",
            });
        }
        Ok(())
    }
}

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

#[derive(Debug, Clone, Copy)]
struct Vertex {
    position: Point2<f64>,
    id: MilestoneId,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

fn point(p: Vec2) -> Point2<f64> {
    Point2::new(f64::from(p.x), f64::from(p.y))
}

/// The inverse of [`point`] (exact for the points it made).
#[expect(clippy::cast_possible_truncation, reason = "the f64 came from an f32")]
fn vec2(p: Point2<f64>) -> Vec2 {
    Vec2::new(p.x as f32, p.y as f32)
}

/// Puts `vertices` in the order spade's bulk load sorts them into, so that its own sort
/// finds them sorted in one pass: it orders by squared distance from the mean position,
/// farthest first, then by `x` and `y`, and computes the distance in every comparison,
/// which here is done once per vertex. The mean depends on the summation order, so the
/// sort is repeated until the mean of the sorted vertices is the one they are sorted by
/// (at once, in practice). The triangulation is the same whatever order spade gets;
/// this only saves time.
fn presort_for_spade(vertices: &mut Vec<Vertex>) {
    // spade's arithmetic, operation for operation.
    let mean = |vertices: &[Vertex]| {
        let (mut x, mut y) = (0.0_f64, 0.0_f64);
        for v in vertices {
            x += v.position.x;
            y += v.position.y;
        }
        let scale = 1.0 / vertices.len() as f64;
        (x * scale, y * scale)
    };
    // A total order on floats that agrees with `<` for all but -0.0 and 0.0.
    let ordered = |f: f64| {
        let bits = f.to_bits();
        if bits >> 63 == 1 {
            !bits
        } else {
            bits | 1 << 63
        }
    };
    let mut center = mean(vertices);
    // Sorted by the distance alone, a short key; runs of equal distances (rare) are then
    // put in order by position.
    let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(vertices.len());
    for _ in 0..4 {
        keyed.clear();
        keyed.extend(vertices.iter().enumerate().map(|(i, v)| {
            let (dx, dy) = (center.0 - v.position.x, center.1 - v.position.y);
            let d2 = dx * dx + dy * dy;
            (!d2.to_bits(), i as u32)
        }));
        keyed.sort_unstable();
        let position = |k: &(u64, u32)| {
            let p = vertices[k.1 as usize].position;
            (ordered(p.x), ordered(p.y), k.1)
        };
        for run in keyed.chunk_by_mut(|x, y| x.0 == y.0) {
            if run.len() > 1 {
                run.sort_unstable_by_key(position);
            }
        }
        *vertices = keyed.iter().map(|k| vertices[k.1 as usize]).collect();
        let again = mean(vertices);
        if again == center {
            break;
        }
        center = again;
    }
}

/// Whether this machine has a second core for the build's helper thread. Asked once:
/// the standard library reads several cgroup files to answer.
fn two_cores() -> bool {
    static TWO: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *TWO.get_or_init(|| std::thread::available_parallelism().is_ok_and(|n| n.get() > 1))
}

/// Runs `here` on this thread and `helper` on a scoped second one at the same time when
/// `parallel` holds, else (or when no thread can be had) one after the other, here; a panic
/// in the helper resumes here.
fn alongside<A, B: Send>(
    parallel: bool,
    here: impl FnOnce() -> A,
    helper: impl Fn() -> B + Sync,
) -> (A, B) {
    if !parallel {
        return (here(), helper());
    }
    std::thread::scope(|scope| {
        let spawned = std::thread::Builder::new().spawn_scoped(scope, &helper);
        let a = here();
        let b = match spawned {
            Ok(handle) => handle
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            Err(_) => helper(),
        };
        (a, b)
    })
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
    /// Each milestone's edges as edits change them. A fresh build leaves this empty and
    /// the flat arrays below hold the edges; the first edit fills it from them.
    adjacency: Vec<Vec<Edge>>,
    /// The edges flattened for searches (rebuilt after each edit): milestone `i`'s edges
    /// are `csr_edges[csr_offsets[i]..csr_offsets[i + 1]]`.
    csr_offsets: Vec<u32>,
    csr_edges: Vec<Edge>,
    component: Vec<u32>,
    buckets: Buckets,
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
                .all(|id| sorted(self.adj(id)) == sorted(other.adj(id)))
    }
}

fn sorted(edges: &[Edge]) -> Vec<(MilestoneId, u32)> {
    let mut v: Vec<(MilestoneId, u32)> = edges.iter().map(|e| (e.to, e.cost.to_bits())).collect();
    v.sort_unstable();
    v
}

/// A uniform grid of milestone positions for radius queries. Points outside the grid's
/// bounds (added by later edits) live in the border cells; queries clamp the same way, so
/// they still find them.
#[derive(Debug, Clone, Default)]
struct Buckets {
    origin: Vec2,
    cell: f32,
    cols: i32,
    rows: i32,
    cells: Vec<Vec<MilestoneId>>,
}

impl Buckets {
    /// A grid over `points` with cells of about `cell` (coarser if that would make more
    /// than a million cells).
    fn new(cell: f32, points: &[Vec2]) -> Self {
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
        let cols = ((span.x / cell).floor() as i32 + 1).max(1);
        let rows = ((span.y / cell).floor() as i32 + 1).max(1);
        Self {
            origin: lo,
            cell,
            cols,
            rows,
            cells: vec![Vec::new(); (cols * rows) as usize],
        }
    }

    /// A grid over `points`, holding each as the milestone of its index.
    fn filled(cell: f32, points: &[Vec2]) -> Self {
        let mut grid = Self::new(cell, points);
        let cells: Vec<usize> = points.iter().map(|&p| grid.index_of(p)).collect();
        let mut count = vec![0usize; grid.cells.len()];
        for &c in &cells {
            count[c] += 1;
        }
        for (bucket, &n) in grid.cells.iter_mut().zip(&count) {
            bucket.reserve_exact(n);
        }
        for (i, &c) in cells.iter().enumerate() {
            grid.cells[c].push(MilestoneId(i as u32));
        }
        grid
    }

    fn index_of(&self, p: Vec2) -> usize {
        let (c, r) = self.cell_of(p);
        (r * self.cols + c) as usize
    }

    fn cell_of(&self, p: Vec2) -> (i32, i32) {
        let q = (p - self.origin) / self.cell;
        // Clamp in f32 first: the casts saturate, and negatives go to the border.
        let c = q.x.clamp(0.0, (self.cols - 1) as f32) as i32;
        let r = q.y.clamp(0.0, (self.rows - 1) as f32) as i32;
        (c, r)
    }

    fn insert(&mut self, id: MilestoneId, p: Vec2) {
        let (c, r) = self.cell_of(p);
        self.cells[(r * self.cols + c) as usize].push(id);
    }

    fn remove(&mut self, id: MilestoneId, p: Vec2) {
        let (c, r) = self.cell_of(p);
        self.cells[(r * self.cols + c) as usize].retain(|&x| x != id);
    }

    /// Every id stored within `radius` of `p`, and maybe a little farther: the caller checks.
    fn near(&self, p: Vec2, radius: f32, out: &mut Vec<MilestoneId>) {
        out.clear();
        let (c0, r0) = self.cell_of(p - Vec2::splat(radius));
        let (c1, r1) = self.cell_of(p + Vec2::splat(radius));
        for r in r0..=r1 {
            for c in c0..=c1 {
                out.extend_from_slice(&self.cells[(r * self.cols + c) as usize]);
            }
        }
    }
}

/// A grid for the spacing test while sampling: cells of `spacing / √2`, so each holds at
/// most one point, and a candidate only needs the 5x5 cells around its own.
struct SpacingGrid {
    origin: Vec2,
    cell: f32,
    cols: i32,
    rows: i32,
    cells: Vec<u32>,
}

impl SpacingGrid {
    fn new(lo: Vec2, hi: Vec2, spacing: f32) -> Option<Self> {
        let cell = spacing / std::f32::consts::SQRT_2;
        let span = hi - lo;
        let cols = (span.x / cell).floor() + 1.0;
        let rows = (span.y / cell).floor() + 1.0;
        if spacing.is_nan() || spacing <= 0.0 || cols * rows > 16.0e6 {
            return None;
        }
        Some(Self {
            origin: lo,
            cell,
            cols: cols as i32,
            rows: rows as i32,
            cells: vec![u32::MAX; (cols * rows) as usize],
        })
    }

    fn cell_of(&self, p: Vec2) -> Option<(i32, i32)> {
        let q = (p - self.origin) / self.cell;
        if q.x < 0.0 || q.y < 0.0 {
            return None;
        }
        // Non-negative, so truncation is floor.
        let (c, r) = (q.x as i32, q.y as i32);
        (c < self.cols && r < self.rows).then_some((c, r))
    }

    /// Whether `p` keeps `spacing` from every point placed (outside points are ignored
    /// here and checked by the caller).
    fn clear(&self, p: Vec2, spacing: f32, positions: &[Vec2]) -> bool {
        let Some((c, r)) = self.cell_of(p) else {
            return true;
        };
        for rr in (r - 2).max(0)..=(r + 2).min(self.rows - 1) {
            for cc in (c - 2).max(0)..=(c + 2).min(self.cols - 1) {
                let i = self.cells[(rr * self.cols + cc) as usize];
                if i != u32::MAX && positions[i as usize].distance(p) < spacing {
                    return false;
                }
            }
        }
        true
    }

    /// Stores point `index` in its cell; `false` when it is outside the grid or the cell
    /// is taken.
    fn try_insert(&mut self, index: usize, p: Vec2) -> bool {
        let Some((c, r)) = self.cell_of(p) else {
            return false;
        };
        let slot = &mut self.cells[(r * self.cols + c) as usize];
        if *slot != u32::MAX {
            return false;
        }
        *slot = index as u32;
        true
    }
}

impl Roadmap {
    /// Which build this roadmap descends from: every [`Roadmap::build`] (and every
    /// deserialized roadmap) gets a new one, clones and edits keep it. A
    /// [`DStarLite`](crate::DStarLite) planner answers only to roadmaps of its own lineage.
    #[must_use]
    pub fn lineage(&self) -> u64 {
        self.lineage
    }

    /// Builds the roadmap of a wall: holds and sampled milestones, Delaunay candidate
    /// edges filtered by length and obstacles, and connected components.
    ///
    /// # Performance
    /// About 7 to 12 ms for 10,000 milestones and 450 obstacles on two cores (see
    /// `BENCHMARKS.md`), most of it spade's triangulation. On walls of 4,096 milestones or
    /// more, and when the machine has a second core, a scoped second thread tests the
    /// sampling candidates against the obstacles, computes each milestone's clearance and
    /// the radius index during the triangulation, and checks half of the edges. The
    /// roadmap is the same, bit for bit, with one thread or two.
    ///
    /// # Errors
    /// [`PlannerError::NonFinite`] for a bad hold, [`PlannerError::HoldInsideObstacle`],
    /// [`PlannerError::DuplicateHold`], [`PlannerError::EmptyWall`], and the parameter,
    /// sampling and obstacle errors.
    pub fn build(wall: &Wall, params: RoadmapParams) -> Result<Self, PlannerError> {
        Self::build_reporting(wall, params, &mut |_| {})
    }

    /// [`Roadmap::build`], telling `report` as each stage of the build begins, so that a
    /// caller can show progress on a large wall (the stages of a million-milestone build
    /// take seconds each).
    ///
    /// ```
    /// use planner::{BuildStage, Roadmap, RoadmapParams, Sampling, Wall};
    /// use glam::Vec2;
    /// let wall = Wall {
    ///     holds: vec![Vec2::ZERO],
    ///     obstacles: vec![],
    ///     sampling: Some(Sampling { count: 100, min: Vec2::splat(-10.0), max: Vec2::splat(10.0), min_spacing: 1.0, seed: 1 }),
    /// };
    /// let mut stages = Vec::new();
    /// Roadmap::build_reporting(&wall, RoadmapParams::default(), &mut |s| stages.push(s))?;
    /// assert_eq!(stages, [BuildStage::Sampling, BuildStage::Triangulating, BuildStage::Connecting]);
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    ///
    /// # Errors
    /// As [`Roadmap::build`].
    pub fn build_reporting(
        wall: &Wall,
        params: RoadmapParams,
        report: &mut dyn FnMut(BuildStage),
    ) -> Result<Self, PlannerError> {
        params.validate()?;
        let obstacles = Obstacles::new(wall.obstacles.clone())?;
        for (hold, &h) in wall.holds.iter().enumerate() {
            check_placeable("hold", hold, h)?;
        }
        let asked = wall
            .holds
            .len()
            .saturating_add(wall.sampling.map_or(0, |s| s.count));
        if asked > MAX_MILESTONES {
            return Err(PlannerError::TooManyMilestones {
                count: asked,
                max: MAX_MILESTONES,
            });
        }
        for (hold, &p) in wall.holds.iter().enumerate() {
            if let Some(obstacle) = obstacles.containing(p) {
                return Err(PlannerError::HoldInsideObstacle {
                    hold,
                    point: p,
                    obstacle,
                });
            }
        }
        let mut positions: Vec<Vec2> =
            Vec::with_capacity(wall.holds.len() + wall.sampling.map_or(0, |s| s.count));
        {
            let mut exact: HashMap<(u32, u32), usize> = HashMap::with_capacity(wall.holds.len());
            for (hold, &p) in wall.holds.iter().enumerate() {
                // +0.0 folds -0.0 into 0.0 so that equal positions have equal bits.
                let key = ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
                if let Some(&existing) = exact.get(&key) {
                    return Err(PlannerError::DuplicateHold {
                        hold,
                        point: p,
                        existing: MilestoneId(existing as u32),
                    });
                }
                exact.insert(key, hold);
                positions.push(p);
            }
        }
        if let Some(sampling) = wall.sampling {
            sampling.validate()?;
            report(BuildStage::Sampling);
            sample(&sampling, &obstacles, &mut positions);
        }
        if positions.is_empty() {
            return Err(PlannerError::EmptyWall);
        }
        let mut vertices: Vec<Vertex> = positions
            .iter()
            .enumerate()
            .map(|(i, &p)| Vertex {
                position: point(p),
                id: MilestoneId(i as u32),
            })
            .collect();
        report(BuildStage::Triangulating);
        presort_for_spade(&mut vertices);
        // The triangulation is the longest step. The radius index and each milestone's
        // clearance from the obstacles need only the positions, so on a large wall a
        // second thread computes them meanwhile; the result is the same either way.
        let cap = 0.5 * params.max_edge;
        let side = || {
            let buckets = Buckets::filled(params.max_edge, &positions);
            let clearance: Vec<f32> = positions
                .iter()
                .map(|&p| obstacles.clearance(p, cap))
                .collect();
            (buckets, clearance)
        };
        let parallel = positions.len() >= PARALLEL_BUILD && two_cores();
        let (triangulation, (buckets, clearance)) = alongside(
            parallel,
            || DelaunayTriangulation::<Vertex>::bulk_load(vertices),
            side,
        );
        let triangulation = triangulation.map_err(|_| PlannerError::NonFinite {
            what: "milestone",
            point: Vec2::NAN,
        })?;
        let mut slots: Vec<Option<Slot>> = vec![None; positions.len()];
        for v in triangulation.vertices() {
            let id = v.data().id;
            slots[id.index()] = Some(Slot {
                position: positions[id.index()],
                handle: v.fix(),
                inside_obstacle: false,
            });
        }
        let mut roadmap = Self {
            params,
            obstacles,
            triangulation,
            slots,
            adjacency: Vec::new(),
            csr_offsets: Vec::new(),
            csr_edges: Vec::new(),
            component: Vec::new(),
            buckets,
            cost_fn: length_cost,
            min_cost_ratio: 1.0,
            lineage: next_lineage(),
        };
        if roadmap.slots.iter().any(Option::is_none) {
            // spade merged an exact duplicate (sampling with no spacing): index only the
            // live milestones.
            roadmap.rebuild_buckets();
        }
        report(BuildStage::Connecting);
        roadmap.connect_built(&clearance, parallel)?;
        Ok(roadmap)
    }

    /// A roadmap from its stored parts; the radius index is built here, the edge array and
    /// components by [`Roadmap::update_components`], the cost ratio by the caller.
    #[cfg(feature = "serde")]
    fn from_parts(
        params: RoadmapParams,
        obstacles: Obstacles,
        triangulation: DelaunayTriangulation<Vertex>,
        slots: Vec<Option<Slot>>,
        adjacency: Vec<Vec<Edge>>,
    ) -> Self {
        let mut roadmap = Self {
            params,
            obstacles,
            triangulation,
            slots,
            adjacency,
            csr_offsets: Vec::new(),
            csr_edges: Vec::new(),
            component: Vec::new(),
            buckets: Buckets::default(),
            cost_fn: length_cost,
            min_cost_ratio: 1.0,
            lineage: next_lineage(),
        };
        roadmap.rebuild_buckets();
        roadmap
    }

    /// Recomputes every edge from the triangulation (and the extra candidates).
    fn connect_all(&mut self) -> Result<(), PlannerError> {
        // Delaunay edges are unique, so they are collected first and laid out with exact
        // capacities; extra edges then go through the checked path.
        let mut found: Vec<FoundEdge> = Vec::with_capacity(3 * self.slots.len());
        for e in self.triangulation.undirected_edges() {
            let [a, b] = e.vertices();
            let (a, b) = (a.data().id, b.data().id);
            if let Some(cost) = self.valid_edge(a, b)? {
                found.push((a, b, cost));
            }
        }
        self.lay_out(found)?;
        self.refresh_cost_ratio();
        Ok(())
    }

    /// [`Roadmap::connect_all`] for a fresh build, where no milestone is covered: an edge
    /// whose ends' clearances (`clearance[id]`, from [`Obstacles::clearance`]) add up to
    /// more than its length is clear without the exact obstacle test. On a large wall the
    /// two halves of the edge list are checked on two threads. The edges, their order and
    /// the cost ratio are the same as `connect_all`'s.
    fn connect_built(&mut self, clearance: &[f32], parallel: bool) -> Result<(), PlannerError> {
        let count = self.triangulation.num_undirected_edges();
        let (found, ratio) = if parallel {
            let half = count / 2;
            let this = &*self;
            let (first, second) = alongside(
                true,
                || this.check_delaunay_edges(0..half, clearance),
                || this.check_delaunay_edges(half..count, clearance),
            );
            let ((mut found, a), (rest, b)) = (first?, second?);
            found.extend(rest);
            (found, a.min(b))
        } else {
            self.check_delaunay_edges(0..count, clearance)?
        };
        self.min_cost_ratio = ratio;
        if self.params.extra_edges {
            self.lay_out(found)?;
            self.refresh_cost_ratio();
            self.update_components();
        } else {
            // The edges go straight into the flat arrays; the adjacency lists stay empty
            // until an edit needs them.
            let slots = &self.slots;
            let ((offsets, edges), component) = alongside(
                parallel,
                || flat_arrays(slots.len(), &found),
                || label_components(slots, found.iter().map(|e| (e.0.index(), e.1.index()))),
            );
            self.adjacency = Vec::new();
            (self.csr_offsets, self.csr_edges, self.component) = (offsets, edges, component);
        }
        Ok(())
    }

    /// The valid Delaunay edges among the undirected edges `range` (by spade's index),
    /// in order, with the least cost-to-length ratio among them.
    fn check_delaunay_edges(
        &self,
        range: std::ops::Range<usize>,
        clearance: &[f32],
    ) -> Result<(Vec<FoundEdge>, f32), PlannerError> {
        let mut found = Vec::with_capacity(range.len());
        let (min, max) = (self.params.min_edge, self.params.max_edge);
        let mut ratio = 1.0_f32;
        let edges = self.triangulation.undirected_edges();
        for e in edges.skip(range.start).take(range.len()) {
            let [va, vb] = e.vertices();
            let (a, b) = (va.data().id, vb.data().id);
            // Exact: the f64 positions were made from these f32 ones.
            let (pa, pb) = (vec2(va.data().position), vec2(vb.data().position));
            let length = span(pa, pb);
            if length < min || length > max {
                continue;
            }
            // Rounding in the distances is far below this slack, so the shortcut never
            // passes an edge that the exact test would block.
            let slack = 1e-5 * (1.0 + pa.abs().max(pb.abs()).max_element());
            if clearance[a.index()] + clearance[b.index()] <= length + slack
                && self.obstacles.blocks(pa, pb)
            {
                continue;
            }
            let cost = self.checked_cost(a, b, pa, pb)?;
            if length > 0.0 {
                ratio = ratio.min(cost / length);
            }
            found.push((a, b, cost));
        }
        Ok((found, ratio))
    }

    /// The adjacency lists for an edit, filled from the flat arrays if a fresh build left
    /// them empty.
    fn lists(&mut self) -> &mut Vec<Vec<Edge>> {
        if self.adjacency.is_empty() {
            self.adjacency = (0..self.slots.len() as u32)
                .map(|i| self.neighbors(MilestoneId(i)).to_vec())
                .collect();
        }
        &mut self.adjacency
    }

    /// Stores the Delaunay edges `found` as the adjacency lists, then adds the extra edges
    /// if the parameters ask for them.
    fn lay_out(&mut self, found: Vec<FoundEdge>) -> Result<(), PlannerError> {
        self.adjacency.resize_with(self.slots.len(), Vec::new);
        let mut degree = vec![0usize; self.slots.len()];
        for &(a, b, _) in &found {
            degree[a.index()] += 1;
            degree[b.index()] += 1;
        }
        for (adj, &d) in self.adjacency.iter_mut().zip(&degree) {
            adj.clear();
            adj.reserve_exact(d);
        }
        for (a, b, cost) in found {
            self.adjacency[a.index()].push(Edge { to: b, cost });
            self.adjacency[b.index()].push(Edge { to: a, cost });
        }
        if self.params.extra_edges {
            let mut near = Vec::new();
            for i in 0..self.slots.len() {
                let a = MilestoneId(i as u32);
                let Some(slot) = self.slots[i] else { continue };
                self.buckets
                    .near(slot.position, self.params.max_edge, &mut near);
                for &b in near.iter().filter(|&&b| b > a) {
                    self.try_connect(a, b)?;
                }
            }
        }
        Ok(())
    }

    /// The cost of the edge `a`-`b` if it would be valid: both live and uncovered, length
    /// in range, clear of obstacles.
    fn valid_edge(&self, a: MilestoneId, b: MilestoneId) -> Result<Option<f32>, PlannerError> {
        let (Some(sa), Some(sb)) = (self.slot(a), self.slot(b)) else {
            return Ok(None);
        };
        if sa.inside_obstacle || sb.inside_obstacle {
            return Ok(None);
        }
        let (pa, pb) = (sa.position, sb.position);
        let length = span(pa, pb);
        if length < self.params.min_edge
            || length > self.params.max_edge
            || self.obstacles.blocks(pa, pb)
        {
            return Ok(None);
        }
        self.checked_cost(a, b, pa, pb).map(Some)
    }

    /// The cost function's cost of the edge `a`-`b` (at `pa`, `pb`), checked.
    fn checked_cost(
        &self,
        a: MilestoneId,
        b: MilestoneId,
        pa: Vec2,
        pb: Vec2,
    ) -> Result<f32, PlannerError> {
        check_cost(a, b, (self.cost_fn)(pa, pb))
    }

    /// Adds the edge `a`-`b` if it is valid and new; returns whether it was added.
    fn try_connect(&mut self, a: MilestoneId, b: MilestoneId) -> Result<bool, PlannerError> {
        if a == b || self.has_edge(a, b) {
            return Ok(false);
        }
        let Some(cost) = self.valid_edge(a, b)? else {
            return Ok(false);
        };
        let lists = self.lists();
        lists[a.index()].push(Edge { to: b, cost });
        lists[b.index()].push(Edge { to: a, cost });
        if let (Some(pa), Some(pb)) = (self.position(a), self.position(b)) {
            let length = span(pa, pb);
            if length > 0.0 {
                self.min_cost_ratio = self.min_cost_ratio.min(cost / length);
            }
        }
        Ok(true)
    }

    fn disconnect(&mut self, a: MilestoneId, b: MilestoneId) {
        let lists = self.lists();
        lists[a.index()].retain(|e| e.to != b);
        lists[b.index()].retain(|e| e.to != a);
    }

    fn rebuild_csr(&mut self) {
        if self.adjacency.is_empty() {
            // The flat arrays are still the fresh build's.
            return;
        }
        self.csr_offsets.clear();
        self.csr_edges.clear();
        self.csr_offsets.reserve(self.adjacency.len() + 1);
        self.csr_offsets.push(0);
        for adj in &self.adjacency {
            self.csr_edges.extend_from_slice(adj);
            self.csr_offsets.push(self.csr_edges.len() as u32);
        }
    }

    fn refresh_cost_ratio(&mut self) {
        let mut ratio = 1.0_f32;
        for i in 0..self.slots.len() {
            let Some(pa) = self.position(MilestoneId(i as u32)) else {
                continue;
            };
            for e in self.adj(MilestoneId(i as u32)) {
                if let Some(pb) = self.position(e.to) {
                    let length = span(pa, pb);
                    if length > 0.0 {
                        ratio = ratio.min(e.cost / length);
                    }
                }
            }
        }
        self.min_cost_ratio = ratio;
    }

    fn rebuild_buckets(&mut self) {
        let live: Vec<(MilestoneId, Vec2)> = self
            .slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|s| (MilestoneId(i as u32), s.position)))
            .collect();
        let points: Vec<Vec2> = live.iter().map(|&(_, p)| p).collect();
        self.buckets = Buckets::new(self.params.max_edge, &points);
        for (id, p) in live {
            self.buckets.insert(id, p);
        }
    }

    fn slot(&self, id: MilestoneId) -> Option<Slot> {
        self.slots.get(id.index()).copied().flatten()
    }

    /// Rebuilds what is derived from the edges after an edit: the flat edge array the
    /// searches read, and the connected components.
    fn update_components(&mut self) {
        self.rebuild_csr();
        let (offsets, edges) = (&self.csr_offsets, &self.csr_edges);
        let joined = offsets.windows(2).enumerate().flat_map(|(a, range)| {
            edges[range[0] as usize..range[1] as usize]
                .iter()
                .map(move |e| (a, e.to.index()))
        });
        self.component = label_components(&self.slots, joined);
    }

    // ----- Queries -------------------------------------------------------------------

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> RoadmapParams {
        self.params
    }

    /// The obstacles.
    #[must_use]
    pub fn obstacles(&self) -> &[Obstacle] {
        self.obstacles.as_slice()
    }

    /// Whether the segment `a`-`b` comes within the margin of an obstacle.
    #[must_use]
    pub fn segment_blocked(&self, a: Vec2, b: Vec2) -> bool {
        self.obstacles.blocks(a, b)
    }

    /// The first obstacle whose margin contains `p`.
    #[must_use]
    pub fn obstacle_at(&self, p: Vec2) -> Option<usize> {
        self.obstacles.containing(p)
    }

    /// Number of milestones.
    #[must_use]
    pub fn milestone_count(&self) -> usize {
        self.triangulation.num_vertices()
    }

    /// One more than the largest id ever given: the length of per-milestone arrays.
    #[must_use]
    pub fn id_bound(&self) -> usize {
        self.slots.len()
    }

    /// Number of (undirected) edges.
    #[must_use]
    pub fn edge_count(&self) -> usize {
        (0..self.slots.len() as u32)
            .map(|i| self.adj(MilestoneId(i)).len())
            .sum::<usize>()
            / 2
    }

    /// Every live milestone id, in increasing order.
    pub fn milestones(&self) -> impl Iterator<Item = MilestoneId> + '_ {
        self.slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_some())
            .map(|(i, _)| MilestoneId(i as u32))
    }

    /// Whether the milestone exists.
    #[must_use]
    pub fn contains(&self, id: MilestoneId) -> bool {
        self.slot(id).is_some()
    }

    /// A milestone's position.
    #[must_use]
    pub fn position(&self, id: MilestoneId) -> Option<Vec2> {
        self.slot(id).map(|s| s.position)
    }

    /// Whether a milestone is isolated because an obstacle now covers it.
    #[must_use]
    pub fn is_covered(&self, id: MilestoneId) -> bool {
        self.slot(id).is_some_and(|s| s.inside_obstacle)
    }

    /// The edges leaving a milestone (empty for an unknown id).
    ///
    /// # Performance
    /// O(1): the edges of all milestones lie in one array (rebuilt after each edit), so
    /// searches walk contiguous memory.
    #[must_use]
    pub fn neighbors(&self, id: MilestoneId) -> &[Edge] {
        let i = id.index();
        match (self.csr_offsets.get(i), self.csr_offsets.get(i + 1)) {
            (Some(&from), Some(&to)) => &self.csr_edges[from as usize..to as usize],
            _ => &[],
        }
    }

    /// The edges of a milestone as edits see them (current during an edit).
    fn adj(&self, id: MilestoneId) -> &[Edge] {
        if self.adjacency.is_empty() {
            self.neighbors(id)
        } else {
            self.adjacency.get(id.index()).map_or(&[], Vec::as_slice)
        }
    }

    /// Whether an edge joins `a` and `b`.
    #[must_use]
    pub fn has_edge(&self, a: MilestoneId, b: MilestoneId) -> bool {
        self.adj(a).iter().any(|e| e.to == b)
    }

    /// The cost of the edge `a`-`b`, if there is one.
    #[must_use]
    pub fn edge_cost(&self, a: MilestoneId, b: MilestoneId) -> Option<f32> {
        self.adj(a).iter().find(|e| e.to == b).map(|e| e.cost)
    }

    /// Every edge once, as `(a, b, cost)` with `a < b`.
    pub fn edges(&self) -> impl Iterator<Item = (MilestoneId, MilestoneId, f32)> + '_ {
        (0..self.slots.len() as u32).flat_map(|i| {
            let a = MilestoneId(i);
            self.adj(a)
                .iter()
                .filter(move |e| e.to > a)
                .map(move |e| (a, e.to, e.cost))
        })
    }

    /// The connected component of a milestone (an arbitrary but stable label).
    #[must_use]
    pub fn component(&self, id: MilestoneId) -> Option<u32> {
        self.component
            .get(id.index())
            .copied()
            .filter(|&c| c != u32::MAX)
    }

    /// Whether a route joins `a` and `b`: answered from the components, without a search.
    #[must_use]
    pub fn connected(&self, a: MilestoneId, b: MilestoneId) -> bool {
        matches!((self.component(a), self.component(b)), (Some(x), Some(y)) if x == y)
    }

    /// The milestone nearest to `p` (by straight-line distance, obstacles ignored).
    #[must_use]
    pub fn nearest(&self, p: Vec2) -> Option<MilestoneId> {
        if !p.is_finite() {
            return None;
        }
        self.triangulation
            .nearest_neighbor(point(p))
            .map(|v| v.data().id)
    }

    /// Every milestone within `radius` of `p`, nearest first (ties by id), from the
    /// roadmap's radius grid: a foot looking for a hold near the hips, say.
    ///
    /// ```
    /// use planner::{MilestoneId, Roadmap, RoadmapParams, Wall};
    /// use glam::Vec2;
    /// let holds: Vec<Vec2> = (0..5).map(|i| Vec2::new(0.0, 5.0 * i as f32)).collect();
    /// let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams::default())?;
    /// assert_eq!(roadmap.within(Vec2::new(1.0, 11.0), 6.5), vec![MilestoneId(2), MilestoneId(3), MilestoneId(1)]);
    /// assert!(roadmap.within(Vec2::new(50.0, 0.0), 6.0).is_empty());
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    #[must_use]
    pub fn within(&self, p: Vec2, radius: f32) -> Vec<MilestoneId> {
        if !(p.is_finite() && radius.is_finite() && radius >= 0.0) {
            return Vec::new();
        }
        let mut near = Vec::new();
        self.buckets.near(p, radius, &mut near);
        let mut found: Vec<(f32, MilestoneId)> = near
            .into_iter()
            .filter_map(|id| {
                let d = self.position(id)?.distance(p);
                (d <= radius).then_some((d, id))
            })
            .collect();
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        found.into_iter().map(|(_, id)| id).collect()
    }

    /// The cost of a move between two points, by the roadmap's cost function.
    pub(crate) fn move_cost(&self, a: Vec2, b: Vec2) -> f32 {
        (self.cost_fn)(a, b)
    }

    /// The smallest edge cost per unit of length: A*'s heuristic scale.
    pub(crate) fn heuristic_scale(&self) -> f32 {
        self.min_cost_ratio
    }

    /// The milestones a free point (an agent's position, not a hold) would link to, with
    /// the costs: every milestone within `max_edge` whose segment to `p` is clear. The
    /// roadmap itself is not changed.
    ///
    /// # Errors
    /// [`PlannerError::NonFinite`] or [`PlannerError::EndpointInsideObstacle`].
    pub fn attachments(&self, p: Vec2, role: crate::Role) -> Result<Vec<Edge>, PlannerError> {
        check_point(
            if role == crate::Role::Start {
                "start"
            } else {
                "goal"
            },
            p,
        )?;
        if let Some(obstacle) = self.obstacles.containing(p) {
            return Err(PlannerError::EndpointInsideObstacle {
                role,
                point: p,
                obstacle,
            });
        }
        let mut near = Vec::new();
        self.buckets.near(p, self.params.max_edge, &mut near);
        let mut out = Vec::new();
        for id in near {
            let Some(slot) = self.slot(id) else { continue };
            if slot.inside_obstacle
                || span(slot.position, p) > self.params.max_edge
                || self.obstacles.blocks(p, slot.position)
            {
                continue;
            }
            let cost = (self.cost_fn)(p, slot.position);
            if cost.is_finite() && cost >= 0.0 {
                out.push(Edge { to: id, cost });
            }
        }
        Ok(out)
    }

    // ----- Edits ---------------------------------------------------------------------

    /// Replaces the edge cost function and recomputes every edge's cost.
    ///
    /// # Errors
    /// [`PlannerError::InvalidEdgeCost`] if it returns a negative or non-finite cost; the
    /// roadmap is then left as it was.
    ///
    /// ```
    /// use planner::{Roadmap, RoadmapParams, Wall};
    /// use glam::Vec2;
    /// let wall = Wall { holds: vec![Vec2::ZERO, Vec2::new(0.0, 4.0)], ..Default::default() };
    /// let mut roadmap = Roadmap::build(&wall, RoadmapParams::default())?;
    /// // Moving up costs twice as much as its length.
    /// roadmap.set_cost_fn(|a, b| a.distance(b) * if b.y > a.y { 2.0 } else { 1.0 })?;
    /// assert_eq!(roadmap.edge_cost(planner::MilestoneId(0), planner::MilestoneId(1)), Some(8.0));
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    pub fn set_cost_fn(&mut self, cost_fn: CostFn) -> Result<Changes, PlannerError> {
        let old = self.cost_fn;
        self.cost_fn = cost_fn;
        let mut new_adjacency = self.lists().clone();
        for (i, adj) in new_adjacency.iter_mut().enumerate() {
            let a = MilestoneId(i as u32);
            let Some(pa) = self.position(a) else { continue };
            for e in adj.iter_mut() {
                let pb = self.position(e.to).unwrap_or(pa);
                match check_cost(a, e.to, cost_fn(pa, pb)) {
                    Ok(cost) => e.cost = cost,
                    Err(error) => {
                        self.cost_fn = old;
                        return Err(error);
                    }
                }
            }
        }
        self.adjacency = new_adjacency;
        self.refresh_cost_ratio();
        self.rebuild_csr();
        Ok(Changes {
            edges: self.edges().map(|(a, b, _)| (a, b)).collect(),
            milestones: Vec::new(),
        })
    }

    /// Sets the cost of one edge (a climber found a move harder or easier than it looked).
    ///
    /// # Errors
    /// [`PlannerError::NoSuchEdge`] or [`PlannerError::InvalidEdgeCost`].
    pub fn set_edge_cost(
        &mut self,
        a: MilestoneId,
        b: MilestoneId,
        cost: f32,
    ) -> Result<Changes, PlannerError> {
        if !self.has_edge(a, b) {
            return Err(PlannerError::NoSuchEdge(a, b));
        }
        check_cost(a, b, cost)?;
        for (x, y) in [(a, b), (b, a)] {
            for e in &mut self.lists()[x.index()] {
                if e.to == y {
                    e.cost = cost;
                }
            }
        }
        self.refresh_cost_ratio();
        self.rebuild_csr();
        Ok(Changes {
            edges: vec![(a, b)],
            milestones: Vec::new(),
        })
    }

    /// Changes the edge parameters and recomputes every edge (the triangulation is kept).
    ///
    /// # Errors
    /// As [`RoadmapParams::validate`].
    pub fn set_params(&mut self, params: RoadmapParams) -> Result<Changes, PlannerError> {
        params.validate()?;
        let before: Vec<(MilestoneId, MilestoneId)> =
            self.edges().map(|(a, b, _)| (a, b)).collect();
        self.params = params;
        self.rebuild_buckets();
        self.connect_all()?;
        self.update_components();
        let mut edges = before;
        edges.extend(self.edges().map(|(a, b, _)| (a, b)));
        Ok(Changes {
            edges,
            milestones: Vec::new(),
        })
    }

    /// Adds a milestone (a new hold) and connects it.
    ///
    /// # Errors
    /// [`PlannerError::NonFinite`], [`PlannerError::InsideObstacle`], or
    /// [`PlannerError::DuplicateHold`] when a milestone already sits there.
    ///
    /// ```
    /// use planner::{Roadmap, RoadmapParams, Wall, MilestoneId};
    /// use glam::Vec2;
    /// let wall = Wall { holds: vec![Vec2::ZERO, Vec2::new(0.0, 20.0)], ..Default::default() };
    /// let mut roadmap = Roadmap::build(&wall, RoadmapParams { max_edge: 12.0, ..Default::default() })?;
    /// assert!(!roadmap.connected(MilestoneId(0), MilestoneId(1)));
    /// let (id, _changes) = roadmap.add_milestone(Vec2::new(0.0, 10.0))?;
    /// assert_eq!(id, MilestoneId(2));
    /// assert!(roadmap.connected(MilestoneId(0), MilestoneId(1)));
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    pub fn add_milestone(&mut self, p: Vec2) -> Result<(MilestoneId, Changes), PlannerError> {
        let id = MilestoneId(self.slots.len() as u32);
        let changes = self.insert_at(id, p)?;
        Ok((id, changes))
    }

    fn insert_at(&mut self, id: MilestoneId, p: Vec2) -> Result<Changes, PlannerError> {
        check_placeable("milestone", id.index(), p)?;
        if self.slots.len() >= MAX_MILESTONES {
            return Err(PlannerError::TooManyMilestones {
                count: self.slots.len() + 1,
                max: MAX_MILESTONES,
            });
        }
        if let Some(obstacle) = self.obstacles.containing(p) {
            return Err(PlannerError::InsideObstacle { point: p, obstacle });
        }
        if let Some(v) = self.triangulation.locate_vertex(point(p)) {
            return Err(PlannerError::DuplicateHold {
                hold: id.index(),
                point: p,
                existing: v.data().id,
            });
        }
        let handle = self
            .triangulation
            .insert(Vertex {
                position: point(p),
                id,
            })
            .map_err(|_| PlannerError::NonFinite {
                what: "milestone",
                point: p,
            })?;
        if id.index() >= self.slots.len() {
            self.slots.resize(id.index() + 1, None);
            self.lists().resize(id.index() + 1, Vec::new());
        }
        self.slots[id.index()] = Some(Slot {
            position: p,
            handle,
            inside_obstacle: false,
        });
        self.buckets.insert(id, p);
        let mut changes = Changes {
            edges: Vec::new(),
            milestones: vec![id],
        };
        // The new vertex's neighbours ring the cavity whose edges the insertion flipped:
        // an edge between two of them that is no longer Delaunay goes (unless it is an
        // extra edge that the reach still allows).
        let ring: Vec<MilestoneId> = self.ring(handle);
        for &a in &ring {
            let stale: Vec<MilestoneId> = self.lists()[a.index()]
                .iter()
                .map(|e| e.to)
                .filter(|b| ring.contains(b) && *b > a)
                .collect();
            for b in stale {
                if !self.is_delaunay(a, b) && !self.extra_allowed(a, b) {
                    self.disconnect(a, b);
                    changes.edges.push((a, b));
                }
            }
        }
        for &b in &ring {
            if self.try_connect(id, b)? {
                changes.edges.push((id, b));
            }
        }
        if self.params.extra_edges {
            let mut near = Vec::new();
            self.buckets.near(p, self.params.max_edge, &mut near);
            for b in near {
                if b != id && self.try_connect(id, b)? {
                    changes.edges.push((id, b));
                }
            }
        }
        self.update_components();
        Ok(changes)
    }

    fn ring(&self, handle: FixedVertexHandle) -> Vec<MilestoneId> {
        self.triangulation
            .vertex(handle)
            .out_edges()
            .map(|e| e.to().data().id)
            .collect()
    }

    fn is_delaunay(&self, a: MilestoneId, b: MilestoneId) -> bool {
        match (self.slot(a), self.slot(b)) {
            (Some(sa), Some(sb)) => self
                .triangulation
                .get_edge_from_neighbors(sa.handle, sb.handle)
                .is_some(),
            _ => false,
        }
    }

    fn extra_allowed(&self, a: MilestoneId, b: MilestoneId) -> bool {
        self.params.extra_edges
            && matches!((self.position(a), self.position(b)), (Some(pa), Some(pb)) if span(pa, pb) <= self.params.max_edge)
    }

    /// Removes a milestone and its edges, and connects the neighbours the triangulation now
    /// joins across the hole.
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`].
    pub fn remove_milestone(&mut self, id: MilestoneId) -> Result<Changes, PlannerError> {
        let slot = self.slot(id).ok_or(PlannerError::UnknownMilestone(id))?;
        let ring = self.ring(slot.handle);
        let mut changes = Changes {
            edges: self.lists()[id.index()]
                .iter()
                .map(|e| (id, e.to))
                .collect(),
            milestones: vec![id],
        };
        for e in std::mem::take(&mut self.lists()[id.index()]) {
            self.adjacency[e.to.index()].retain(|x| x.to != id);
        }
        self.triangulation.remove(slot.handle);
        self.slots[id.index()] = None;
        self.buckets.remove(id, slot.position);
        // spade moves its last vertex into the freed handle: follow it.
        if slot.handle.index() < self.triangulation.num_vertices() {
            let moved = self.triangulation.vertex(slot.handle).data().id;
            if let Some(s) = self.slots[moved.index()].as_mut() {
                s.handle = slot.handle;
            }
        }
        for (i, &a) in ring.iter().enumerate() {
            for &b in &ring[i + 1..] {
                if self.is_delaunay(a, b) && self.try_connect(a, b)? {
                    changes.edges.push((a, b));
                }
            }
        }
        self.update_components();
        Ok(changes)
    }

    /// Moves a milestone, keeping its id.
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`], and as [`Roadmap::add_milestone`]; on error the
    /// roadmap is unchanged.
    pub fn move_milestone(&mut self, id: MilestoneId, to: Vec2) -> Result<Changes, PlannerError> {
        let from = self
            .position(id)
            .ok_or(PlannerError::UnknownMilestone(id))?;
        check_point("milestone", to)?;
        if let Some(obstacle) = self.obstacles.containing(to) {
            return Err(PlannerError::InsideObstacle {
                point: to,
                obstacle,
            });
        }
        if let Some(v) = self.triangulation.locate_vertex(point(to)) {
            let existing = v.data().id;
            if existing != id {
                return Err(PlannerError::DuplicateHold {
                    hold: id.index(),
                    point: to,
                    existing,
                });
            }
            return Ok(Changes::default());
        }
        let mut changes = self.remove_milestone(id)?;
        match self.insert_at(id, to) {
            Ok(more) => changes.extend(more),
            Err(e) => {
                // Cannot happen after the checks above; put it back regardless.
                self.insert_at(id, from)?;
                return Err(e);
            }
        }
        Ok(changes)
    }

    /// Adds an obstacle: edges it touches are removed, and milestones it covers isolated
    /// (they stay, being the user's holds, and reconnect when it goes).
    ///
    /// A covered milestone stays a vertex of the triangulation, so its neighbours do not
    /// gain the Delaunay edges across it that a wall built without it would have: remove
    /// it ([`Roadmap::remove_milestone`]) to get them.
    ///
    /// # Errors
    /// The obstacle's validation error.
    pub fn add_obstacle(&mut self, obstacle: Obstacle) -> Result<(usize, Changes), PlannerError> {
        let index = self.obstacles.push(obstacle)?;
        let changes = self.apply_new_obstacle(obstacle);
        Ok((index, changes))
    }

    /// Covers the milestones inside a newly placed obstacle and drops the edges it blocks.
    fn apply_new_obstacle(&mut self, obstacle: Obstacle) -> Changes {
        let mut changes = Changes::default();
        self.lists();
        let ids: Vec<MilestoneId> = self.milestones().collect();
        for a in ids {
            let Some(pa) = self.position(a) else { continue };
            if obstacle.contains(pa) {
                if let Some(s) = self.slots[a.index()].as_mut() {
                    s.inside_obstacle = true;
                }
                changes.milestones.push(a);
            }
            let blocked: Vec<MilestoneId> = self
                .adj(a)
                .iter()
                .map(|e| e.to)
                .filter(|&b| b > a && self.position(b).is_some_and(|pb| obstacle.blocks(pa, pb)))
                .collect();
            for b in blocked {
                self.disconnect(a, b);
                changes.edges.push((a, b));
            }
        }
        self.update_components();
        changes
    }

    /// Removes an obstacle; edges it blocked come back, and milestones it covered rejoin.
    ///
    /// # Errors
    /// [`PlannerError::UnknownObstacle`].
    pub fn remove_obstacle(&mut self, index: usize) -> Result<(Obstacle, Changes), PlannerError> {
        let old = self.obstacles.remove(index)?;
        let changes = self.reconnect_near(old)?;
        Ok((old, changes))
    }

    /// Replaces an obstacle (moved, resized, new margin), keeping its index.
    ///
    /// # Errors
    /// [`PlannerError::UnknownObstacle`] or the new obstacle's validation error.
    pub fn replace_obstacle(
        &mut self,
        index: usize,
        obstacle: Obstacle,
    ) -> Result<Changes, PlannerError> {
        let old = self.obstacles.replace(index, obstacle)?;
        let mut changes = self.reconnect_near(old)?;
        changes.extend(self.apply_new_obstacle(obstacle));
        Ok(changes)
    }

    /// After `old` went away: uncover milestones and restore the candidate edges near it.
    fn reconnect_near(&mut self, old: Obstacle) -> Result<Changes, PlannerError> {
        let mut changes = Changes::default();
        let (lo, hi) = old.bounds();
        let ids: Vec<MilestoneId> = self.milestones().collect();
        for &a in &ids {
            if let Some(p) = self.position(a).filter(|_| self.is_covered(a))
                && self.obstacles.containing(p).is_none()
            {
                if let Some(s) = self.slots[a.index()].as_mut() {
                    s.inside_obstacle = false;
                }
                changes.milestones.push(a);
            }
        }
        let pad = Vec2::splat(self.params.max_edge);
        let candidates: Vec<(MilestoneId, MilestoneId)> = self
            .triangulation
            .undirected_edges()
            .map(|e| {
                let [a, b] = e.vertices();
                (a.data().id, b.data().id)
            })
            .filter(|&(a, b)| {
                let (Some(pa), Some(pb)) = (self.position(a), self.position(b)) else {
                    return false;
                };
                let (elo, ehi) = (pa.min(pb), pa.max(pb));
                elo.cmple(hi + pad).all() && ehi.cmpge(lo - pad).all()
            })
            .collect();
        for (a, b) in candidates {
            if self.try_connect(a, b)? {
                changes.edges.push((a, b));
            }
        }
        if self.params.extra_edges {
            let mut near = Vec::new();
            for &a in &ids {
                let Some(pa) = self.position(a) else { continue };
                if !(pa.cmple(hi + pad).all() && pa.cmpge(lo - pad).all()) {
                    continue;
                }
                self.buckets.near(pa, self.params.max_edge, &mut near);
                for &b in &near {
                    if b != a && self.try_connect(a, b)? {
                        changes.edges.push((a, b));
                    }
                }
            }
        }
        self.update_components();
        Ok(changes)
    }

    /// Checks the roadmap's internal bookkeeping (for tests): every id's handle points at
    /// its vertex, and the edges are exactly the valid candidates.
    #[doc(hidden)]
    #[must_use]
    pub fn check_invariants(&self) -> Option<String> {
        for v in self.triangulation.vertices() {
            let id = v.data().id;
            match self.slot(id) {
                Some(s) if s.handle == v.fix() => {}
                other => {
                    return Some(format!(
                        "milestone {id}: slot {other:?} does not match handle {:?}",
                        v.fix()
                    ));
                }
            }
        }
        for i in 0..self.slots.len() {
            let id = MilestoneId(i as u32);
            if self.neighbors(id) != self.adj(id) {
                return Some(format!("milestone {id}: the search's edge array is stale"));
            }
        }
        let mut expected = self.clone();
        if let Err(e) = expected.connect_all() {
            return Some(e.to_string());
        }
        let mut mine: Vec<_> = self.edges().map(|(a, b, _)| (a, b)).collect();
        let mut theirs: Vec<_> = expected.edges().map(|(a, b, _)| (a, b)).collect();
        mine.sort_unstable();
        theirs.sort_unstable();
        (mine != theirs).then(|| {
            format!(
                "edges differ from a rebuild: {} vs {}",
                mine.len(),
                theirs.len()
            )
        })
    }
}

/// The flat edge arrays (offsets and edges) of milestones `0..n` joined by `found`, in the
/// order [`Roadmap::lay_out`] and [`Roadmap::rebuild_csr`] would give.
fn flat_arrays(n: usize, found: &[FoundEdge]) -> (Vec<u32>, Vec<Edge>) {
    let mut offsets = vec![0u32; n + 1];
    for &(a, b, _) in found {
        offsets[a.index() + 1] += 1;
        offsets[b.index() + 1] += 1;
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut cursor: Vec<u32> = offsets[..n].to_vec();
    let placeholder = Edge {
        to: MilestoneId(0),
        cost: 0.0,
    };
    let mut edges = vec![placeholder; 2 * found.len()];
    for &(a, b, cost) in found {
        edges[cursor[a.index()] as usize] = Edge { to: b, cost };
        cursor[a.index()] += 1;
        edges[cursor[b.index()] as usize] = Edge { to: a, cost };
        cursor[b.index()] += 1;
    }
    (offsets, edges)
}

/// Component labels for the milestones in `slots` joined by the pairs `joined`: `u32::MAX`
/// for a removed id, else components numbered in the order of their lowest id (a
/// union-find whose roots are always their set's lowest id).
fn label_components(
    slots: &[Option<Slot>],
    joined: impl Iterator<Item = (usize, usize)>,
) -> Vec<u32> {
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let grand = parent[parent[x as usize] as usize];
            parent[x as usize] = grand;
            x = grand;
        }
        x
    }
    let n = slots.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for (a, b) in joined {
        let (ra, rb) = (find(&mut parent, a as u32), find(&mut parent, b as u32));
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
    // A root is its set's lowest id, so it is labelled before the rest of its set.
    let mut label = vec![u32::MAX; n];
    let mut next = 0;
    for i in 0..n {
        if slots[i].is_none() {
            continue;
        }
        let root = find(&mut parent, i as u32) as usize;
        if root == i {
            label[i] = next;
            next += 1;
        } else {
            label[i] = label[root];
        }
    }
    label
}

/// The candidate points of a sampling, in order: the same seeded stream for the sampler and
/// for the thread that tests them against the obstacles ahead of it.
fn candidates(sampling: &Sampling) -> impl Iterator<Item = Vec2> {
    let mut rng = Pcg64::seed_from_u64(sampling.seed);
    let (lo, hi) = (sampling.min, sampling.max);
    std::iter::repeat_with(move || {
        Vec2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y))
    })
}

/// The most candidates a sampling tries.
fn max_tries(sampling: &Sampling) -> usize {
    30 * sampling.count.max(1)
}

/// Candidates tested against the obstacles per message, when a second thread does it.
const SAMPLE_CHUNK: usize = 1024;

/// Seeded rejection sampling with a minimum spacing, outside obstacles. On a large wall a
/// second thread tests the candidates against the obstacles ahead of the spacing test
/// here; which candidates are kept is the same either way.
fn sample(sampling: &Sampling, obstacles: &Obstacles, positions: &mut Vec<Vec2>) {
    let parallel = sampling.count >= PARALLEL_BUILD && !obstacles.is_empty() && two_cores();
    // The obstacle test on this thread, only where the spacing test let `p` through.
    let test_here = |p: Vec2, needed: bool| needed && obstacles.containing(p).is_some();
    if !parallel {
        sample_with(sampling, positions, false, test_here);
        return;
    }
    std::thread::scope(|scope| {
        let (send, receive) = std::sync::mpsc::sync_channel::<Vec<bool>>(4);
        let tester = std::thread::Builder::new().spawn_scoped(scope, move || {
            let mut stream = candidates(sampling).take(max_tries(sampling));
            loop {
                let chunk: Vec<bool> = stream
                    .by_ref()
                    .take(SAMPLE_CHUNK)
                    .map(|p| obstacles.containing(p).is_some())
                    .collect();
                // Stops when the stream ends or the sampler has hung up.
                if chunk.is_empty() || send.send(chunk).is_err() {
                    break;
                }
            }
        });
        if tester.is_err() {
            // No thread to be had: test each candidate here.
            sample_with(sampling, positions, false, test_here);
            return;
        }
        let (mut chunk, mut at, mut piped) = (Vec::new(), 0, true);
        // The tester's answers cost nothing here, so they are asked first.
        sample_with(sampling, positions, true, |p, needed| {
            if piped && at == chunk.len() {
                // The tester sends every candidate the sampler can ask for, unless it
                // failed: then the rest are tested here.
                match receive.recv() {
                    Ok(next) if !next.is_empty() => (chunk, at) = (next, 0),
                    _ => piped = false,
                }
            }
            if !piped {
                return test_here(p, needed);
            }
            at += 1;
            chunk[at - 1]
        });
        // Hang up, so that the tester stops.
        drop(receive);
    });
}

/// The sampler: `inside(p, needed)` is asked about every candidate in order and says
/// whether `p` is inside an obstacle (it may answer `false` when `needed` is `false`:
/// the spacing test has rejected `p` already). With `inside_first` it is asked before
/// the spacing test, always with `needed`, and the spacing test is skipped for a point
/// inside; the points kept are the same either way.
fn sample_with(
    sampling: &Sampling,
    positions: &mut Vec<Vec2>,
    inside_first: bool,
    mut inside: impl FnMut(Vec2, bool) -> bool,
) {
    let spacing = sampling.min_spacing;
    // One point per cell where the region allows; holds outside the region, and any that
    // share a cell, go to a coarse list grid, as does everything for very fine spacings.
    let mut fine = SpacingGrid::new(sampling.min, sampling.max, spacing);
    let mut coarse: Option<Buckets> = None;
    let to_coarse = |coarse: &mut Option<Buckets>, i: usize, p: Vec2| {
        coarse
            .get_or_insert_with(|| Buckets::new(spacing.max(1e-3), &[sampling.min, sampling.max]))
            .insert(MilestoneId(i as u32), p);
    };
    for (i, &p) in positions.iter().enumerate() {
        if !fine.as_mut().is_some_and(|g| g.try_insert(i, p)) {
            to_coarse(&mut coarse, i, p);
        }
    }
    let mut near = Vec::new();
    let target = positions.len() + sampling.count;
    for p in candidates(sampling).take(max_tries(sampling)) {
        if positions.len() >= target {
            break;
        }
        let mut spaced = || {
            if spacing > 0.0 {
                fine.as_ref().is_none_or(|g| g.clear(p, spacing, positions))
                    && coarse.as_ref().is_none_or(|c| {
                        c.near(p, spacing, &mut near);
                        near.iter()
                            .all(|id| positions[id.index()].distance(p) >= spacing)
                    })
            } else {
                positions.last() != Some(&p)
            }
        };
        let keep = if inside_first {
            !inside(p, true) && spaced()
        } else {
            let spaced = spaced();
            !inside(p, spaced) && spaced
        };
        if !keep {
            continue;
        }
        let i = positions.len();
        if !fine.as_mut().is_some_and(|g| g.try_insert(i, p)) {
            to_coarse(&mut coarse, i, p);
        }
        positions.push(p);
    }
}

#[cfg(feature = "serde")]
mod serde_impl {
    //! Roadmaps serialize as their parameters, obstacles, milestones (by id, `null` for a
    //! removed id), covered milestones and edges. Loading rebuilds the triangulation and
    //! the indexes and checks that every edge joins live milestones. The cost function is
    //! not stored: a loaded roadmap keeps the stored edge costs and uses
    //! [`length_cost`](super::length_cost) for edges made later, until
    //! [`Roadmap::set_cost_fn`](super::Roadmap::set_cost_fn) is called again.

    use glam::Vec2;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use spade::{DelaunayTriangulation, Triangulation};

    use super::{Edge, MilestoneId, Roadmap, RoadmapParams, Slot, Vertex, point};
    use crate::{Obstacle, Obstacles};

    #[derive(Serialize, Deserialize)]
    struct Stored {
        version: u32,
        params: RoadmapParams,
        obstacles: Vec<Obstacle>,
        milestones: Vec<Option<Vec2>>,
        covered: Vec<MilestoneId>,
        edges: Vec<(MilestoneId, MilestoneId, f32)>,
    }

    impl Serialize for Roadmap {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            Stored {
                version: 1,
                params: self.params,
                obstacles: self.obstacles.as_slice().to_vec(),
                milestones: self.slots.iter().map(|s| s.map(|s| s.position)).collect(),
                covered: self
                    .milestones()
                    .filter(|&id| self.is_covered(id))
                    .collect(),
                edges: self.edges().collect(),
            }
            .serialize(serializer)
        }
    }

    impl<'de> Deserialize<'de> for Roadmap {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            use serde::de::Error;
            let stored = Stored::deserialize(deserializer)?;
            if stored.version != 1 {
                return Err(D::Error::custom(format!(
                    "unsupported roadmap version {}",
                    stored.version
                )));
            }
            stored.params.validate().map_err(D::Error::custom)?;
            let obstacles = Obstacles::new(stored.obstacles).map_err(D::Error::custom)?;
            let n = stored.milestones.len();
            let mut triangulation = DelaunayTriangulation::<Vertex>::new();
            let mut slots: Vec<Option<Slot>> = vec![None; n];
            for (i, p) in stored.milestones.iter().enumerate() {
                let Some(p) = *p else { continue };
                let id = MilestoneId(i as u32);
                crate::error::check_point("milestone", p).map_err(D::Error::custom)?;
                if triangulation.locate_vertex(point(p)).is_some() {
                    return Err(D::Error::custom(format!(
                        "milestone {id} duplicates another's position"
                    )));
                }
                let handle = triangulation
                    .insert(Vertex {
                        position: point(p),
                        id,
                    })
                    .map_err(|e| D::Error::custom(format!("milestone {id}: {e:?}")))?;
                slots[i] = Some(Slot {
                    position: p,
                    handle,
                    inside_obstacle: false,
                });
            }
            // Read the handles back from the finished triangulation.
            for v in triangulation.vertices() {
                if let Some(s) = slots[v.data().id.index()].as_mut() {
                    s.handle = v.fix();
                }
            }
            for id in stored.covered {
                match slots.get_mut(id.index()).and_then(Option::as_mut) {
                    Some(s) => s.inside_obstacle = true,
                    None => {
                        return Err(D::Error::custom(format!(
                            "covered milestone {id} does not exist"
                        )));
                    }
                }
            }
            let mut adjacency = vec![Vec::new(); n];
            for (a, b, cost) in stored.edges {
                let live = |id: MilestoneId| slots.get(id.index()).is_some_and(Option::is_some);
                if !live(a) || !live(b) || a == b {
                    return Err(D::Error::custom(format!(
                        "edge {a}-{b} does not join two milestones"
                    )));
                }
                if !(cost.is_finite() && cost >= 0.0) {
                    return Err(D::Error::custom(format!("edge {a}-{b} has cost {cost}")));
                }
                adjacency[a.index()].push(Edge { to: b, cost });
                adjacency[b.index()].push(Edge { to: a, cost });
            }
            let mut roadmap =
                Roadmap::from_parts(stored.params, obstacles, triangulation, slots, adjacency);
            roadmap.refresh_cost_ratio();
            roadmap.update_components();
            Ok(roadmap)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The union-find labels are a breadth-first search's: components numbered by their
    /// lowest live id, removed ids unlabelled, isolated milestones alone.
    #[test]
    fn component_labels_match_a_search() {
        let mut rng = Pcg64::seed_from_u64(11);
        for n in [0usize, 1, 2, 7, 200] {
            for density in [0.0, 0.5, 1.0, 3.0] {
                let slots: Vec<Option<Slot>> = (0..n)
                    .map(|_| {
                        rng.random_bool(0.85).then_some(Slot {
                            position: Vec2::ZERO,
                            handle: FixedVertexHandle::from_index(0),
                            inside_obstacle: false,
                        })
                    })
                    .collect();
                let live: Vec<usize> = (0..n).filter(|&i| slots[i].is_some()).collect();
                let mut pairs = Vec::new();
                if live.len() > 1 {
                    for _ in 0..(density * live.len() as f64) as usize {
                        let a = live[rng.random_range(0..live.len())];
                        let b = live[rng.random_range(0..live.len())];
                        pairs.push((a, b));
                    }
                }
                let mut expected = vec![u32::MAX; n];
                let mut next = 0;
                for &start in &live {
                    if expected[start] != u32::MAX {
                        continue;
                    }
                    expected[start] = next;
                    let mut queue = std::collections::VecDeque::from([start]);
                    while let Some(u) = queue.pop_front() {
                        for &(a, b) in &pairs {
                            for (x, y) in [(a, b), (b, a)] {
                                if x == u && expected[y] == u32::MAX {
                                    expected[y] = next;
                                    queue.push_back(y);
                                }
                            }
                        }
                    }
                    next += 1;
                }
                assert_eq!(
                    label_components(&slots, pairs.iter().copied()),
                    expected,
                    "n {n} density {density}"
                );
            }
        }
    }

    /// On a large wall a second thread tests the candidates against the obstacles; the
    /// points kept must be the ones the one-thread sampler keeps.
    #[test]
    fn piped_sampling_keeps_the_same_points() {
        let mut rng = Pcg64::seed_from_u64(9);
        let list: Vec<Obstacle> = (0..200)
            .map(|_| {
                let c = Vec2::new(rng.random_range(-90.0..90.0), rng.random_range(-90.0..90.0));
                Obstacle::circle(c, rng.random_range(1.0..6.0), 0.5).unwrap()
            })
            .collect();
        let obstacles = Obstacles::new(list).unwrap();
        for count in [PARALLEL_BUILD, 3 * PARALLEL_BUILD + 17] {
            let sampling = Sampling {
                count,
                min: Vec2::splat(-100.0),
                max: Vec2::splat(100.0),
                min_spacing: 0.8,
                seed: count as u64,
            };
            let holds = vec![Vec2::new(1.0, 2.0), Vec2::new(150.0, 0.0)];
            let mut piped = holds.clone();
            sample(&sampling, &obstacles, &mut piped);
            assert!(piped.len() > count / 2);
            for inside_first in [false, true] {
                let mut alone = holds.clone();
                sample_with(&sampling, &mut alone, inside_first, |p, needed| {
                    needed && obstacles.containing(p).is_some()
                });
                assert_eq!(piped, alone, "inside_first {inside_first}");
            }
        }
    }

    /// The presort must leave the vertices in spade's own bulk-load order (its key, with
    /// the mean it computes), or spade sorts them again.
    #[test]
    fn presort_matches_spades_order() {
        let mut rng = Pcg64::seed_from_u64(3);
        for n in [1, 2, 3, 50, 5000] {
            let mut vertices: Vec<Vertex> = (0..n)
                .map(|i| Vertex {
                    position: point(Vec2::new(
                        rng.random_range(-100.0..100.0),
                        rng.random_range(-30.0..70.0),
                    )),
                    id: MilestoneId(i),
                })
                .collect();
            presort_for_spade(&mut vertices);
            let (mut x, mut y) = (0.0_f64, 0.0_f64);
            for v in &vertices {
                x += v.position.x;
                y += v.position.y;
            }
            let scale = 1.0 / f64::from(n);
            let center = Point2::new(x * scale, y * scale);
            let key = |v: &Vertex| {
                let d2 = center.distance_2(v.position);
                (std::cmp::Reverse(d2), v.position.x, v.position.y)
            };
            assert!(
                vertices.is_sorted_by(|a, b| key(a)
                    .partial_cmp(&key(b))
                    .is_some_and(std::cmp::Ordering::is_le)),
                "{n} vertices"
            );
        }
    }
}
