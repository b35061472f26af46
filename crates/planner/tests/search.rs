//! A* against Dijkstra, and D* Lite against A* from scratch.

mod common;

use common::{dijkstra, dijkstra_cut, path_cost, random_roadmap};
use glam::Vec2;
use planner::{DStarLite, MilestoneId, Obstacle};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

#[test]
fn astar_is_exactly_optimal() {
    for seed in 0..12 {
        let roadmap = random_roadmap(seed, 600, 30, seed % 2 == 1);
        let ids: Vec<MilestoneId> = roadmap.milestones().collect();
        let mut rng = Pcg64::seed_from_u64(seed + 1000);
        for _ in 0..40 {
            let a = ids[rng.random_range(0..ids.len())];
            let b = ids[rng.random_range(0..ids.len())];
            let expected = dijkstra(&roadmap, a, b, &|_| false);
            let got = roadmap.astar(a, b).unwrap();
            match (expected, got) {
                (None, None) => assert!(!roadmap.connected(a, b)),
                (Some(cost), Some(path)) => {
                    assert!(
                        close(cost, path.cost),
                        "seed {seed}: A* {} vs Dijkstra {cost}",
                        path.cost
                    );
                    assert!(close(path_cost(&roadmap, &path.milestones), path.cost));
                    assert_eq!(path.milestones.first(), Some(&a));
                    assert_eq!(path.milestones.last(), Some(&b));
                }
                (e, g) => panic!("seed {seed}: Dijkstra {e:?} but A* {g:?}"),
            }
        }
    }
}

#[test]
fn astar_is_exact_with_custom_costs() {
    let mut roadmap = random_roadmap(3, 400, 10, false);
    // Climbing up costs three times its length, going down half: the heuristic must scale.
    roadmap
        .set_cost_fn(|a, b| a.distance(b) * if b.y > a.y { 3.0 } else { 0.5 })
        .unwrap();
    let ids: Vec<MilestoneId> = roadmap.milestones().collect();
    let mut rng = Pcg64::seed_from_u64(9);
    for _ in 0..60 {
        let a = ids[rng.random_range(0..ids.len())];
        let b = ids[rng.random_range(0..ids.len())];
        let expected = dijkstra(&roadmap, a, b, &|_| false);
        let got = roadmap.astar(a, b).unwrap().map(|p| p.cost);
        match (expected, got) {
            (Some(x), Some(y)) => assert!(close(x, y), "{x} vs {y}"),
            (x, y) => assert_eq!(x, y),
        }
    }
}

