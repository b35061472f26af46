//! Seeded random walls shared by the planner's tests.

#![allow(dead_code)]

use std::collections::BinaryHeap;

use glam::Vec2;
use planner::{MilestoneId, Obstacle, Roadmap, RoadmapParams, Sampling, Wall};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// A random wall of `count` sampled milestones and a few obstacles.
pub fn random_wall(seed: u64, count: usize, obstacles: usize) -> Wall {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut list = Vec::new();
    for i in 0..obstacles {
        let c = Vec2::new(rng.random_range(-90.0..90.0), rng.random_range(-90.0..90.0));
        list.push(if i % 3 == 2 {
            Obstacle::circle(c, rng.random_range(2.0..8.0), rng.random_range(0.0..2.0))
                .expect("valid")
        } else {
            let d = Vec2::new(rng.random_range(-15.0..15.0), rng.random_range(-15.0..15.0));
            Obstacle::segment(c, c + d, rng.random_range(0.0..2.0)).expect("valid")
        });
    }
    Wall {
        holds: Vec::new(),
        obstacles: list,
        sampling: Some(Sampling {
            count,
            min: Vec2::splat(-100.0),
            max: Vec2::splat(100.0),
            min_spacing: 1.0,
            seed,
        }),
    }
}

pub fn random_roadmap(seed: u64, count: usize, obstacles: usize, extra_edges: bool) -> Roadmap {
    let params = RoadmapParams {
        min_edge: 1.0,
        max_edge: 20.0,
        extra_edges,
    };
    Roadmap::build(&random_wall(seed, count, obstacles), params).expect("valid wall")
}

/// Plain Dijkstra over the roadmap, avoiding `blocked` (except start and goal): an
/// independent answer for the shortest path cost.
pub fn dijkstra(
    roadmap: &Roadmap,
    start: MilestoneId,
    goal: MilestoneId,
    blocked: &dyn Fn(MilestoneId) -> bool,
) -> Option<f64> {
    dijkstra_cut(roadmap, start, goal, blocked, &|_, _| false)
}

/// As [`dijkstra`], also avoiding the edges for which `cut` is true.
pub fn dijkstra_cut(
    roadmap: &Roadmap,
    start: MilestoneId,
    goal: MilestoneId,
    blocked: &dyn Fn(MilestoneId) -> bool,
    cut: &dyn Fn(MilestoneId, MilestoneId) -> bool,
) -> Option<f64> {
    #[derive(PartialEq)]
    struct E(f64, u32);
    impl Eq for E {}
    impl Ord for E {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0)
        }
    }
    impl PartialOrd for E {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    let mut dist = vec![f64::INFINITY; roadmap.id_bound()];
    let mut heap = BinaryHeap::new();
    dist[start.index()] = 0.0;
    heap.push(E(0.0, start.0));
    while let Some(E(d, u)) = heap.pop() {
        if d > dist[u as usize] {
            continue;
        }
        if u == goal.0 {
            return Some(d);
        }
        for e in roadmap.neighbors(MilestoneId(u)) {
            if (e.to != goal && blocked(e.to)) || cut(MilestoneId(u), e.to) {
                continue;
            }
            let nd = d + f64::from(e.cost);
            if nd < dist[e.to.index()] {
                dist[e.to.index()] = nd;
                heap.push(E(nd, e.to.0));
            }
        }
    }
    None
}

pub fn path_cost(roadmap: &Roadmap, milestones: &[MilestoneId]) -> f64 {
    milestones
        .windows(2)
        .map(|w| f64::from(roadmap.edge_cost(w[0], w[1]).expect("path follows edges")))
        .sum()
}
