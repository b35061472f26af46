//! The planner on seeded walls of 10,000 and 100,000 milestones with 450 obstacles
//! (300 segments, 150 circles), baselines in the same run.
//!
//! - `roadmap_build/delaunay/<n>`: `Roadmap::build`, sampling included;
//! - `roadmap_build/all_pairs/10000`: the original's build on the same milestones: every
//!   pair tested against the length range, then against every obstacle (no broad phase).
//!   Sampling is excluded here, which only flatters the baseline;
//! - `search/astar_corner_to_corner/<n>`;
//! - `search/dstar_repair/<n>` vs `search/astar_replan/<n>`: after the milestone three moves
//!   ahead on the path is blocked, repair with D* Lite and take the next hop (what a
//!   climber does) vs A* from scratch; `search/dstar_repair_full_path/<n>` reads the whole
//!   repaired path as well. The planner is cloned just before each repair, so that it is
//!   in cache as the climber's own planner is after its last move (A* likewise reuses
//!   warm memory from one run to the next);
//! - `search/dstar_repair_cold/<n>`: the same repair on a planner that has dropped out of
//!   the caches (hundreds of clones are made before the timed repairs, as happens when
//!   thousands of climbers each keep a planner): what cache misses add.
//! - `climb/dstar_lite/<n>` vs `climb/astar/<n>`: a whole climb corner to corner, one move
//!   at a time, with the next hold slippery every fifth move: all the replanning, D* Lite
//!   against A* from scratch after each slip.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::Vec2;
use planner::{DStarLite, MilestoneId, Obstacle, Roadmap, RoadmapParams, Sampling, Wall};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

fn wall(count: usize) -> Wall {
    let mut rng = Pcg64::seed_from_u64(2024);
    let half = if count > 20_000 { 316.0 } else { 100.0 };
    let mut obstacles = Vec::new();
    for i in 0..450 {
        let c = Vec2::new(rng.random_range(-half..half), rng.random_range(-half..half));
        obstacles.push(if i < 300 {
            let d = Vec2::from_angle(rng.random_range(0.0..std::f32::consts::TAU))
                * rng.random_range(3.0..10.0);
            Obstacle::segment(c, c + d, rng.random_range(0.5..1.5)).expect("valid")
        } else {
            Obstacle::circle(c, rng.random_range(1.0..3.0), rng.random_range(0.5..1.5))
                .expect("valid")
        });
    }
    // The two corners stay clear so that the climb has a start and a finish.
    obstacles.retain(|o| {
        o.distance_to_point(Vec2::splat(-half)) > 20.0
            && o.distance_to_point(Vec2::splat(half)) > 20.0
    });
    Wall {
        holds: vec![Vec2::splat(-half + 1.0), Vec2::splat(half - 1.0)],
        obstacles,
        sampling: Some(Sampling {
            count,
            min: Vec2::splat(-half),
            max: Vec2::splat(half),
            min_spacing: 0.5,
            seed: 7,
        }),
    }
}

const PARAMS: RoadmapParams = RoadmapParams {
    min_edge: 0.5,
    max_edge: 8.0,
    extra_edges: false,
};

/// The original's O(n²) edge pass.
fn all_pairs(positions: &[Vec2], obstacles: &[Obstacle], params: RoadmapParams) -> Vec<(u32, u32)> {
    let mut edges = Vec::new();
    for (i, &a) in positions.iter().enumerate() {
        for (j, &b) in positions.iter().enumerate().skip(i + 1) {
            let d = a.distance(b);
            if d >= params.min_edge
                && d <= params.max_edge
                && !obstacles.iter().any(|o| o.blocks(a, b))
            {
                edges.push((i as u32, j as u32));
            }
        }
    }
    edges
}

fn bench_build(c: &mut Criterion) {
    let mut group = c.benchmark_group("roadmap_build");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for n in [10_000, 100_000] {
        let w = wall(n);
        group.bench_with_input(BenchmarkId::new("delaunay", n), &w, |b, w| {
            b.iter(|| black_box(Roadmap::build(w, PARAMS).expect("valid")));
        });
        if n == 10_000 {
            let roadmap = Roadmap::build(&w, PARAMS).expect("valid");
            let positions: Vec<Vec2> = roadmap
                .milestones()
                .map(|m| roadmap.position(m).expect("live"))
                .collect();
            group.bench_with_input(BenchmarkId::new("all_pairs", n), &positions, |b, p| {
                b.iter(|| black_box(all_pairs(p, &w.obstacles, PARAMS)));
            });
        }
    }
    group.finish();
}

