//! D* Lite: incremental replanning as the climber learns about the wall.
//!
//! Koenig and Likhachev, "D* Lite", AAAI 2002 (the optimised version, their Figure 4). The
//! search runs backwards from the goal, so the `g` values it keeps are costs-to-goal; when
//! the climber moves, only the key modifier `k_m` grows, and when edges change (a hold
//! turns out slippery, the wall is edited), only the vertices whose cost-to-goal actually
//! depends on them are repaired. Reading the path off is a greedy walk down `g`.
//!
//! Blocking a milestone is private to one planner (one climber's knowledge): the shared
//! [`Roadmap`] is not changed. Roadmap edits reach the planner through the [`Changes`]
//! they return.
//!
//! ```
//! use planner::{DStarLite, MilestoneId, Roadmap, RoadmapParams, Wall};
//! use glam::Vec2;
//! // A 3x3 grid of holds, 5 apart.
//! let holds: Vec<Vec2> = (0..9).map(|i| Vec2::new(5.0 * (i % 3) as f32, 5.0 * (i / 3) as f32)).collect();
//! let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams { max_edge: 6.0, ..Default::default() })?;
//! let mut planner = DStarLite::new(&roadmap, MilestoneId(0), MilestoneId(8))?;
//! let first = planner.path(&roadmap).unwrap();
//! assert!((first.cost - 20.0).abs() < 1e-6);
//! // The centre hold turns out slippery; the route avoids it and costs the same here.
//! planner.block(&roadmap, MilestoneId(4))?;
//! let second = planner.path(&roadmap).unwrap();
//! assert!(!second.milestones.contains(&MilestoneId(4)));
//! # Ok::<(), planner::PlannerError>(())
//! ```

// D* Lite's consistency test `g == rhs` is exact by design: both are sums of the same
// edge costs, and a tolerance would stop repairs early.
#![expect(clippy::float_cmp, reason = "D* Lite compares g and rhs exactly")]

use glam::Vec2;

use crate::{Changes, MilestoneId, Path, PlannerError, Roadmap};

#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
struct Key(f64, f64);

impl Key {
    fn less(self, other: Self) -> bool {
        self.0 < other.0 || (self.0 == other.0 && self.1 < other.1)
    }
}

/// A 4-ary min-heap of nodes by key that knows where each node sits (in [`Node::slot`],
/// which each method is handed), so a key can be changed or a node removed in O(log n): the
/// queue holds exactly the inconsistent nodes, with no stale entries. Four children per
/// node make it half as deep as a binary heap.
#[derive(Debug, Clone, Default)]
struct IndexedHeap {
    heap: Vec<Entry>,
}

const ARITY: usize = 4;

/// A queued node with its key and the [`DStarLite`] epoch the key was computed in.
#[derive(Debug, Clone, Copy)]
struct Entry {
    key: Key,
    node: u32,
    /// The key is current when this equals the planner's epoch: `k_m` and the positions
    /// have not changed since, and the node's `g` and `rhs` never change without a requeue.
    epoch: u32,
}

/// Heap order: by key, then by node id so that ties break the same way every run. Keys are
/// never NaN (costs and the heuristic are finite or infinite), so plain comparisons do.
#[inline]
fn before(a: Entry, b: Entry) -> bool {
    let (x, y) = (a.key, b.key);
    x.0 < y.0 || (x.0 == y.0 && (x.1 < y.1 || (x.1 == y.1 && a.node < b.node)))
}

impl IndexedHeap {
    fn new() -> Self {
        Self { heap: Vec::new() }
    }

    fn top(&self) -> Option<Entry> {
        self.heap.first().copied()
    }

    fn place(&mut self, nodes: &mut [Node], i: usize, entry: Entry) {
        self.heap[i] = entry;
        nodes[entry.node as usize].slot = i as u32;
    }

