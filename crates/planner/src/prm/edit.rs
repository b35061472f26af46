//! Editing a roadmap: costs, parameters, milestones and obstacles, each updating only the
//! edges it touches and returning the [`Changes`] an incremental planner needs.

use glam::Vec2;
use spade::Triangulation;
use spade::handles::FixedVertexHandle;

use super::triangulation::{Vertex, point};
use super::{
    Changes, CostFn, MAX_MILESTONES, MilestoneId, Roadmap, RoadmapParams, Slot, check_cost, span,
};
use crate::error::{check_placeable, check_point};
use crate::{Obstacle, PlannerError};

impl Roadmap {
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
        let mut new_adjacency = self.edges.lists_mut().clone();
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
        *self.edges.lists_mut() = new_adjacency;
        self.refresh_cost_ratio();
        self.edges.commit_costs();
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
            for e in &mut self.edges.lists_mut()[x.index()] {
                if e.to == y {
                    e.cost = cost;
                }
            }
        }
        self.refresh_cost_ratio();
        self.edges.commit_costs();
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
        self.edges.commit(&self.slots);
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
            self.edges.lists_mut().resize(id.index() + 1, Vec::new());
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
            let stale: Vec<MilestoneId> = self.edges.lists_mut()[a.index()]
                .iter()
                .map(|e| e.to)
                .filter(|b| ring.contains(b) && *b > a)
                .collect();
            for b in stale {
                if !self.is_delaunay(a, b) && !self.extra_allowed(a, b) {
                    self.edges.disconnect(a, b);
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
        self.edges.commit(&self.slots);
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
            edges: self.edges.lists_mut()[id.index()]
                .iter()
                .map(|e| (id, e.to))
                .collect(),
            milestones: vec![id],
        };
        let lists = self.edges.lists_mut();
        for e in std::mem::take(&mut lists[id.index()]) {
            lists[e.to.index()].retain(|x| x.to != id);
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
        self.edges.commit(&self.slots);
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
                .edges
                .of(a)
                .iter()
                .map(|e| e.to)
                .filter(|&b| b > a && self.position(b).is_some_and(|pb| obstacle.blocks(pa, pb)))
                .collect();
            for b in blocked {
                self.edges.disconnect(a, b);
                changes.edges.push((a, b));
            }
        }
        self.edges.commit(&self.slots);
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
        self.edges.commit(&self.slots);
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
            if self.edges.flat_of(id) != self.edges.of(id) {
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
