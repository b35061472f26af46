//! Each solver on seeded random 2-, 3-, 4- and 10-link chains.
//!
//! Groups:
//! - `ik_solve/<solver>/<links>`: one full solve (default parameters) from a random pose
//!   to a random reachable target, a different chain each iteration (a fixed, seeded set
//!   of 256 cycled through);
//! - `ik_iteration/<solver>/<links>`: exactly 10 iterations of the solver (tolerance too
//!   small to stop early, no restarts), reported per iteration.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec2;
use ik::{Chain, SolveParams, Solver};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

struct Case {
    chain: Chain,
    target: Vec2,
}

fn cases(links: usize, count: usize, seed: u64) -> Vec<Case> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let lengths: Vec<f32> = (0..links).map(|_| rng.random_range(0.5..2.0)).collect();
            let goal: Vec<f32> = (0..links).map(|_| rng.random_range(-3.0..3.0)).collect();
            let start: Vec<f32> = (0..links).map(|_| rng.random_range(-3.0..3.0)).collect();
            let target = Chain::new(Vec2::ZERO, &lengths, &goal)
                .expect("valid chain")
                .end_effector();
            Case {
                chain: Chain::new(Vec2::ZERO, &lengths, &start).expect("valid chain"),
                target,
            }
        })
        .collect()
}

fn bench_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik_solve");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    for links in [2, 3, 4, 10] {
        let set = cases(links, 256, 7 + links as u64);
        for solver in Solver::ALL.into_iter().filter(|s| s.fits(links)) {
            let params = SolveParams::default();
            group.bench_with_input(BenchmarkId::new(solver.id(), links), &set, |b, set| {
                let mut i = 0;
                b.iter(|| {
                    let case = &set[i % set.len()];
                    i += 1;
                    let mut chain = case.chain.clone();
                    black_box(
                        solver
                            .solve(&mut chain, black_box(case.target), &params)
                            .expect("valid input"),
                    )
                });
            });
        }
    }
    group.finish();
}

fn bench_iteration(c: &mut Criterion) {
    const ITERATIONS: u32 = 10;
    let mut group = c.benchmark_group("ik_iteration");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    let params = SolveParams {
        max_iterations: ITERATIONS,
        tolerance: f32::MIN_POSITIVE,
        max_restarts: 0,
        stall_window: u32::MAX,
        ..SolveParams::default()
    };
    group.throughput(Throughput::Elements(u64::from(ITERATIONS)));
    for links in [2, 3, 4, 10] {
        let set = cases(links, 256, 100 + links as u64);
        for solver in Solver::ALL.into_iter().filter(|s| s.is_iterative()) {
            group.bench_with_input(BenchmarkId::new(solver.id(), links), &set, |b, set| {
                let mut i = 0;
                b.iter(|| {
                    let case = &set[i % set.len()];
                    i += 1;
                    let mut chain = case.chain.clone();
                    black_box(
                        solver
                            .solve(&mut chain, black_box(case.target), &params)
                            .expect("valid input"),
                    )
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_solve, bench_iteration);
criterion_main!(benches);