    fn sift_up(&mut self, nodes: &mut [Node], mut i: usize) {
        let entry = self.heap[i];
        while i > 0 {
            let parent = (i - 1) / ARITY;
            if !before(entry, self.heap[parent]) {
                break;
            }
            let p = self.heap[parent];
            self.place(nodes, i, p);
            i = parent;
        }
        self.place(nodes, i, entry);
    }

    fn sift_down(&mut self, nodes: &mut [Node], mut i: usize) {
        let entry = self.heap[i];
        let n = self.heap.len();
        loop {
            let first = ARITY * i + 1;
            if first >= n {
                break;
            }
            let mut child = first;
            for c in first + 1..(first + ARITY).min(n) {
                if before(self.heap[c], self.heap[child]) {
                    child = c;
                }
            }
            if !before(self.heap[child], entry) {
                break;
            }
            let c = self.heap[child];
            self.place(nodes, i, c);
            i = child;
        }
        self.place(nodes, i, entry);
    }

    /// Inserts `entry`, or changes its node's key.
    fn set(&mut self, nodes: &mut [Node], entry: Entry) {
        let at = nodes[entry.node as usize].slot;
        if at == u32::MAX {
            self.heap.push(entry);
            let last = self.heap.len() - 1;
            self.sift_up(nodes, last);
        } else {
            let i = at as usize;
            let old = self.heap[i];
            self.heap[i] = entry;
            if before(entry, old) {
                self.sift_up(nodes, i);
            } else {
                self.sift_down(nodes, i);
            }
        }
    }

    /// Gives every entry an epoch that no planner epoch equals (`u32::MAX`).
    fn expire(&mut self) {
        for e in &mut self.heap {
            e.epoch = u32::MAX;
        }
    }

    fn contains(nodes: &[Node], node: u32) -> bool {
        nodes[node as usize].slot != u32::MAX
    }

    /// Puts `entry`, whose node is not queued, where the queued `node` is, and takes `node`
    /// out: a removal and an insertion in one sift.
    fn replace(&mut self, nodes: &mut [Node], node: u32, entry: Entry) {
        let i = nodes[node as usize].slot as usize;
        nodes[node as usize].slot = u32::MAX;
        let old = self.heap[i];
        self.place(nodes, i, entry);
        if before(entry, old) {
            self.sift_up(nodes, i);
        } else {
            self.sift_down(nodes, i);
        }
    }

    /// Takes `node` out, if it is queued.
    fn remove(&mut self, nodes: &mut [Node], node: u32) {
        let at = nodes[node as usize].slot;
        if at == u32::MAX {
            return;
        }
        nodes[node as usize].slot = u32::MAX;
        let i = at as usize;
        let Some(last) = self.heap.pop() else { return };
        if i < self.heap.len() {
            self.heap[i] = last;
            nodes[last.node as usize].slot = i as u32;
            if i > 0 && before(last, self.heap[(i - 1) / ARITY]) {
                self.sift_up(nodes, i);
            } else {
                self.sift_down(nodes, i);
            }
        }
    }
}

/// One milestone's search state: 32 bytes, everything a repair reads or writes about a
/// neighbour it relaxes (costs, position for the key, queue slot, blocked flag) in one
/// half of a cache line.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    /// Cost to the goal as last expanded.
    g: f64,
    /// One-step lookahead cost to the goal.
    rhs: f64,
    /// Position, for the heuristic (a removed milestone keeps its last one).
    pos: Vec2,
    /// Where the node is in the queue's heap, or `u32::MAX` when it is not queued.
    slot: u32,
    /// Whether this climber found the milestone unusable.
    blocked: bool,
    /// How many of its edges this climber found unusable ([`DStarLite::block_edge`]): the
    /// blocked-edge set is only looked at where both ends count one.
    cuts: u16,
}

impl Default for Node {
    fn default() -> Self {
        Self {
            g: f64::INFINITY,
            rhs: f64::INFINITY,
            pos: Vec2::ZERO,
            slot: u32::MAX,
            blocked: false,
            cuts: 0,
        }
    }
}

