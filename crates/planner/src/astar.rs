//! A* search over the roadmap (Hart, Nilsson and Raphael, 1968).
//!
//! The heuristic is the straight-line distance to the goal, scaled by the smallest
//! cost-per-length of any edge (1 for length costs) and shrunk by one part in a million
//! so that rounding in `f32` edge costs can never make it overestimate. It is therefore
//! consistent, a node is final when it is first popped, and the returned path is exactly
//! a shortest one. The original closed nodes when they were first queued and compared
//! costs after a cast to `int`, which gave paths 3-4% too long. Costs add up in `f64`.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::Vec2;

use crate::{Edge, MilestoneId, PlannerError, Roadmap, Role};

/// A route over milestones.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// The milestones from start to goal, both included.
    pub milestones: Vec<MilestoneId>,
    /// The sum of the edge costs.
    pub cost: f64,
}

/// A route between two free points (not holds) through the roadmap.
#[derive(Debug, Clone, PartialEq)]
pub struct PointPath {
    /// Where it starts.
    pub start: Vec2,
    /// The milestones in between (empty when the straight move is best).
    pub milestones: Vec<MilestoneId>,
    /// Where it ends.
    pub goal: Vec2,
    /// The total cost, attachments included.
    pub cost: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    pub f: f64,
    pub g: f64,
    pub node: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    /// A min-heap on `f`, breaking ties towards the larger `g` (deeper nodes first).
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&other.g))
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The one A* loop, over nodes `0..n` with neighbours given by a closure.
fn search(
    n: usize,
    start: usize,
    goal: usize,
    heuristic: impl Fn(usize) -> f64,
    mut neighbors: impl FnMut(usize, &mut Vec<(usize, f64)>),
) -> Option<(Vec<usize>, f64)> {
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    let mut buffer = Vec::new();
    g[start] = 0.0;
    open.push(Entry {
        f: heuristic(start),
        g: 0.0,
        node: start as u32,
    });
    while let Some(Entry { g: gu, node, .. }) = open.pop() {
        let u = node as usize;
        if closed[u] || gu > g[u] {
            continue;
        }
        if u == goal {
            let mut path = vec![goal];
            let mut at = goal;
            while at != start {
                at = parent[at];
                path.push(at);
            }
            path.reverse();
            return Some((path, gu));
        }
        closed[u] = true;
        buffer.clear();
        neighbors(u, &mut buffer);
        for &(v, cost) in &buffer {
            let candidate = gu + cost;
            if !closed[v] && candidate < g[v] {
                g[v] = candidate;
                parent[v] = u;
                open.push(Entry {
                    f: candidate + heuristic(v),
                    g: candidate,
                    node: v as u32,
                });
            }
        }
    }
    None
}

impl Roadmap {
    /// The heuristic scale: the smallest cost per unit length, less one part in a million.
    pub(crate) fn safe_heuristic_scale(&self, extra: &[Edge], from: Vec2) -> f64 {
        let mut scale = f64::from(self.heuristic_scale());
        for e in extra {
            if let Some(p) = self.position(e.to) {
                let length = f64::from(p.distance(from));
                if length > 0.0 {
                    scale = scale.min(f64::from(e.cost) / length);
                }
            }
        }
        scale * (1.0 - 1e-6)
    }

    /// The goal's position, once both ends are known milestones.
    fn search_ends(&self, start: MilestoneId, goal: MilestoneId) -> Result<Vec2, PlannerError> {
        let goal_position = self
            .position(goal)
            .ok_or(PlannerError::UnknownMilestone(goal))?;
        if !self.contains(start) {
            return Err(PlannerError::UnknownMilestone(start));
        }
        Ok(goal_position)
    }

    /// A shortest path from milestone `start` to milestone `goal`, or `None` when no route
    /// joins them (answered from the components without a search).
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`].
    ///
    /// ```
    /// use planner::{Roadmap, RoadmapParams, Wall, MilestoneId};
    /// use glam::Vec2;
    /// let holds: Vec<Vec2> = (0..5).map(|i| Vec2::new(0.0, 5.0 * i as f32)).collect();
    /// let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams { max_edge: 6.0, ..Default::default() })?;
    /// let path = roadmap.astar(MilestoneId(0), MilestoneId(4))?.unwrap();
    /// assert_eq!(path.milestones.len(), 5);
    /// assert!((path.cost - 20.0).abs() < 1e-6);
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    pub fn astar(
        &self,
        start: MilestoneId,
        goal: MilestoneId,
    ) -> Result<Option<Path>, PlannerError> {
        self.astar_avoiding(start, goal, |_| false)
    }