/// Follows the D* Lite path, blocking a hold ahead every few moves and editing the wall
/// now and then (obstacles and holds added, holds removed and moved); after every change the repaired path must cost what A* from scratch
/// finds on the changed roadmap with the same holds blocked.
#[test]
fn dstar_lite_matches_astar_after_moves_blocks_and_edits() {
    for seed in 0..10 {
        let mut roadmap = random_roadmap(100 + seed, 500, 20, seed % 3 == 0);
        let ids: Vec<MilestoneId> = roadmap.milestones().collect();
        let mut rng = Pcg64::seed_from_u64(seed);
        // A far pair in one component.
        let (start, goal) = loop {
            let a = ids[rng.random_range(0..ids.len())];
            let b = ids[rng.random_range(0..ids.len())];
            let (pa, pb) = (roadmap.position(a).unwrap(), roadmap.position(b).unwrap());
            if roadmap.connected(a, b) && pa.distance(pb) > 100.0 {
                break (a, b);
            }
        };
        let mut planner = DStarLite::new(&roadmap, start, goal).unwrap();
        let mut blocked: Vec<MilestoneId> = Vec::new();
        let mut at = start;
        let mut checks = 0;
        for step in 0..60 {
            let reference = roadmap
                .astar_avoiding(at, goal, |m| blocked.contains(&m))
                .unwrap();
            let path = planner.path(&roadmap);
            match (&reference, &path) {
                (Some(r), Some(p)) => {
                    assert!(
                        close(r.cost, p.cost),
                        "seed {seed} step {step}: D* {} vs A* {}",
                        p.cost,
                        r.cost
                    );
                    assert!(close(path_cost(&roadmap, &p.milestones), p.cost));
                    assert!(
                        p.milestones
                            .iter()
                            .skip(1)
                            .all(|m| !blocked.contains(m) || *m == goal)
                    );
                }
                (None, None) => break,
                _ => panic!("seed {seed} step {step}: A* {reference:?} vs D* {path:?}"),
            }
            checks += 1;
            let p = path.unwrap();
            if p.milestones.len() < 3 {
                break;
            }
            match step % 5 {
                // Slip: the next hold is bad.
                4 => {
                    let bad = p.milestones[1];
                    if bad != goal {
                        blocked.push(bad);
                        planner.block(&roadmap, bad).unwrap();
                    }
                }
                // Wall edit: an obstacle across the path ahead, or a new hold near it.
                2 if step % 10 == 2 => {
                    let (a, b) = (
                        roadmap.position(p.milestones[1]).unwrap(),
                        roadmap.position(p.milestones[2]).unwrap(),
                    );
                    let mid = (a + b) * 0.5;
                    let obstacle = Obstacle::segment(
                        mid + (b - a).perp() * 0.3,
                        mid - (b - a).perp() * 0.3,
                        0.1,
                    )
                    .unwrap();
                    let protected = [at, goal].map(|m| roadmap.position(m).unwrap());
                    if protected.iter().all(|&q| !obstacle.contains(q)) {
                        let (_, changes) = roadmap.add_obstacle(obstacle).unwrap();
                        planner.apply(&roadmap, &changes).unwrap();
                    }
                }
                2 => {
                    let a = roadmap.position(p.milestones[1]).unwrap();
                    let q = a + Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
                    if let Ok((_, changes)) = roadmap.add_milestone(q) {
                        planner.apply(&roadmap, &changes).unwrap();
                    }
                }
                // Wall edit: the hold two moves ahead is taken off the wall, or moved.
                1 if p.milestones[2] != goal => {
                    let ahead = p.milestones[2];
                    let changes = if step % 10 == 1 {
                        roadmap.remove_milestone(ahead).unwrap()
                    } else {
                        let q = roadmap.position(ahead).unwrap()
                            + Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
                        match roadmap.move_milestone(ahead, q) {
                            Ok(changes) => changes,
                            Err(_) => continue,
                        }
                    };
                    planner.apply(&roadmap, &changes).unwrap();
                }
                // A fall: jump to a random milestone nearby, off the path.
                3 if step % 15 == 3 => {
                    let here = roadmap.position(at).unwrap();
                    if let Some(m) = roadmap.nearest(here - Vec2::new(0.0, 12.0))
                        && !blocked.contains(&m)
                    {
                        at = m;
                        planner.move_to(&roadmap, at).unwrap();
                    }
                }
                // Climb one move.
                _ => {
                    at = p.milestones[1];
                    planner.move_to(&roadmap, at).unwrap();
                }
            }
        }
        assert!(checks > 5, "seed {seed}: only {checks} checks");
    }
}

