//! The roadmap's edges in the two forms it needs, and its connected components.
//!
//! Edits change per-milestone lists; searches read one flat array (compressed sparse rows:
//! milestone `i`'s edges are `flat[offsets[i]..offsets[i + 1]]`), which a fresh build
//! writes directly without making the lists at all. [`Edges`] holds both and says in its
//! [`State`] which one is current, so no reader has to guess.

use super::build::alongside;
use super::{Edge, FoundEdge, MilestoneId, Slot};

/// Which of the two forms holds the edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// A fresh build's: the flat arrays and components hold the edges, and there are no
    /// lists yet (the first edit makes them).
    Flat,
    /// The lists and the flat arrays agree, and so do the components.
    Synced,
    /// An edit has changed the lists; the flat arrays and components are stale until
    /// [`Edges::commit`].
    Editing,
}

/// A roadmap's edges and components (see the module).
#[derive(Debug, Clone)]
pub(super) struct Edges {
    lists: Vec<Vec<Edge>>,
    offsets: Vec<u32>,
    flat: Vec<Edge>,
    component: Vec<u32>,
    state: State,
}

impl Default for Edges {
    fn default() -> Self {
        Self {
            lists: Vec::new(),
            offsets: vec![0],
            flat: Vec::new(),
            component: Vec::new(),
            state: State::Flat,
        }
    }
}

impl Edges {
    /// A fresh build's edges `found` between the milestones in `slots`, straight into the
    /// flat arrays (no lists until an edit needs them), with their components: the two
    /// side by side when `parallel`.
    pub(super) fn built(slots: &[Option<Slot>], found: &[FoundEdge], parallel: bool) -> Self {
        let ((offsets, flat), component) = alongside(
            parallel,
            || flat_arrays(slots.len(), found),
            || label_components(slots, found.iter().map(|e| (e.0.index(), e.1.index()))),
        );
        Self {
            lists: Vec::new(),
            offsets,
            flat,
            component,
            state: State::Flat,
        }
    }

    /// Per-milestone lists, to be committed.
    pub(super) fn from_lists(lists: Vec<Vec<Edge>>) -> Self {
        Self {
            lists,
            state: State::Editing,
            ..Self::default()
        }
    }

    /// The current edges of `id` (during an edit, as the edit has left them).
    pub(super) fn of(&self, id: MilestoneId) -> &[Edge] {
        match self.state {
            State::Flat => self.flat_of(id),
            State::Synced | State::Editing => self.lists.get(id.index()).map_or(&[], Vec::as_slice),
        }
    }

    /// The edges of `id` in the flat arrays: what the searches read, current outside an
    /// edit.
    pub(super) fn flat_of(&self, id: MilestoneId) -> &[Edge] {
        debug_assert!(self.state != State::Editing, "flat edges read mid-edit");
        let i = id.index();
        match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&from), Some(&to)) => &self.flat[from as usize..to as usize],
            _ => &[],
        }
    }

    /// The lists, for an edit: made from the flat arrays the first time. The flat arrays
    /// and components are stale until [`Edges::commit`].
    pub(super) fn lists_mut(&mut self) -> &mut Vec<Vec<Edge>> {
        if self.state == State::Flat {
            self.lists = (0..self.offsets.len().saturating_sub(1) as u32)
                .map(|i| self.flat_of(MilestoneId(i)).to_vec())
                .collect();
        }
        self.state = State::Editing;
        &mut self.lists
    }

    /// Adds the edge `a`-`b` to both ends' lists.
    pub(super) fn connect(&mut self, a: MilestoneId, b: MilestoneId, cost: f32) {
        let lists = self.lists_mut();
        lists[a.index()].push(Edge { to: b, cost });
        lists[b.index()].push(Edge { to: a, cost });
    }

    /// Removes the edge `a`-`b` from both ends' lists.
    pub(super) fn disconnect(&mut self, a: MilestoneId, b: MilestoneId) {
        let lists = self.lists_mut();
        lists[a.index()].retain(|e| e.to != b);
        lists[b.index()].retain(|e| e.to != a);
    }

    /// After an edit that changed costs only: the flat arrays from the lists (the
    /// components stay as they are).
    pub(super) fn commit_costs(&mut self) {
        if self.state == State::Editing {
            self.offsets.clear();
            self.flat.clear();
            self.offsets.reserve(self.lists.len() + 1);
            self.offsets.push(0);
            for list in &self.lists {
                self.flat.extend_from_slice(list);
                self.offsets.push(self.flat.len() as u32);
            }
            self.state = State::Synced;
        }
    }

    /// After an edit: the flat arrays from the lists, and the components of the milestones
    /// in `slots`.
    pub(super) fn commit(&mut self, slots: &[Option<Slot>]) {
        self.commit_costs();
        let (offsets, flat) = (&self.offsets, &self.flat);
        let joined = offsets.windows(2).enumerate().flat_map(|(a, range)| {
            flat[range[0] as usize..range[1] as usize]
                .iter()
                .map(move |e| (a, e.to.index()))
        });
        self.component = label_components(slots, joined);
    }

    /// The component label of `id` (`None` for an id the roadmap never had or removed).
    pub(super) fn component(&self, id: MilestoneId) -> Option<u32> {
        debug_assert!(self.state != State::Editing, "components read mid-edit");
        self.component
            .get(id.index())
            .copied()
            .filter(|&c| c != u32::MAX)
    }
}

/// The flat edge arrays (offsets and edges) of milestones `0..n` joined by `found`, in the
/// order that laying the edges out in lists and flattening them would give.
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
pub(super) fn label_components(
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;
    use spade::handles::FixedVertexHandle;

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
}
