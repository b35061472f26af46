//! Roadmaps serialize as their parameters, obstacles, milestones (by id, `null` for a
//! removed id), covered milestones and edges. Loading rebuilds the triangulation and
//! the indexes and checks that every edge joins live milestones. The cost function is
//! not stored: a loaded roadmap keeps the stored edge costs and uses
//! [`length_cost`](super::length_cost) for edges made later, until
//! [`Roadmap::set_cost_fn`](super::Roadmap::set_cost_fn) is called again.

use glam::Vec2;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use spade::{DelaunayTriangulation, Triangulation};

use super::triangulation::{Vertex, point};
use super::{Edge, MilestoneId, Roadmap, RoadmapParams, Slot};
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
        roadmap.edges.commit(&roadmap.slots);
        Ok(roadmap)
    }
}