/// Long jumps (the climber is carried anywhere on the wall, so `k_m` grows by a lot and
/// many queued keys go stale at once) between blockings on the path ahead, blockings
/// anywhere (often of milestones the search never reached), and unblockings: every
/// repaired path must cost what Dijkstra finds.
#[test]
fn dstar_lite_matches_dijkstra_after_jumps_blocks_and_unblocks() {
    let mut checks = 0;
    for seed in 0..12 {
        let roadmap = random_roadmap(200 + seed, 500, 20, seed % 2 == 0);
        let ids: Vec<MilestoneId> = roadmap.milestones().collect();
        let mut rng = Pcg64::seed_from_u64(seed + 50);
        let pick = |rng: &mut Pcg64| ids[rng.random_range(0..ids.len())];
        let goal = pick(&mut rng);
        let mut at = loop {
            let a = pick(&mut rng);
            if a != goal && roadmap.connected(a, goal) {
                break a;
            }
        };
        let mut planner = DStarLite::new(&roadmap, at, goal).unwrap();
        let mut blocked: Vec<MilestoneId> = Vec::new();
        for step in 0..80 {
            match rng.random_range(0..5) {
                0 => {
                    let to = pick(&mut rng);
                    if to != goal && !blocked.contains(&to) {
                        at = to;
                        planner.move_to(&roadmap, at).unwrap();
                    }
                }
                1 if !blocked.is_empty() => {
                    let m = blocked.swap_remove(rng.random_range(0..blocked.len()));
                    planner.unblock(&roadmap, m).unwrap();
                }
                2 => {
                    let m = pick(&mut rng);
                    if m != at && m != goal && !blocked.contains(&m) {
                        blocked.push(m);
                        planner.block(&roadmap, m).unwrap();
                    }
                }
                _ => {
                    if let Some(p) = planner.path(&roadmap)
                        && p.milestones.len() > 2
                    {
                        let m = p.milestones[rng.random_range(1..p.milestones.len() - 1)];
                        blocked.push(m);
                        planner.block(&roadmap, m).unwrap();
                    }
                }
            }
            let reference = dijkstra(&roadmap, at, goal, &|m| blocked.contains(&m));
            let path = planner.path(&roadmap);
            match (reference, &path) {
                (Some(r), Some(p)) => {
                    assert!(
                        close(r, p.cost),
                        "seed {seed} step {step}: D* {} vs Dijkstra {r}",
                        p.cost
                    );
                    checks += 1;
                }
                (None, None) => {}
                (r, p) => panic!("seed {seed} step {step}: Dijkstra {r:?} vs D* {p:?}"),
            }
        }
    }
    assert!(checks > 500, "only {checks} checks");
}

/// The wall editor moves the hold the climber is on: every queued key's heuristic changes,
/// and the repaired path must still cost what Dijkstra finds.
#[test]
fn dstar_lite_follows_edits_of_the_climbers_own_hold() {
    let mut checks = 0;
    for seed in 0..8 {
        let mut roadmap = random_roadmap(300 + seed, 400, 10, false);
        let ids: Vec<MilestoneId> = roadmap.milestones().collect();
        let mut rng = Pcg64::seed_from_u64(seed);
        let (start, goal) = (ids[0], ids[ids.len() - 1]);
        if !roadmap.connected(start, goal) {
            continue;
        }
        let mut planner = DStarLite::new(&roadmap, start, goal).unwrap();
        for _ in 0..15 {
            let to = roadmap.position(start).unwrap()
                + Vec2::new(rng.random_range(-15.0..15.0), rng.random_range(-15.0..15.0));
            let Ok(changes) = roadmap.move_milestone(start, to) else {
                continue;
            };
            planner.apply(&roadmap, &changes).unwrap();
            let reference = dijkstra(&roadmap, start, goal, &|_| false);
            let got = planner.path(&roadmap).map(|p| p.cost);
            match (reference, got) {
                (Some(r), Some(g)) => {
                    assert!(close(r, g), "seed {seed}: D* {g} vs Dijkstra {r}");
                    checks += 1;
                }
                (r, g) => assert_eq!(r, g, "seed {seed}"),
            }
        }
    }
    assert!(checks > 40, "only {checks} checks");
}

