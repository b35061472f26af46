//! Property tests: random edit sequences against a rebuild from scratch, and D* Lite
//! against Dijkstra under random blocks, unblocks and moves. proptest shrinks a failure to
//! its shortest sequence.

mod common;

use common::{dijkstra, random_roadmap};
use glam::Vec2;
use planner::{DStarLite, MilestoneId, Obstacle, Roadmap, Wall};
use proptest::prelude::*;

/// One edit of the wall, as the inspector makes them. Indices pick among what exists.
#[derive(Debug, Clone)]
enum Edit {
    AddMilestone(Vec2),
    RemoveMilestone(usize),
    MoveMilestone(usize, Vec2),
    AddCircle(Vec2, f32),
    AddSegment(Vec2, Vec2),
    RemoveObstacle(usize),
    ReplaceObstacle(usize, Vec2),
}

fn point() -> impl Strategy<Value = Vec2> {
    (-100.0f32..100.0, -100.0f32..100.0).prop_map(|(x, y)| Vec2::new(x, y))
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        3 => point().prop_map(Edit::AddMilestone),
        2 => any::<usize>().prop_map(Edit::RemoveMilestone),
        2 => (any::<usize>(), point()).prop_map(|(i, p)| Edit::MoveMilestone(i, p)),
        1 => (point(), 1.0f32..6.0).prop_map(|(c, r)| Edit::AddCircle(c, r)),
        1 => (point(), point()).prop_map(|(a, d)| Edit::AddSegment(a, a + d * 0.1)),
        1 => any::<usize>().prop_map(Edit::RemoveObstacle),
        1 => (any::<usize>(), point()).prop_map(|(i, p)| Edit::ReplaceObstacle(i, p)),
    ]
}

/// Applies `edit`; an edit the roadmap refuses (a milestone inside rock, the last
/// milestone removed) must leave it as it was, which the invariants then check.
fn apply(roadmap: &mut Roadmap, edit: &Edit) {
    let ids: Vec<MilestoneId> = roadmap.milestones().collect();
    let pick = |i: usize| ids[i % ids.len()];
    let obstacles = roadmap.obstacles().len();
    // Refused edits are part of the property: whatever the answer, the roadmap must
    // still equal a rebuild, so each result is deliberately not unwrapped.
    match *edit {
        Edit::AddMilestone(p) => drop(roadmap.add_milestone(p)),
        Edit::RemoveMilestone(i) if ids.len() > 2 => drop(roadmap.remove_milestone(pick(i))),
        Edit::MoveMilestone(i, p) if !ids.is_empty() => {
            drop(roadmap.move_milestone(pick(i), p));
        }
        Edit::AddCircle(c, r) => {
            let o = Obstacle::circle(c, r, 1.0).expect("a valid circle");
            drop(roadmap.add_obstacle(o));
        }
        Edit::AddSegment(a, b) if a.distance(b) > 0.1 => {
            let o = Obstacle::segment(a, b, 0.5).expect("a valid segment");
            drop(roadmap.add_obstacle(o));
        }
        Edit::RemoveObstacle(i) if obstacles > 0 => drop(roadmap.remove_obstacle(i % obstacles)),
        Edit::ReplaceObstacle(i, p) if obstacles > 0 => {
            let o = Obstacle::segment(p, p + Vec2::new(8.0, 3.0), 0.5).expect("a valid segment");
            drop(roadmap.replace_obstacle(i % obstacles, o));
        }
        _ => {}
    }
}

/// The roadmap's edges as position pairs (ids differ between an edited roadmap and a
/// rebuild), each pair ordered, sorted, with its cost.
fn edges_by_position(roadmap: &Roadmap) -> Vec<([f32; 4], f32)> {
    let at = |id| roadmap.position(id).expect("an edge's milestone exists");
    let mut edges: Vec<_> = roadmap
        .edges()
        .map(|(a, b, cost)| {
            let (p, q) = (at(a), at(b));
            let (p, q) = if (p.x, p.y) <= (q.x, q.y) {
                (p, q)
            } else {
                (q, p)
            };
            ([p.x, p.y, q.x, q.y], cost)
        })
        .collect();
    edges.sort_unstable_by(|a, b| a.partial_cmp(b).expect("no NaN in a roadmap"));
    edges
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// Any sequence of edits leaves the roadmap with the edges and costs that building
    /// the edited wall from scratch gives, and its bookkeeping consistent after each edit.
    #[test]
    fn random_edit_sequences_leave_the_roadmap_equal_to_a_rebuild(
        seed in 0u64..1_000,
        extra_edges in any::<bool>(),
        edits in prop::collection::vec(edit(), 1..30),
    ) {
        let mut roadmap = random_roadmap(seed, 150, 6, extra_edges);
        for (step, e) in edits.iter().enumerate() {
            apply(&mut roadmap, e);
            prop_assert_eq!(roadmap.check_invariants(), None, "after edit {} ({:?})", step, e);
        }
        // A milestone that rock now covers stays in the roadmap, isolated, and still a
        // vertex of the triangulation, so it keeps the Delaunay edge across it from its
        // neighbours; a fresh build refuses a hold inside rock. So the covered milestones
        // are removed (one more edit) before the comparison.
        let covered: Vec<MilestoneId> = roadmap.milestones().filter(|&id| roadmap.is_covered(id)).collect();
        for id in covered {
            roadmap.remove_milestone(id).expect("a covered milestone can be removed");
        }
        prop_assert_eq!(roadmap.check_invariants(), None, "after removing the covered milestones");
        let open: Vec<MilestoneId> = roadmap.milestones().collect();
        let wall = Wall {
            holds: open.iter().map(|&id| roadmap.position(id).unwrap()).collect(),
            obstacles: roadmap.obstacles().to_vec(),
            sampling: None,
        };
        let rebuilt = Roadmap::build(&wall, roadmap.params()).expect("the edited wall builds");
        prop_assert_eq!(rebuilt.milestone_count(), open.len());
        let (theirs, mine) = (edges_by_position(&rebuilt), edges_by_position(&roadmap));
        let only_rebuilt: Vec<_> = theirs.iter().filter(|e| !mine.contains(e)).collect();
        let only_edited: Vec<_> = mine.iter().filter(|e| !theirs.contains(e)).collect();
        prop_assert!(
            only_rebuilt.is_empty() && only_edited.is_empty(),
            "edges only in the rebuild: {:?}; only in the edited roadmap: {:?}",
            only_rebuilt, only_edited
        );
    }
}

