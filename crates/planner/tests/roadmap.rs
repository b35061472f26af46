//! The roadmap: edges, obstacles, incremental edits, determinism, serde, bad input.

mod common;

use common::{random_roadmap, random_wall};
use glam::Vec2;
use planner::{
    MAX_MILESTONES, MilestoneId, Obstacle, PlannerError, Roadmap, RoadmapParams, Role, Sampling,
    Wall,
};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

#[test]
fn edges_respect_length_range_and_margins() {
    for extra in [false, true] {
        let roadmap = random_roadmap(1, 1500, 40, extra);
        let params = roadmap.params();
        assert!(roadmap.edge_count() > roadmap.milestone_count());
        for (a, b, cost) in roadmap.edges() {
            let (pa, pb) = (roadmap.position(a).unwrap(), roadmap.position(b).unwrap());
            let length = pa.distance(pb);
            assert!(length >= params.min_edge && length <= params.max_edge);
            assert!((cost - length).abs() < 1e-5);
            for o in roadmap.obstacles() {
                assert!(
                    o.distance_to_segment(pa, pb) > o.margin,
                    "edge {a}-{b} touches {o:?}"
                );
            }
        }
        for id in roadmap.milestones() {
            let p = roadmap.position(id).unwrap();
            assert!(
                roadmap.obstacles().iter().all(|o| !o.contains(p)),
                "milestone {id} inside an obstacle"
            );
        }
        assert_eq!(roadmap.check_invariants(), None);
    }
}

/// Walls of 4096 milestones and more check their edges on two threads, with a clearance
/// shortcut, and keep them in flat arrays until the first edit: the edges must still be
/// exactly the valid Delaunay edges, before and after edits.
#[test]
fn large_walls_build_the_same_edges() {
    let wall = random_wall(5, 6000, 120);
    let params = RoadmapParams {
        min_edge: 0.5,
        max_edge: 6.0,
        extra_edges: false,
    };
    let mut roadmap = Roadmap::build(&wall, params).unwrap();
    assert!(roadmap.milestone_count() > 5000);
    assert_eq!(roadmap.check_invariants(), None);
    let obstacles = roadmap.obstacles().to_vec();
    for (a, b, _) in roadmap.edges() {
        let (pa, pb) = (roadmap.position(a).unwrap(), roadmap.position(b).unwrap());
        assert!(obstacles.iter().all(|o| !o.blocks(pa, pb)), "edge {a}-{b}");
    }
    let first = roadmap.milestones().nth(10).unwrap();
    let edges_before = roadmap.edge_count();
    roadmap.remove_milestone(first).unwrap();
    assert!(roadmap.edge_count() < edges_before);
    assert_eq!(roadmap.check_invariants(), None);
    let second = roadmap.milestones().nth(20).unwrap();
    let to = roadmap.position(second).unwrap() + Vec2::new(0.3, -0.2);
    roadmap.move_milestone(second, to).unwrap();
    assert_eq!(roadmap.check_invariants(), None);
}

#[test]
fn extra_edges_add_every_feasible_move() {
    let base = random_roadmap(2, 800, 10, false);
    let extra = random_roadmap(2, 800, 10, true);
    assert!(extra.edge_count() > base.edge_count());
    // Every Delaunay edge is still there.
    for (a, b, _) in base.edges() {
        assert!(extra.has_edge(a, b));
    }
}

#[test]
fn same_seed_same_roadmap_other_seed_other_roadmap() {
    let a = random_roadmap(42, 1000, 20, false);
    let b = random_roadmap(42, 1000, 20, false);
    let c = random_roadmap(43, 1000, 20, false);
    assert_eq!(a, b);
    assert_ne!(a, c);
    // Pin the generator: the first sampled milestone for seed 42 is fixed forever.
    let first = a.position(MilestoneId(0)).unwrap();
    let again = random_roadmap(42, 1, 20, false)
        .position(MilestoneId(0))
        .unwrap();
    assert_eq!(first, again);
}