#[test]
fn no_route_is_none_without_search_and_unknown_ids_are_errors() {
    use planner::{PlannerError, Roadmap, RoadmapParams, Wall};
    let wall = Wall {
        holds: vec![Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::new(50.0, 0.0)],
        ..Default::default()
    };
    let roadmap = Roadmap::build(
        &wall,
        RoadmapParams {
            max_edge: 5.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!roadmap.connected(MilestoneId(0), MilestoneId(2)));
    assert_eq!(roadmap.astar(MilestoneId(0), MilestoneId(2)).unwrap(), None);
    assert_eq!(
        roadmap.astar(MilestoneId(0), MilestoneId(9)).unwrap_err(),
        PlannerError::UnknownMilestone(MilestoneId(9))
    );
    let planner = DStarLite::new(&roadmap, MilestoneId(0), MilestoneId(2)).unwrap();
    assert_eq!(planner.path(&roadmap), None);
}

#[test]
fn free_points_attach_without_leaking_into_the_roadmap() {
    let roadmap = random_roadmap(5, 300, 5, false);
    let before = roadmap.clone();
    for i in 0..20 {
        let s = Vec2::new(-80.0 + i as f32, -85.0);
        let g = Vec2::new(80.0 - i as f32, 85.0);
        let Ok(route) = roadmap.plan_points(s, g) else {
            continue;
        };
        if let Some(route) = route {
            assert!(route.cost >= f64::from(s.distance(g)) * (1.0 - 1e-6));
            assert!(!route.milestones.is_empty());
        }
    }
    assert_eq!(roadmap, before);
    assert_eq!(roadmap.milestone_count(), before.milestone_count());
}

/// A climber's body finds moves it cannot make: edges blocked and unblocked (on the path
/// ahead, anywhere, next to blocked milestones), mixed with moves and milestone blocks.
/// Every repaired path must cost what Dijkstra finds without those edges.
#[test]
fn dstar_lite_matches_dijkstra_after_edge_blocks() {
    let mut checks = 0;
    for seed in 0..12 {
        let roadmap = random_roadmap(400 + seed, 400, 15, seed % 2 == 1);
        let ids: Vec<MilestoneId> = roadmap.milestones().collect();
        let mut rng = Pcg64::seed_from_u64(seed + 90);
        let pick = |rng: &mut Pcg64| ids[rng.random_range(0..ids.len())];
        let goal = pick(&mut rng);
        let mut at = loop {
            let a = pick(&mut rng);
            if a != goal && roadmap.connected(a, goal) {
                break a;
            }
        };
        let mut planner = DStarLite::new(&roadmap, at, goal).unwrap();
        let mut blocked: Vec<MilestoneId> = Vec::new();
        let mut cut: Vec<(MilestoneId, MilestoneId)> = Vec::new();
        for step in 0..120 {
            match rng.random_range(0..7) {
                0 => {
                    let to = pick(&mut rng);
                    if to != goal && !blocked.contains(&to) {
                        at = to;
                        planner.move_to(&roadmap, at).unwrap();
                    }
                }
                1 if !cut.is_empty() => {
                    let (a, b) = cut.swap_remove(rng.random_range(0..cut.len()));
                    planner.unblock_edge(&roadmap, a, b).unwrap();
                    assert!(!planner.is_edge_blocked(a, b));
                }
                2 => {
                    let m = pick(&mut rng);
                    if m != at && m != goal && !blocked.contains(&m) {
                        blocked.push(m);
                        planner.block(&roadmap, m).unwrap();
                    }
                }
                3 => {
                    // Any edge of any milestone, in either order.
                    let m = pick(&mut rng);
                    let n = roadmap.neighbors(m);
                    if !n.is_empty() {
                        let to = n[rng.random_range(0..n.len())].to;
                        let e = if rng.random_bool(0.5) {
                            (m, to)
                        } else {
                            (to, m)
                        };
                        if !cut.iter().any(|&(a, b)| (a, b) == e || (b, a) == e) {
                            cut.push(e);
                        }
                        planner.block_edge(&roadmap, e.0, e.1).unwrap();
                    }
                }
                _ => {
                    // The next hop, or one further along the path.
                    if let Some(p) = planner.path(&roadmap)
                        && p.milestones.len() > 1
                    {
                        let k = rng.random_range(0..p.milestones.len() - 1);
                        let e = (p.milestones[k], p.milestones[k + 1]);
                        if !cut.iter().any(|&(a, b)| (a, b) == e || (b, a) == e) {
                            cut.push(e);
                        }
                        planner.block_edge(&roadmap, e.0, e.1).unwrap();
                    }
                }
            }
            let is_cut = |a: MilestoneId, b: MilestoneId| {
                cut.iter()
                    .any(|&(x, y)| (x, y) == (a, b) || (y, x) == (a, b))
            };
            let reference = dijkstra_cut(&roadmap, at, goal, &|m| blocked.contains(&m), &is_cut);
            let path = planner.path(&roadmap);
            match (reference, &path) {
                (Some(r), Some(p)) => {
                    assert!(
                        close(r, p.cost),
                        "seed {seed} step {step}: D* {} vs Dijkstra {r}",
                        p.cost
                    );
                    assert!(
                        p.milestones.windows(2).all(|w| !is_cut(w[0], w[1])),
                        "seed {seed} step {step}: the path takes a blocked edge"
                    );
                    checks += 1;
                }
                (None, None) => {}
                (r, p) => panic!("seed {seed} step {step}: Dijkstra {r:?} vs D* {p:?}"),
            }
        }
    }
    assert!(checks > 600, "only {checks} checks");
}

#[test]
fn a_dstar_lite_planner_answers_only_to_its_own_roadmap() {
    let line = |n: usize| planner::Wall {
        holds: (0..n).map(|i| Vec2::new(0.0, 10.0 * i as f32)).collect(),
        ..Default::default()
    };
    let params = planner::RoadmapParams {
        max_edge: 12.0,
        ..Default::default()
    };
    let big = planner::Roadmap::build(&line(20), params).unwrap();
    let small = planner::Roadmap::build(&line(3), params).unwrap();
    let mut planner = DStarLite::new(&big, MilestoneId(0), MilestoneId(19)).unwrap();
    // Another roadmap: every call says so (or finds no path) instead of indexing out of
    // bounds.
    assert!(planner.path(&small).is_none());
    assert!(planner.next_milestone(&small).is_none());
    for err in [
        planner.move_to(&small, MilestoneId(1)).unwrap_err(),
        planner.block(&small, MilestoneId(1)).unwrap_err(),
        planner.unblock(&small, MilestoneId(1)).unwrap_err(),
        planner
            .block_edge(&small, MilestoneId(0), MilestoneId(1))
            .unwrap_err(),
        planner
            .unblock_edge(&small, MilestoneId(0), MilestoneId(1))
            .unwrap_err(),
        planner
            .apply(&small, &planner::Changes::default())
            .unwrap_err(),
    ] {
        assert!(
            matches!(err, planner::PlannerError::ForeignRoadmap { .. }),
            "{err:?}"
        );
    }
    // A clone (and an edit of it) is the same roadmap's lineage: the planner goes on.
    let mut edited = big.clone();
    let (_, changes) = edited.add_milestone(Vec2::new(5.0, 5.0)).unwrap();
    planner.apply(&edited, &changes).unwrap();
    assert_eq!(
        planner.path(&edited).unwrap().milestones.last(),
        Some(&MilestoneId(19))
    );
}

#[test]
fn astar_avoiding_and_dstar_lite_agree_on_a_blocked_start_or_goal() {
    let wall = planner::Wall {
        holds: (0..5).map(|i| Vec2::new(0.0, 10.0 * i as f32)).collect(),
        ..Default::default()
    };
    let roadmap = planner::Roadmap::build(
        &wall,
        planner::RoadmapParams {
            max_edge: 12.0,
            ..Default::default()
        },
    )
    .unwrap();
    let (start, goal) = (MilestoneId(0), MilestoneId(4));
    for blocked in [start, goal, MilestoneId(2)] {
        let astar = roadmap
            .astar_avoiding(start, goal, |m| m == blocked)
            .unwrap();
        let mut dstar = DStarLite::new(&roadmap, start, goal).unwrap();
        dstar.block(&roadmap, blocked).unwrap();
        assert!(astar.is_none(), "A* found a way past blocked {blocked:?}");
        assert!(
            dstar.path(&roadmap).is_none(),
            "D* Lite found a way past {blocked:?}"
        );
    }
    // Nothing blocked: both find the line.
    let astar = roadmap
        .astar_avoiding(start, goal, |_| false)
        .unwrap()
        .unwrap();
    let dstar = DStarLite::new(&roadmap, start, goal).unwrap();
    assert_eq!(dstar.path(&roadmap).unwrap().milestones, astar.milestones);
}