/// One thing that happens to a climber's route. Indices pick among the milestones.
#[derive(Debug, Clone)]
enum Happening {
    /// The climber is put down elsewhere (the inspector's drag).
    Jump(usize),
    /// The climber takes the next hop of its route.
    Step,
    Block(usize),
    /// A hold on the planned route turns out slippery.
    BlockOnRoute(usize),
    Unblock(usize),
}

fn happening() -> impl Strategy<Value = Happening> {
    prop_oneof![
        1 => any::<usize>().prop_map(Happening::Jump),
        2 => Just(Happening::Step),
        2 => any::<usize>().prop_map(Happening::Block),
        3 => any::<usize>().prop_map(Happening::BlockOnRoute),
        2 => any::<usize>().prop_map(Happening::Unblock),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// After every block, unblock and move, D* Lite's repaired route costs exactly what
    /// Dijkstra from scratch finds, and it finds one exactly when Dijkstra does.
    #[test]
    fn dstar_lite_equals_dijkstra_under_random_blocks_unblocks_and_moves(
        seed in 0u64..1_000,
        extra_edges in any::<bool>(),
        start in any::<usize>(),
        goal in any::<usize>(),
        happenings in prop::collection::vec(happening(), 1..40),
    ) {
        let roadmap = random_roadmap(seed, 300, 12, extra_edges);
        let ids: Vec<MilestoneId> = roadmap.milestones().collect();
        let pick = |i: usize| ids[i % ids.len()];
        let (mut at, goal) = (pick(start), pick(goal));
        prop_assume!(at != goal);
        let mut planner = DStarLite::new(&roadmap, at, goal).unwrap();
        let mut blocked: Vec<MilestoneId> = Vec::new();
        for (step, h) in happenings.iter().enumerate() {
            match *h {
                Happening::Jump(i) => {
                    let to = pick(i);
                    if to != goal && !blocked.contains(&to) {
                        at = to;
                        planner.move_to(&roadmap, at).unwrap();
                    }
                }
                Happening::Step => {
                    if let Some(next) = planner.next_milestone(&roadmap) {
                        at = next;
                        planner.move_to(&roadmap, at).unwrap();
                    }
                }
                Happening::Block(i) => {
                    let m = pick(i);
                    if m != at && m != goal && !blocked.contains(&m) {
                        blocked.push(m);
                        planner.block(&roadmap, m).unwrap();
                    }
                }
                Happening::BlockOnRoute(i) => {
                    if let Some(p) = planner.path(&roadmap)
                        && p.milestones.len() > 2
                    {
                        let m = p.milestones[1 + i % (p.milestones.len() - 2)];
                        blocked.push(m);
                        planner.block(&roadmap, m).unwrap();
                    }
                }
                Happening::Unblock(i) => {
                    if !blocked.is_empty() {
                        let m = blocked.swap_remove(i % blocked.len());
                        planner.unblock(&roadmap, m).unwrap();
                    }
                }
            }
            let reference = dijkstra(&roadmap, at, goal, &|m| blocked.contains(&m));
            let repaired = planner.path(&roadmap).map(|p| p.cost);
            match (reference, repaired) {
                (Some(r), Some(d)) => prop_assert!(
                    (r - d).abs() <= 1e-9 * r.max(1.0),
                    "after {} ({:?}): D* Lite {} vs Dijkstra {}", step, h, d, r
                ),
                (r, d) => prop_assert_eq!(r.is_some(), d.is_some(), "after {} ({:?})", step, h),
            }
        }
    }
}