#[test]
fn incremental_edits_equal_a_rebuild() {
    for (seed, extra) in [(7, false), (8, true)] {
        let mut roadmap = random_roadmap(seed, 400, 15, extra);
        let mut rng = Pcg64::seed_from_u64(seed);
        for step in 0..120 {
            let ids: Vec<MilestoneId> = roadmap.milestones().collect();
            let p = Vec2::new(
                rng.random_range(-100.0..100.0),
                rng.random_range(-100.0..100.0),
            );
            let pick = ids[rng.random_range(0..ids.len())];
            match step % 6 {
                0 | 1 => {
                    let _ = roadmap.add_milestone(p);
                }
                2 => {
                    roadmap.remove_milestone(pick).unwrap();
                }
                3 => {
                    let _ = roadmap.move_milestone(pick, p);
                }
                4 => {
                    let o = Obstacle::circle(p, rng.random_range(1.0..6.0), 1.0).unwrap();
                    roadmap.add_obstacle(o).unwrap();
                }
                _ => {
                    if !roadmap.obstacles().is_empty() {
                        let i = rng.random_range(0..roadmap.obstacles().len());
                        if step % 12 == 5 {
                            roadmap.remove_obstacle(i).unwrap();
                        } else {
                            let o = Obstacle::segment(p, p + Vec2::new(8.0, 3.0), 0.5).unwrap();
                            roadmap.replace_obstacle(i, o).unwrap();
                        }
                    }
                }
            }
            assert_eq!(roadmap.check_invariants(), None, "seed {seed} step {step}");
            // Components agree with a search.
            let ids: Vec<MilestoneId> = roadmap.milestones().collect();
            let (a, b) = (ids[step % ids.len()], ids[(step * 7 + 3) % ids.len()]);
            assert_eq!(
                roadmap.connected(a, b),
                roadmap.astar(a, b).unwrap().is_some()
            );
        }
    }
}

#[test]
fn ids_are_stable_across_removals() {
    let wall = Wall {
        holds: (0..10)
            .map(|i| Vec2::new(i as f32 * 3.0, (i % 2) as f32))
            .collect(),
        ..Default::default()
    };
    let mut roadmap = Roadmap::build(&wall, RoadmapParams::default()).unwrap();
    roadmap.remove_milestone(MilestoneId(2)).unwrap();
    roadmap.remove_milestone(MilestoneId(0)).unwrap();
    for i in [1, 3, 4, 5, 6, 7, 8, 9] {
        assert_eq!(
            roadmap.position(MilestoneId(i)),
            Some(wall.holds[i as usize])
        );
    }
    let (id, _) = roadmap.add_milestone(Vec2::new(0.0, 5.0)).unwrap();
    assert_eq!(id, MilestoneId(10), "ids are never reused");
    assert!(!roadmap.contains(MilestoneId(0)));
    assert_eq!(roadmap.check_invariants(), None);
}

