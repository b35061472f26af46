//! What a roadmap answers: its milestones, edges and components, nearest milestones,
//! attachments of free points.

use glam::Vec2;
use spade::Triangulation;

use super::triangulation::point;
use super::{Edge, MilestoneId, Roadmap, RoadmapParams, span};
use crate::error::check_point;
use crate::{Obstacle, PlannerError};

impl Roadmap {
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
            .map(|i| self.edges.of(MilestoneId(i)).len())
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
        self.edges.flat_of(id)
    }

    /// Whether an edge joins `a` and `b`.
    #[must_use]
    pub fn has_edge(&self, a: MilestoneId, b: MilestoneId) -> bool {
        self.edges.of(a).iter().any(|e| e.to == b)
    }

    /// The cost of the edge `a`-`b`, if there is one.
    #[must_use]
    pub fn edge_cost(&self, a: MilestoneId, b: MilestoneId) -> Option<f32> {
        self.edges.of(a).iter().find(|e| e.to == b).map(|e| e.cost)
    }

    /// Every edge once, as `(a, b, cost)` with `a < b`.
    pub fn edges(&self) -> impl Iterator<Item = (MilestoneId, MilestoneId, f32)> + '_ {
        (0..self.slots.len() as u32).flat_map(|i| {
            let a = MilestoneId(i);
            self.edges
                .of(a)
                .iter()
                .filter(move |e| e.to > a)
                .map(move |e| (a, e.to, e.cost))
        })
    }

    /// The connected component of a milestone (an arbitrary but stable label).
    #[must_use]
    pub fn component(&self, id: MilestoneId) -> Option<u32> {
        self.edges.component(id)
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
        let mut found: Vec<(f32, MilestoneId)> = Vec::new();
        self.for_each_within(p, radius, |id, _, d| found.push((d, id)));
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        found.into_iter().map(|(_, id)| id).collect()
    }

    /// Calls `f` with every milestone within `radius` of `p`, its position and its distance
    /// from `p`, in no particular order: [`within`](Self::within) without the sort, for a caller that
    /// keeps only a few of them (and sorts those itself). Nothing for a point or radius
    /// that is not finite, or a negative radius.
    ///
    /// ```
    /// use planner::{MilestoneId, Roadmap, RoadmapParams, Wall};
    /// use glam::Vec2;
    /// let holds: Vec<Vec2> = (0..5).map(|i| Vec2::new(0.0, 5.0 * i as f32)).collect();
    /// let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams::default())?;
    /// let mut above = Vec::new();
    /// roadmap.for_each_within(Vec2::new(1.0, 11.0), 6.5, |id, q, _| {
    ///     if q.y > 11.0 {
    ///         above.push(id);
    ///     }
    /// });
    /// assert_eq!(above, [MilestoneId(3)]);
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    pub fn for_each_within(&self, p: Vec2, radius: f32, mut f: impl FnMut(MilestoneId, Vec2, f32)) {
        if !(p.is_finite() && radius.is_finite() && radius >= 0.0) {
            return;
        }
        let mut near = Vec::new();
        self.buckets.near(p, radius, &mut near);
        for id in near {
            if let Some(q) = self.position(id) {
                let d = q.distance(p);
                if d <= radius {
                    f(id, q, d);
                }
            }
        }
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
}