fn bench_search(c: &mut Criterion) {
    let mut group = c.benchmark_group("search");
    for n in [10_000, 100_000] {
        let roadmap = Roadmap::build(&wall(n), PARAMS).expect("valid");
        let (start, goal) = (MilestoneId(0), MilestoneId(1));
        let path = roadmap
            .astar(start, goal)
            .expect("known ids")
            .expect("corners are connected");
        group.bench_with_input(
            BenchmarkId::new("astar_corner_to_corner", n),
            &roadmap,
            |b, r| {
                b.iter(|| black_box(r.astar(start, goal).expect("known ids")));
            },
        );
        let planned = DStarLite::new(&roadmap, start, goal).expect("known ids");
        let blocked = path.milestones[3];
        // What a climber does after a slip: repair, then take the next hop.
        for (name, size) in [
            ("dstar_repair", BatchSize::PerIteration),
            ("dstar_repair_cold", BatchSize::LargeInput),
        ] {
            group.bench_with_input(BenchmarkId::new(name, n), &roadmap, |b, r| {
                b.iter_batched_ref(
                    || planned.clone(),
                    |p| {
                        p.block(r, blocked).expect("known id");
                        black_box(p.next_milestone(r))
                    },
                    size,
                );
            });
        }
        // The same, reading the whole repaired path.
        group.bench_with_input(
            BenchmarkId::new("dstar_repair_full_path", n),
            &roadmap,
            |b, r| {
                b.iter_batched_ref(
                    || planned.clone(),
                    |p| {
                        p.block(r, blocked).expect("known id");
                        black_box(p.path(r))
                    },
                    BatchSize::PerIteration,
                );
            },
        );
        group.bench_with_input(BenchmarkId::new("astar_replan", n), &roadmap, |b, r| {
            b.iter(|| {
                black_box(
                    r.astar_avoiding(start, goal, |m| m == blocked)
                        .expect("known ids"),
                )
            });
        });
    }
    group.finish();
}

/// Climbs from `start` to `goal`; every fifth move the next hold is slippery. Returns the
/// number of moves made.
fn climb(roadmap: &Roadmap, start: MilestoneId, goal: MilestoneId, incremental: bool) -> usize {
    let mut blocked: Vec<MilestoneId> = Vec::new();
    let mut planner = incremental.then(|| DStarLite::new(roadmap, start, goal).expect("known ids"));
    let mut path = roadmap
        .astar(start, goal)
        .expect("known ids")
        .expect("connected")
        .milestones;
    let mut at = start;
    let mut moves = 0;
    let mut next = 1;
    while at != goal && moves < 10_000 {
        moves += 1;
        let hold = path[next];
        if moves % 5 == 0 && hold != goal {
            blocked.push(hold);
            path = if let Some(p) = planner.as_mut() {
                p.block(roadmap, hold).expect("known id");
                p.path(roadmap).expect("a detour").milestones
            } else {
                roadmap
                    .astar_avoiding(at, goal, |m| blocked.contains(&m))
                    .expect("known ids")
                    .expect("a detour")
                    .milestones
            };
            next = 1;
            continue;
        }
        at = hold;
        next += 1;
        if let Some(p) = planner.as_mut() {
            p.move_to(roadmap, at).expect("known id");
        }
    }
    moves
}

fn bench_climb(c: &mut Criterion) {
    let mut group = c.benchmark_group("climb");
    group.sample_size(10);
    for n in [10_000, 100_000] {
        let roadmap = Roadmap::build(&wall(n), PARAMS).expect("valid");
        for (name, incremental) in [("dstar_lite", true), ("astar", false)] {
            group.bench_with_input(BenchmarkId::new(name, n), &roadmap, |b, r| {
                b.iter(|| black_box(climb(r, MilestoneId(0), MilestoneId(1), incremental)));
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_build, bench_search, bench_climb);
criterion_main!(benches);
