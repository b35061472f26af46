//! Building a roadmap: sampling, the triangulation, and the edges along it.

use std::collections::HashMap;

use glam::Vec2;
use spade::{DelaunayTriangulation, Triangulation};

use super::edges::Edges;
use super::sample::sample;
use super::triangulation::{Vertex, point, presort_for_spade, vec2};
use super::{
    BuildStage, Edge, FoundEdge, MAX_MILESTONES, MilestoneId, PARALLEL_BUILD, Roadmap,
    RoadmapParams, Slot, Wall, check_cost, length_cost, milestone_grid, next_lineage, span,
};
use crate::error::check_placeable;
use crate::{Obstacles, PlannerError};

/// Whether this machine has a second core for the build's helper thread. Asked once:
/// the standard library reads several cgroup files to answer.
pub(super) fn two_cores() -> bool {
    static TWO: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *TWO.get_or_init(|| std::thread::available_parallelism().is_ok_and(|n| n.get() > 1))
}

/// Runs `here` on this thread and `helper` on a scoped second one at the same time when
/// `parallel` holds, else (or when no thread can be had) one after the other, here; a panic
/// in the helper resumes here.
pub(super) fn alongside<A, B: Send>(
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
            let buckets = milestone_grid(params.max_edge, &positions)
                .filled(&positions, |i| MilestoneId(i as u32));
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
            edges: Edges::default(),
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
    pub(super) fn from_parts(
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
            edges: Edges::from_lists(adjacency),
            buckets: crate::grid::Grid::default(),
            cost_fn: length_cost,
            min_cost_ratio: 1.0,
            lineage: next_lineage(),
        };
        roadmap.rebuild_buckets();
        roadmap
    }

    /// Recomputes every edge from the triangulation (and the extra candidates).
    pub(super) fn connect_all(&mut self) -> Result<(), PlannerError> {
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
            self.edges.commit(&self.slots);
        } else {
            self.edges = Edges::built(&self.slots, &found, parallel);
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

    /// Stores the Delaunay edges `found` as the adjacency lists, then adds the extra edges
    /// if the parameters ask for them.
    pub(super) fn lay_out(&mut self, found: Vec<FoundEdge>) -> Result<(), PlannerError> {
        let mut degree = vec![0usize; self.slots.len()];
        for &(a, b, _) in &found {
            degree[a.index()] += 1;
            degree[b.index()] += 1;
        }
        let mut lists: Vec<Vec<Edge>> = degree.iter().map(|&d| Vec::with_capacity(d)).collect();
        for (a, b, cost) in found {
            lists[a.index()].push(Edge { to: b, cost });
            lists[b.index()].push(Edge { to: a, cost });
        }
        self.edges = Edges::from_lists(lists);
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
    pub(super) fn valid_edge(
        &self,
        a: MilestoneId,
        b: MilestoneId,
    ) -> Result<Option<f32>, PlannerError> {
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
    pub(super) fn checked_cost(
        &self,
        a: MilestoneId,
        b: MilestoneId,
        pa: Vec2,
        pb: Vec2,
    ) -> Result<f32, PlannerError> {
        check_cost(a, b, (self.cost_fn)(pa, pb))
    }

    /// Adds the edge `a`-`b` if it is valid and new; returns whether it was added.
    pub(super) fn try_connect(
        &mut self,
        a: MilestoneId,
        b: MilestoneId,
    ) -> Result<bool, PlannerError> {
        if a == b || self.has_edge(a, b) {
            return Ok(false);
        }
        let Some(cost) = self.valid_edge(a, b)? else {
            return Ok(false);
        };
        self.edges.connect(a, b, cost);
        if let (Some(pa), Some(pb)) = (self.position(a), self.position(b)) {
            let length = span(pa, pb);
            if length > 0.0 {
                self.min_cost_ratio = self.min_cost_ratio.min(cost / length);
            }
        }
        Ok(true)
    }

    pub(super) fn refresh_cost_ratio(&mut self) {
        let mut ratio = 1.0_f32;
        for i in 0..self.slots.len() {
            let Some(pa) = self.position(MilestoneId(i as u32)) else {
                continue;
            };
            for e in self.edges.of(MilestoneId(i as u32)) {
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

    pub(super) fn rebuild_buckets(&mut self) {
        let live: Vec<(MilestoneId, Vec2)> = self
            .slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|s| (MilestoneId(i as u32), s.position)))
            .collect();
        let points: Vec<Vec2> = live.iter().map(|&(_, p)| p).collect();
        self.buckets = milestone_grid(self.params.max_edge, &points);
        for (id, p) in live {
            self.buckets.insert(id, p);
        }
    }
}