/// An undirected edge as a set key, smaller id first.
fn edge_key(a: MilestoneId, b: MilestoneId) -> (u32, u32) {
    (a.0.min(b.0), a.0.max(b.0))
}

/// An incremental shortest-path planner over a [`Roadmap`], for one climber.
#[derive(Debug, Clone)]
pub struct DStarLite {
    start: MilestoneId,
    goal: MilestoneId,
    last: MilestoneId,
    km: f64,
    /// Bumped whenever `k_m` or a position changes, which changes queued nodes' keys.
    epoch: u32,
    scale: f64,
    /// The inconsistent nodes, by key.
    queue: IndexedHeap,
    /// Per-milestone state, by id.
    nodes: Vec<Node>,
    /// Vertex expansions, for benchmarks and tests.
    expansions: u64,
    /// Edges this climber found unusable, as undirected pairs.
    cut_edges: std::collections::BTreeSet<(u32, u32)>,
    /// The [`Roadmap::lineage`] it was made on.
    lineage: u64,
}

impl DStarLite {
    /// A planner from `start` to `goal`; the first search runs here.
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`].
    pub fn new(
        roadmap: &Roadmap,
        start: MilestoneId,
        goal: MilestoneId,
    ) -> Result<Self, PlannerError> {
        for id in [start, goal] {
            if !roadmap.contains(id) {
                return Err(PlannerError::UnknownMilestone(id));
            }
        }
        let n = roadmap.id_bound();
        let mut planner = Self {
            start,
            goal,
            last: start,
            km: 0.0,
            epoch: 0,
            scale: 0.0,
            queue: IndexedHeap::new(),
            nodes: vec![Node::default(); n],
            expansions: 0,
            cut_edges: std::collections::BTreeSet::new(),
            lineage: roadmap.lineage(),
        };
        planner.reset(roadmap);
        Ok(planner)
    }

    /// Forgets the search (keeping what is blocked) and plans from scratch.
    fn reset(&mut self, roadmap: &Roadmap) {
        let n = roadmap.id_bound();
        self.queue = IndexedHeap::new();
        // Keep what is blocked; forget the search.
        self.nodes.resize(n, Node::default());
        for (i, node) in self.nodes.iter_mut().enumerate() {
            *node = Node {
                // A removed id's node has no edges, so the search never reaches it and
                // its position is never read.
                pos: roadmap
                    .position(MilestoneId(i as u32))
                    .unwrap_or(Vec2::ZERO),
                blocked: node.blocked,
                cuts: node.cuts,
                ..Node::default()
            };
        }
        self.km = 0.0;
        self.last = self.start;
        self.scale = roadmap.safe_heuristic_scale(&[], Vec2::ZERO);
        self.nodes[self.goal.index()].rhs = 0.0;
        let key = self.key(self.goal);
        self.push(self.goal, key);
        self.compute(roadmap);
    }

    /// [`PlannerError::ForeignRoadmap`] unless `roadmap` is of this planner's lineage.
    fn check(&self, roadmap: &Roadmap) -> Result<(), PlannerError> {
        if roadmap.lineage() == self.lineage {
            Ok(())
        } else {
            Err(PlannerError::ForeignRoadmap {
                planner: self.lineage,
                roadmap: roadmap.lineage(),
            })
        }
    }

    /// The climber's current milestone.
    #[must_use]
    pub fn start(&self) -> MilestoneId {
        self.start
    }

    /// The goal milestone.
    #[must_use]
    pub fn goal(&self) -> MilestoneId {
        self.goal
    }

    /// How many vertices the searches have expanded so far.
    #[must_use]
    pub fn expansions(&self) -> u64 {
        self.expansions
    }

    /// Whether this planner treats a milestone as blocked.
    #[must_use]
    pub fn is_blocked(&self, id: MilestoneId) -> bool {
        self.nodes.get(id.index()).is_some_and(|n| n.blocked)
    }

    /// The next milestone on the shortest path (the goal itself when already there), or
    /// `None` when no path is left (or `roadmap` is not the one this planner was made on): what a climber needs each move, in O(degree).
    #[must_use]
    pub fn next_milestone(&self, roadmap: &Roadmap) -> Option<MilestoneId> {
        if self.check(roadmap).is_err() || !self.nodes[self.start.index()].g.is_finite() {
            return None;
        }
        if self.start == self.goal {
            return Some(self.goal);
        }
        self.best_step(roadmap, self.start).map(|(_, next)| next)
    }

    /// The cheapest move from `at` by `c(at, s') + g(s')`: its cost and target.
    fn best_step(&self, roadmap: &Roadmap, at: MilestoneId) -> Option<(f64, MilestoneId)> {
        // `at` itself is never blocked here: walks start at the climber and only step onto
        // milestones with a finite cost.
        let (mut best, mut step, mut next) = (f64::INFINITY, 0.0, at);
        for e in roadmap.neighbors(at) {
            if self.nodes[e.to.index()].blocked || self.is_cut(at, e.to) {
                continue;
            }
            let c = f64::from(e.cost);
            let total = c + self.nodes[e.to.index()].g;
            if total < best {
                (best, step, next) = (total, c, e.to);
            }
        }
        best.is_finite().then_some((step, next))
    }

    /// The shortest path from the current milestone to the goal, read off the search, or
    /// `None` when there is none (or `roadmap` is not the one this planner was made on).
    #[must_use]
    pub fn path(&self, roadmap: &Roadmap) -> Option<Path> {
        let (milestones, cost) = self.walk(roadmap, usize::MAX)?;
        Some(Path { milestones, cost })
    }

    /// The start of the shortest path: the current milestone and up to `steps` milestones
    /// after it (fewer where the goal comes first), or nothing when no path is left (or
    /// `roadmap` is not the one this planner was made on). In O(steps × degree), where
    /// [`path`](Self::path) walks all the way to the goal: what a climber looking a few
    /// holds ahead needs.
    ///
    /// ```
    /// use planner::{DStarLite, MilestoneId, Roadmap, RoadmapParams, Wall};
    /// use glam::Vec2;
    /// // A ladder of holds 4 apart: 0 at the bottom, 4 at the top.
    /// let holds = (0..5).map(|i| Vec2::new(0.0, 4.0 * i as f32)).collect();
    /// let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams { max_edge: 5.0, ..Default::default() })?;
    /// let planner = DStarLite::new(&roadmap, MilestoneId(0), MilestoneId(4))?;
    /// assert_eq!(planner.path_ahead(&roadmap, 2), [MilestoneId(0), MilestoneId(1), MilestoneId(2)]);
    /// assert_eq!(planner.path_ahead(&roadmap, 9), planner.path(&roadmap).unwrap().milestones);
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    #[must_use]
    pub fn path_ahead(&self, roadmap: &Roadmap, steps: usize) -> Vec<MilestoneId> {
        self.walk(roadmap, steps)
            .map(|(m, _)| m)
            .unwrap_or_default()
    }