    /// As [`Roadmap::astar`], treating the milestones for which `blocked` returns `true` as
    /// absent (a climber's private knowledge of slippery holds). The rule is
    /// [`DStarLite`](crate::DStarLite)'s: a blocked milestone is absent even as the start
    /// or the goal, so a blocked start or goal has no path (`Ok(None)`).
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`].
    pub fn astar_avoiding(
        &self,
        start: MilestoneId,
        goal: MilestoneId,
        blocked: impl Fn(MilestoneId) -> bool,
    ) -> Result<Option<Path>, PlannerError> {
        let goal_position = self.search_ends(start, goal)?;
        if !self.connected(start, goal) || blocked(start) || blocked(goal) {
            return Ok(None);
        }
        let scale = self.safe_heuristic_scale(&[], goal_position);
        let found = search(
            self.id_bound(),
            start.index(),
            goal.index(),
            |u| {
                scale
                    * f64::from(
                        self.position(MilestoneId(u as u32))
                            .map_or(0.0, |p| p.distance(goal_position)),
                    )
            },
            |u, out| {
                for e in self.neighbors(MilestoneId(u as u32)) {
                    if !blocked(e.to) {
                        out.push((e.to.index(), f64::from(e.cost)));
                    }
                }
            },
        );
        Ok(found.map(|(nodes, cost)| Path {
            milestones: nodes.into_iter().map(|i| MilestoneId(i as u32)).collect(),
            cost,
        }))
    }

    /// As [`Roadmap::astar`], over only the edges for which `usable(from, to)` is true, and
    /// asking about an edge only when the search would take it: lazy edge evaluation, for
    /// checks too costly to run on every edge (whether a climber's body can make a move,
    /// say). Each directed edge is asked about at most once. The path is a shortest one
    /// over the usable edges.
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`].
    ///
    /// ```
    /// use planner::{Roadmap, RoadmapParams, Wall, MilestoneId};
    /// use glam::Vec2;
    /// // A square: 0 (0, 0), 1 (0, 5), 2 (5, 0), 3 (5, 5).
    /// let holds = vec![Vec2::ZERO, Vec2::new(0.0, 5.0), Vec2::new(5.0, 0.0), Vec2::new(5.0, 5.0)];
    /// let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams { max_edge: 6.0, ..Default::default() })?;
    /// let mut asked = 0;
    /// let path = roadmap.astar_lazy(MilestoneId(0), MilestoneId(1), |a, b| {
    ///     asked += 1;
    ///     (a, b) != (MilestoneId(0), MilestoneId(1))
    /// })?.unwrap();
    /// assert_eq!(path.milestones, [0, 2, 3, 1].map(MilestoneId));
    /// assert!(asked <= 6);
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    pub fn astar_lazy(
        &self,
        start: MilestoneId,
        goal: MilestoneId,
        mut usable: impl FnMut(MilestoneId, MilestoneId) -> bool,
    ) -> Result<Option<Path>, PlannerError> {
        let goal_position = self.search_ends(start, goal)?;
        if !self.connected(start, goal) {
            return Ok(None);
        }
        let scale = self.safe_heuristic_scale(&[], goal_position);
        let h = |u: MilestoneId| {
            scale * f64::from(self.position(u).map_or(0.0, |p| p.distance(goal_position)))
        };
        let n = self.id_bound();
        let mut closed = vec![false; n];
        let mut parent = vec![u32::MAX; n];
        // Entries carry the edge they came by; it is checked when the entry is popped.
        let mut open: BinaryHeap<(Entry, u32)> = BinaryHeap::new();
        open.push((
            Entry {
                f: h(start),
                g: 0.0,
                node: start.0,
            },
            u32::MAX,
        ));
        while let Some((Entry { g, node, .. }, from)) = open.pop() {
            let v = node as usize;
            if closed[v] {
                continue;
            }
            if from != u32::MAX && !usable(MilestoneId(from), MilestoneId(node)) {
                continue;
            }
            closed[v] = true;
            parent[v] = from;
            if node == goal.0 {
                let mut milestones = vec![goal];
                let mut at = v;
                while parent[at] != u32::MAX {
                    at = parent[at] as usize;
                    milestones.push(MilestoneId(at as u32));
                }
                milestones.reverse();
                return Ok(Some(Path {
                    milestones,
                    cost: g,
                }));
            }
            for e in self.neighbors(MilestoneId(node)) {
                if !closed[e.to.index()] {
                    let g2 = g + f64::from(e.cost);
                    open.push((
                        Entry {
                            f: g2 + h(e.to),
                            g: g2,
                            node: e.to.0,
                        },
                        node,
                    ));
                }
            }
        }
        Ok(None)
    }

    /// A shortest route between two free points (an agent's position and a target that
    /// are not holds). Each attaches, for this search only, to the milestones within
    /// `max_edge` that it can see; the straight move is taken when it is allowed and best.
    /// The roadmap is not changed: nothing leaks into it.
    ///
    /// # Errors
    /// [`PlannerError::NonFinite`] or [`PlannerError::EndpointInsideObstacle`].
    ///
    /// ```
    /// use planner::{Roadmap, RoadmapParams, Wall};
    /// use glam::Vec2;
    /// let holds: Vec<Vec2> = (0..5).map(|i| Vec2::new(0.0, 5.0 * i as f32)).collect();
    /// let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams { max_edge: 6.0, ..Default::default() })?;
    /// let route = roadmap.plan_points(Vec2::new(1.0, -2.0), Vec2::new(-1.0, 22.0))?.unwrap();
    /// assert_eq!(route.milestones.first(), Some(&planner::MilestoneId(0)));
    /// assert_eq!(roadmap.milestone_count(), 5); // no leak
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    pub fn plan_points(&self, start: Vec2, goal: Vec2) -> Result<Option<PointPath>, PlannerError> {
        let from_start = self.attachments(start, Role::Start)?;
        let to_goal = self.attachments(goal, Role::Goal)?;
        let direct = (start.distance(goal) <= self.params().max_edge
            && !self.segment_blocked(start, goal))
        .then(|| self.move_cost(start, goal))
        .filter(|c| c.is_finite() && *c >= 0.0);
        let shared = from_start.iter().any(|a| {
            to_goal
                .iter()
                .any(|b| matches!((self.component(a.to), self.component(b.to)), (Some(x), Some(y)) if x == y))
        });
        if direct.is_none() && !shared {
            return Ok(None);
        }
        let n = self.id_bound();
        let (s, t) = (n, n + 1);
        let mut scale = self
            .safe_heuristic_scale(&from_start, start)
            .min(self.safe_heuristic_scale(&to_goal, goal));
        if let Some(d) = direct {
            let length = f64::from(start.distance(goal));
            if length > 0.0 {
                scale = scale.min(f64::from(d) / length * (1.0 - 1e-6));
            }
        }
        let mut goal_link = vec![f32::INFINITY; n];
        for e in &to_goal {
            goal_link[e.to.index()] = e.cost;
        }
        let found = search(
            n + 2,
            s,
            t,
            |u| {
                let p = if u == s {
                    start
                } else if u == t {
                    goal
                } else {
                    self.position(MilestoneId(u as u32)).unwrap_or(goal)
                };
                scale * f64::from(p.distance(goal))
            },
            |u, out| {
                if u == s {
                    out.extend(from_start.iter().map(|e| (e.to.index(), f64::from(e.cost))));
                    if let Some(d) = direct {
                        out.push((t, f64::from(d)));
                    }
                } else if u < n {
                    out.extend(
                        self.neighbors(MilestoneId(u as u32))
                            .iter()
                            .map(|e| (e.to.index(), f64::from(e.cost))),
                    );
                    if goal_link[u].is_finite() {
                        out.push((t, f64::from(goal_link[u])));
                    }
                }
            },
        );
        Ok(found.map(|(nodes, cost)| PointPath {
            start,
            milestones: nodes[1..nodes.len() - 1]
                .iter()
                .map(|&i| MilestoneId(i as u32))
                .collect(),
            goal,
            cost,
        }))
    }
}