#[test]
fn covered_holds_stay_and_reconnect_when_the_obstacle_goes() {
    let wall = Wall {
        holds: vec![Vec2::ZERO, Vec2::new(5.0, 0.0), Vec2::new(10.0, 0.0)],
        ..Default::default()
    };
    let mut roadmap = Roadmap::build(
        &wall,
        RoadmapParams {
            max_edge: 6.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(roadmap.connected(MilestoneId(0), MilestoneId(2)));
    let (index, changes) = roadmap
        .add_obstacle(Obstacle::circle(Vec2::new(5.0, 0.0), 1.0, 0.5).unwrap())
        .unwrap();
    assert_eq!(changes.milestones, vec![MilestoneId(1)]);
    assert!(roadmap.is_covered(MilestoneId(1)) && roadmap.contains(MilestoneId(1)));
    assert!(!roadmap.connected(MilestoneId(0), MilestoneId(2)));
    roadmap.remove_obstacle(index).unwrap();
    assert!(!roadmap.is_covered(MilestoneId(1)));
    assert!(roadmap.connected(MilestoneId(0), MilestoneId(2)));
}

#[cfg(feature = "serde")]
#[test]
fn roadmaps_serialize_and_load_back_identical() {
    let mut roadmap = random_roadmap(11, 500, 20, false);
    roadmap.remove_milestone(MilestoneId(3)).unwrap();
    roadmap
        .add_obstacle(Obstacle::circle(Vec2::ZERO, 10.0, 2.0).unwrap())
        .unwrap();
    let json = serde_json::to_string(&roadmap).unwrap();
    let loaded: Roadmap = serde_json::from_str(&json).unwrap();
    assert_eq!(loaded, roadmap);
    assert_eq!(serde_json::to_string(&loaded).unwrap(), json);
    assert_eq!(loaded.check_invariants(), None);
    // A loaded roadmap plans the same.
    let ids: Vec<MilestoneId> = roadmap.milestones().collect();
    let (a, b) = (ids[0], ids[ids.len() - 1]);
    assert_eq!(loaded.astar(a, b).unwrap(), roadmap.astar(a, b).unwrap());
    // A corrupted file is an error, not a panic.
    let broken = json.replacen("\"edges\":[[", "\"edges\":[[999999,", 1);
    assert!(serde_json::from_str::<Roadmap>(&broken).is_err());
}

#[test]
fn bad_input_gives_typed_errors() {
    let ok = RoadmapParams::default();
    let holds = vec![Vec2::ZERO, Vec2::new(1.0, 1.0)];
    let wall = |holds: Vec<Vec2>, obstacles: Vec<Obstacle>| Wall {
        holds,
        obstacles,
        sampling: None,
    };
    assert_eq!(
        Roadmap::build(&wall(vec![Vec2::new(f32::NAN, 0.0)], vec![]), ok)
            .unwrap_err()
            .to_string(),
        "hold (NaN, 0) is not finite"
    );
    assert_eq!(
        Roadmap::build(
            &wall(holds.clone(), vec![]),
            RoadmapParams {
                min_edge: 5.0,
                max_edge: 2.0,
                ..ok
            }
        )
        .unwrap_err(),
        PlannerError::EmptyEdgeRange { min: 5.0, max: 2.0 }
    );
    assert!(matches!(
        Roadmap::build(
            &wall(holds.clone(), vec![]),
            RoadmapParams {
                max_edge: f32::INFINITY,
                ..ok
            }
        ),
        Err(PlannerError::InvalidParameter {
            name: "max_edge",
            ..
        })
    ));
    assert_eq!(
        Obstacle::segment(Vec2::ZERO, Vec2::ONE, -1.0).unwrap_err(),
        PlannerError::NegativeMargin { margin: -1.0 }
    );
    assert_eq!(
        Obstacle::circle(Vec2::ZERO, 0.0, 1.0).unwrap_err(),
        PlannerError::InvalidRadius { radius: 0.0 }
    );
    let bad_literal = Obstacle {
        shape: planner::Shape::Circle {
            center: Vec2::ZERO,
            radius: 1.0,
        },
        margin: f32::NAN,
    };
    assert!(matches!(
        Roadmap::build(&wall(holds.clone(), vec![bad_literal]), ok),
        Err(PlannerError::NegativeMargin { .. })
    ));
    assert_eq!(
        Roadmap::build(&wall(vec![], vec![]), ok).unwrap_err(),
        PlannerError::EmptyWall
    );
    let boulder = Obstacle::circle(Vec2::new(1.0, 1.0), 1.0, 0.2).unwrap();
    assert_eq!(
        Roadmap::build(&wall(holds.clone(), vec![boulder]), ok).unwrap_err(),
        PlannerError::HoldInsideObstacle {
            hold: 1,
            point: Vec2::new(1.0, 1.0),
            obstacle: 0
        }
    );
    assert_eq!(
        Roadmap::build(&wall(vec![Vec2::ZERO, Vec2::ONE, Vec2::ZERO], vec![]), ok).unwrap_err(),
        PlannerError::DuplicateHold {
            hold: 2,
            point: Vec2::ZERO,
            existing: MilestoneId(0)
        }
    );
    let sampling = Sampling {
        count: 10,
        min: Vec2::splat(10.0),
        max: Vec2::splat(-10.0),
        min_spacing: 1.0,
        seed: 0,
    };
    assert!(matches!(
        Roadmap::build(
            &Wall {
                sampling: Some(sampling),
                ..wall(holds.clone(), vec![])
            },
            ok
        ),
        Err(PlannerError::InvalidParameter { name: "max", .. })
    ));

    let roadmap = Roadmap::build(
        &wall(
            holds,
            vec![Obstacle::circle(Vec2::new(10.0, 10.0), 2.0, 1.0).unwrap()],
        ),
        ok,
    )
    .unwrap();
    assert_eq!(
        roadmap
            .plan_points(Vec2::new(10.0, 10.5), Vec2::ZERO)
            .unwrap_err(),
        PlannerError::EndpointInsideObstacle {
            role: Role::Start,
            point: Vec2::new(10.0, 10.5),
            obstacle: 0
        }
    );
    assert!(matches!(
        roadmap.plan_points(Vec2::ZERO, Vec2::new(11.0, 10.0)),
        Err(PlannerError::EndpointInsideObstacle {
            role: Role::Goal,
            ..
        })
    ));
    assert!(matches!(
        roadmap.plan_points(Vec2::ZERO, Vec2::new(f32::NAN, 1.0)),
        Err(PlannerError::NonFinite { what: "goal", .. })
    ));
    let mut edited = roadmap.clone();
    assert!(matches!(
        edited.add_milestone(Vec2::new(10.0, 11.0)),
        Err(PlannerError::InsideObstacle { obstacle: 0, .. })
    ));
    assert_eq!(
        edited.remove_milestone(MilestoneId(7)).unwrap_err(),
        PlannerError::UnknownMilestone(MilestoneId(7))
    );
    assert!(matches!(
        edited.remove_obstacle(3),
        Err(PlannerError::UnknownObstacle { index: 3, count: 1 })
    ));
    assert!(matches!(
        edited.set_edge_cost(MilestoneId(0), MilestoneId(1), f32::NAN),
        Err(PlannerError::InvalidEdgeCost { .. })
    ));
    assert!(edited.set_cost_fn(|_, _| -1.0).is_err());
    assert_eq!(edited, roadmap, "failed edits leave the roadmap as it was");
}

#[test]
fn sampled_walls_respect_spacing() {
    let roadmap = Roadmap::build(&random_wall(4, 2000, 25), RoadmapParams::default()).unwrap();
    let positions: Vec<Vec2> = roadmap
        .milestones()
        .map(|m| roadmap.position(m).unwrap())
        .collect();
    for (i, a) in positions.iter().enumerate() {
        for b in &positions[i + 1..] {
            assert!(a.distance(*b) >= 1.0);
        }
    }
}

#[test]
fn a_hold_too_near_zero_for_the_triangulation_is_named() {
    let wall = Wall {
        holds: vec![Vec2::new(0.0, -5.0), Vec2::new(1e-44, 5.0)],
        ..Default::default()
    };
    let err = Roadmap::build(&wall, RoadmapParams::default()).unwrap_err();
    assert!(
        matches!(
            err,
            PlannerError::TinyCoordinate {
                what: "hold",
                index: 1,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().starts_with("hold 1 at ("), "{err}");
    // A milestone added later is refused the same way; the roadmap is untouched.
    let wall = Wall {
        holds: vec![Vec2::new(0.0, -5.0), Vec2::new(0.0, 5.0)],
        ..Default::default()
    };
    let mut roadmap = Roadmap::build(&wall, RoadmapParams::default()).unwrap();
    let err = roadmap.add_milestone(Vec2::new(3.0, 1e-44)).unwrap_err();
    assert!(matches!(
        err,
        PlannerError::TinyCoordinate {
            what: "milestone",
            index: 2,
            ..
        }
    ));
    assert_eq!(roadmap.milestone_count(), 2);
}

#[test]
fn more_milestones_than_a_roadmap_holds_is_an_error_not_a_panic() {
    for count in [usize::MAX, MAX_MILESTONES] {
        let wall = Wall {
            holds: vec![Vec2::ZERO],
            sampling: Some(Sampling {
                count,
                min: Vec2::splat(-10.0),
                max: Vec2::splat(10.0),
                min_spacing: 1.0,
                seed: 1,
            }),
            ..Default::default()
        };
        let err = Roadmap::build(&wall, RoadmapParams::default()).unwrap_err();
        assert!(
            matches!(
                err,
                PlannerError::TooManyMilestones {
                    max: MAX_MILESTONES,
                    ..
                }
            ),
            "{err:?}"
        );
    }
}

#[test]
fn holds_far_apart_get_their_edge() {
    // Squared in f32, an offset of 2e19 overflows to infinity and the edge was dropped.
    let wall = Wall {
        holds: vec![Vec2::ZERO, Vec2::new(2e19, 0.0)],
        ..Default::default()
    };
    let params = RoadmapParams {
        max_edge: 3e19,
        ..Default::default()
    };
    let roadmap = Roadmap::build(&wall, params).unwrap();
    assert!(roadmap.connected(MilestoneId(0), MilestoneId(1)));
    let path = roadmap
        .astar(MilestoneId(0), MilestoneId(1))
        .unwrap()
        .unwrap();
    assert!((path.cost / 2e19 - 1.0).abs() < 1e-6, "{}", path.cost);
}