    /// Up to `steps` moves along the shortest path from the current milestone: the
    /// milestones, from the current one on, and their cost.
    fn walk(&self, roadmap: &Roadmap, steps: usize) -> Option<(Vec<MilestoneId>, f64)> {
        if self.check(roadmap).is_err() || !self.nodes[self.start.index()].g.is_finite() {
            return None;
        }
        let mut milestones = vec![self.start];
        let mut cost = 0.0;
        let mut at = self.start;
        while at != self.goal && milestones.len() <= steps {
            if milestones.len() > roadmap.id_bound() {
                return None;
            }
            let (c, next) = self.best_step(roadmap, at)?;
            cost += c;
            milestones.push(next);
            at = next;
        }
        Some((milestones, cost))
    }

    /// The climber moved to milestone `to`: usually the next one on the path, which costs
    /// nothing, but any milestone will do (a fall after a slip); the search then extends
    /// to cover it.
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`], or [`PlannerError::ForeignRoadmap`] for a roadmap
    /// this planner was not made on.
    pub fn move_to(&mut self, roadmap: &Roadmap, to: MilestoneId) -> Result<(), PlannerError> {
        self.check(roadmap)?;
        if !roadmap.contains(to) {
            return Err(PlannerError::UnknownMilestone(to));
        }
        self.grow(roadmap.id_bound());
        self.start = to;
        // Along the path `to` is already consistent and this returns at once.
        self.repair(roadmap, &[], &[]);
        Ok(())
    }

    /// The climber found milestone `id` unusable (it slipped there): every edge touching it
    /// now costs infinity for this planner, and the path is repaired.
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`], or [`PlannerError::ForeignRoadmap`] for a roadmap
    /// this planner was not made on.
    pub fn block(&mut self, roadmap: &Roadmap, id: MilestoneId) -> Result<(), PlannerError> {
        self.set_blocked(roadmap, id, true)
    }

    /// Undoes [`DStarLite::block`].
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`], or [`PlannerError::ForeignRoadmap`] for a roadmap
    /// this planner was not made on.
    pub fn unblock(&mut self, roadmap: &Roadmap, id: MilestoneId) -> Result<(), PlannerError> {
        self.set_blocked(roadmap, id, false)
    }

    /// The climber found the move between milestones `a` and `b` unusable (its body cannot
    /// make it): the edge costs infinity for this planner, both ways, and the path is
    /// repaired. The milestones themselves stay usable by other edges. Blocking an edge
    /// the roadmap does not have, or one already blocked, changes nothing.
    ///
    /// ```
    /// use planner::{DStarLite, MilestoneId, Roadmap, RoadmapParams, Wall};
    /// use glam::Vec2;
    /// // A square: 0 (0, 0), 1 (0, 5), 2 (5, 0), 3 (5, 5).
    /// let holds = vec![Vec2::ZERO, Vec2::new(0.0, 5.0), Vec2::new(5.0, 0.0), Vec2::new(5.0, 5.0)];
    /// let roadmap = Roadmap::build(&Wall { holds, ..Default::default() }, RoadmapParams { max_edge: 6.0, ..Default::default() })?;
    /// let mut planner = DStarLite::new(&roadmap, MilestoneId(0), MilestoneId(1))?;
    /// assert_eq!(planner.next_milestone(&roadmap), Some(MilestoneId(1)));
    /// planner.block_edge(&roadmap, MilestoneId(0), MilestoneId(1))?;
    /// assert!(planner.is_edge_blocked(MilestoneId(1), MilestoneId(0)));
    /// // The long way round: 0 -> 2 -> 3 -> 1.
    /// assert_eq!(planner.path(&roadmap).unwrap().milestones.len(), 4);
    /// planner.unblock_edge(&roadmap, MilestoneId(0), MilestoneId(1))?;
    /// assert_eq!(planner.next_milestone(&roadmap), Some(MilestoneId(1)));
    /// # Ok::<(), planner::PlannerError>(())
    /// ```
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`], or [`PlannerError::ForeignRoadmap`] for a roadmap
    /// this planner was not made on.
    pub fn block_edge(
        &mut self,
        roadmap: &Roadmap,
        a: MilestoneId,
        b: MilestoneId,
    ) -> Result<(), PlannerError> {
        self.set_edge_blocked(roadmap, a, b, true)
    }

    /// Undoes [`DStarLite::block_edge`].
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`], or [`PlannerError::ForeignRoadmap`] for a roadmap
    /// this planner was not made on.
    pub fn unblock_edge(
        &mut self,
        roadmap: &Roadmap,
        a: MilestoneId,
        b: MilestoneId,
    ) -> Result<(), PlannerError> {
        self.set_edge_blocked(roadmap, a, b, false)
    }

    /// Whether this planner treats the move between `a` and `b` as blocked (by
    /// [`DStarLite::block_edge`]; a blocked milestone blocks its edges without this).
    #[must_use]
    pub fn is_edge_blocked(&self, a: MilestoneId, b: MilestoneId) -> bool {
        self.cut_edges.contains(&edge_key(a, b))
    }

    /// The edges blocked by [`DStarLite::block_edge`], as pairs with the smaller id first.
    pub fn blocked_edges(&self) -> impl Iterator<Item = (MilestoneId, MilestoneId)> + '_ {
        self.cut_edges
            .iter()
            .map(|&(a, b)| (MilestoneId(a), MilestoneId(b)))
    }

    /// Whether the edge between node indices `u` and `v` is blocked: a set look-up only
    /// where both ends have a blocked edge.
    #[inline]
    fn is_cut(&self, u: MilestoneId, v: MilestoneId) -> bool {
        self.nodes[u.index()].cuts > 0
            && self.nodes[v.index()].cuts > 0
            && self.cut_edges.contains(&edge_key(u, v))
    }

    fn set_edge_blocked(
        &mut self,
        roadmap: &Roadmap,
        a: MilestoneId,
        b: MilestoneId,
        blocked: bool,
    ) -> Result<(), PlannerError> {
        self.check(roadmap)?;
        for id in [a, b] {
            if !roadmap.contains(id) {
                return Err(PlannerError::UnknownMilestone(id));
            }
        }
        if a == b {
            return Ok(());
        }
        self.grow(roadmap.id_bound());
        let key = edge_key(a, b);
        let changed = if blocked {
            self.cut_edges.insert(key)
        } else {
            self.cut_edges.remove(&key)
        };
        if !changed {
            return Ok(());
        }
        for id in [a, b] {
            let cuts = &mut self.nodes[id.index()].cuts;
            *cuts = if blocked {
                cuts.saturating_add(1)
            } else {
                cuts.saturating_sub(1)
            };
        }
        if !roadmap.has_edge(a, b) {
            return Ok(());
        }
        self.advance_km();
        // Only the two directed moves change, so only the two ends' `rhs` (over their own
        // successors, O(degree)) need recomputing.
        for u in [a, b] {
            if u == self.goal || self.nodes[u.index()].blocked {
                continue;
            }
            self.nodes[u.index()].rhs = self.best_successor(roadmap, u);
            self.enqueue(u);
        }
        self.compute(roadmap);
        Ok(())
    }

    fn set_blocked(
        &mut self,
        roadmap: &Roadmap,
        id: MilestoneId,
        blocked: bool,
    ) -> Result<(), PlannerError> {
        self.check(roadmap)?;
        if !roadmap.contains(id) {
            return Err(PlannerError::UnknownMilestone(id));
        }
        self.grow(roadmap.id_bound());
        if self.nodes[id.index()].blocked == blocked {
            return Ok(());
        }
        self.nodes[id.index()].blocked = blocked;
        self.advance_km();
        // Only the edges touching `id` change (to infinity, or back to their cost), so
        // only `id` and the neighbours whose `rhs` runs through it need work (the paper's
        // Figure 4 for edge cost changes).
        let g = self.nodes[id.index()].g;
        for e in roadmap.neighbors(id) {
            let p = e.to;
            if p == self.goal || self.nodes[p.index()].blocked || self.is_cut(p, id) {
                continue;
            }
            // The move from `p` onto `id` (costs may differ by direction).
            let Some(into) = roadmap.edge_cost(p, id) else {
                continue;
            };
            let via = f64::from(into) + g;
            let rhs = self.nodes[p.index()].rhs;
            if blocked && rhs == via {
                self.nodes[p.index()].rhs = self.best_successor(roadmap, p);
                self.enqueue(p);
            } else if !blocked && via < rhs {
                self.nodes[p.index()].rhs = via;
                self.enqueue(p);
            }
        }
        self.update_vertex(roadmap, id);
        self.compute(roadmap);
        Ok(())
    }

    /// The roadmap changed (an edit returned `changes`): repair the search. The goal and the
    /// current milestone must still exist.
    ///
    /// # Errors
    /// [`PlannerError::UnknownMilestone`] when the goal or the current milestone was
    /// removed; plan anew with [`DStarLite::new`] then. [`PlannerError::ForeignRoadmap`]
    /// for a roadmap this planner was not made on.
    pub fn apply(&mut self, roadmap: &Roadmap, changes: &Changes) -> Result<(), PlannerError> {
        self.check(roadmap)?;
        for id in [self.goal, self.start] {
            if !roadmap.contains(id) {
                return Err(PlannerError::UnknownMilestone(id));
            }
        }
        self.grow(roadmap.id_bound());
        // A cheaper edge may lower the heuristic scale, and moving the climber's own hold
        // changes the heuristic of every queued key, either way: the keys must stay lower
        // bounds, so plan afresh then.
        let scale = roadmap.safe_heuristic_scale(&[], Vec2::ZERO);
        let start_moved = roadmap.position(self.start) != Some(self.nodes[self.start.index()].pos);
        if scale < self.scale || start_moved {
            self.reset(roadmap);
            return Ok(());
        }
        for &m in &changes.milestones {
            if let Some(p) = roadmap.position(m)
                && self.nodes[m.index()].pos != p
            {
                self.nodes[m.index()].pos = p;
                self.new_epoch();
            }
        }
        self.repair(roadmap, &changes.edges, &changes.milestones);
        Ok(())
    }

    fn grow(&mut self, n: usize) {
        if self.nodes.len() < n {
            self.nodes.resize(n, Node::default());
        }
    }

    fn repair(
        &mut self,
        roadmap: &Roadmap,
        edges: &[(MilestoneId, MilestoneId)],
        milestones: &[MilestoneId],
    ) {
        self.advance_km();
        let mut touched: Vec<MilestoneId> = edges
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .chain(milestones.iter().copied())
            .collect();
        touched.sort_unstable();
        touched.dedup();
        for u in touched {
            self.update_vertex(roadmap, u);
        }
        self.compute(roadmap);
    }

    /// D* Lite's `k_m += h(s_last, s_start)`, once per change, before repairing.
    fn advance_km(&mut self) {
        let moved = self.heuristic(self.last, self.start);
        if moved != 0.0 {
            self.km += moved;
            self.new_epoch();
        }
        self.last = self.start;
    }

    /// Marks every queued key as possibly stale.
    fn new_epoch(&mut self) {
        self.epoch += 1;
        if self.epoch == u32::MAX {
            // After four billion epochs: rather than let an old entry's number come round
            // again, give every entry one that no epoch will equal.
            self.queue.expire();
            self.epoch = 0;
        }
    }

    fn heuristic(&self, a: MilestoneId, b: MilestoneId) -> f64 {
        self.scale
            * f64::from(
                self.nodes[a.index()]
                    .pos
                    .distance(self.nodes[b.index()].pos),
            )
    }

    fn key(&self, s: MilestoneId) -> Key {
        self.key_with(s.index(), self.heuristic(self.start, s))
    }

    /// `key(s)` given its heuristic term `h(s_start, s)`: the loop's stopping test passes
    /// zero for the start itself and skips the square root.
    fn key_with(&self, s: usize, h: f64) -> Key {
        let m = self.nodes[s].g.min(self.nodes[s].rhs);
        Key(m + h + self.km, m)
    }

    fn entry(&self, s: MilestoneId, key: Key) -> Entry {
        Entry {
            key,
            node: s.0,
            epoch: self.epoch,
        }
    }

    fn push(&mut self, s: MilestoneId, key: Key) {
        let entry = self.entry(s, key);
        self.queue.set(&mut self.nodes, entry);
    }

    /// `rhs(u) = min over successors s' of c(u, s') + g(s')`, then requeue `u`.
    fn update_vertex(&mut self, roadmap: &Roadmap, u: MilestoneId) {
        if u != self.goal {
            self.nodes[u.index()].rhs = self.best_successor(roadmap, u);
        }
        self.enqueue(u);
    }

    fn best_successor(&self, roadmap: &Roadmap, u: MilestoneId) -> f64 {
        if self.nodes[u.index()].blocked {
            return f64::INFINITY;
        }
        let mut best = f64::INFINITY;
        for e in roadmap.neighbors(u) {
            if !self.nodes[e.to.index()].blocked && !self.is_cut(u, e.to) {
                best = best.min(f64::from(e.cost) + self.nodes[e.to.index()].g);
            }
        }
        best
    }

    /// Puts `u` in the queue with its current key if it is inconsistent, else takes it out.
    /// `u` must be a live milestone, or a removed one with no edges left (whose `rhs` is
    /// then infinite: once expanded it is consistent and leaves the queue).
    fn enqueue(&mut self, u: MilestoneId) {
        if self.nodes[u.index()].g == self.nodes[u.index()].rhs {
            self.queue.remove(&mut self.nodes, u.0);
        } else {
            let key = self.key(u);
            self.push(u, key);
        }
    }

    /// ComputeShortestPath of the optimised D* Lite (the paper's Figure 4): a predecessor's
    /// `rhs` is lowered in O(1) when `u` becomes consistent, and recomputed over its
    /// successors only when it depended on `u`'s old value.
    ///
    /// A predecessor whose `rhs` did not change is not requeued: its queued key is then
    /// one computed earlier with a smaller `k_m`, a lower bound of its current key, which
    /// the loop's `k_old < k_new` test already handles (the lazy keys the paper relies on).
    fn compute(&mut self, roadmap: &Roadmap) {
        loop {
            let s = self.start.index();
            let start_key = self.key_with(s, 0.0);
            let Some(top) = self.queue.top() else { break };
            let (k_old, u) = (top.key, MilestoneId(top.node));
            if !(k_old.less(start_key) || self.nodes[s].rhs != self.nodes[s].g) {
                break;
            }
            self.expansions += 1;
            // A key from this epoch is current; only an older one needs recomputing.
            if top.epoch != self.epoch {
                let k_new = self.key(u);
                if k_old.less(k_new) {
                    self.push(u, k_new);
                    continue;
                }
            }
            let ui = u.index();
            let Node {
                g, rhs, blocked, ..
            } = self.nodes[ui];
            if g > rhs {
                // `u` becomes consistent and leaves the queue. The first neighbour that
                // enters the queue takes its place in the heap, which saves a removal
                // and an insertion.
                self.nodes[ui].g = rhs;
                let mut queued = true;
                if !blocked {
                    // (Every edge into a blocked milestone costs infinity.)
                    for e in roadmap.neighbors(u) {
                        let p = e.to;
                        if self.is_cut(p, u) {
                            continue;
                        }
                        let via = f64::from(e.cost) + rhs;
                        let node = &mut self.nodes[p.index()];
                        if via < node.rhs && p != self.goal && !node.blocked {
                            node.rhs = via;
                            if queued && node.g != via && !IndexedHeap::contains(&self.nodes, p.0) {
                                let key = self.key(p);
                                let entry = self.entry(p, key);
                                self.queue.replace(&mut self.nodes, u.0, entry);
                                queued = false;
                            } else {
                                self.enqueue(p);
                            }
                        }
                    }
                }
                if queued {
                    self.queue.remove(&mut self.nodes, u.0);
                }
            } else {
                // `u` stays queued until its new key is known (the `enqueue` below).
                self.nodes[ui].g = f64::INFINITY;
                if !blocked {
                    for e in roadmap.neighbors(u) {
                        let p = e.to;
                        let node = self.nodes[p.index()];
                        if node.rhs == f64::from(e.cost) + g
                            && p != self.goal
                            && !node.blocked
                            && !self.is_cut(p, u)
                        {
                            self.nodes[p.index()].rhs = self.best_successor(roadmap, p);
                            self.enqueue(p);
                        }
                    }
                }
                if u != self.goal {
                    self.nodes[ui].rhs = self.best_successor(roadmap, u);
                }
                self.enqueue(u);
            }
        }
    }
}
