//! Batched IK against one chain at a time, on the same seeded 3-link chains.
//!
//! Groups:
//! - `ik_batch/<solver>/<layout>/<chains>`: exactly 10 plain iterations of `solver` on every
//!   chain. `scalar` is [`Solver::iterate`] one chain after another; `soa` is
//!   [`ChainBatch::iterate`] on one thread; `soa_parallel` is [`ChainBatch::iterate_parallel`]
//!   on every core. `k_crate/1000` is the `k` crate's Jacobian solver on the same 1,000
//!   chains and targets (10 tries each), an outside baseline.
//! - `ik_batch_driver/<solver>/<layout>/10000`: the full driver instead ([`Solver::solve`]
//!   and [`ChainBatch::solve`], at most 10 iterations, no early stop, no restarts): what the
//!   convergence tests, best-pose tracking and line searches cost.
//! - `ik_frame/<solver>/10000_agents_x100`: 40,000 limbs (10,000 four-limb agents), 100 plain
//!   iterations each, one thread: one frame's IK.
//! - `ik_two_link/<layout>/<chains>`: the closed form on 2-link chains: `scalar` is
//!   [`Solver::ClosedForm`] one chain at a time, `soa` and `soa_parallel` the positions-only
//!   [`TwoLinkBatch`] (no limits), `soa_out_of_reach` the same with every target beyond
//!   the limb's reach, and `chain_batch` [`ChainBatch::solve`] with the closed form (limits,
//!   elbow choice, reports).
//! - `ik_posture/<solver>/<run>/<plain|posture>`: the same 10,000 chains without and with a
//!   [`ik::Posture`] (its comfortable branch and 8 settle steps): 10 plain iterations
//!   batched (`iterate_soa`), the whole driver batched (`solve_soa`) and one chain at a
//!   time (`solve_scalar`); throughput in chains.
//!
//! Throughput is in limb-iterations (chains × iterations), so criterion's "elem/s" reads
//! as the inverse of the time per limb-iteration. Each solve starts from the same poses:
//! the copy of the start state is made outside the timed part.

use std::hint::black_box;
use std::time::Duration;

use criterion::{
    BatchSize, Bencher, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main,
};
use glam::Vec2;
use ik::batch::{ChainBatch, TwoLinkBatch};
use ik::{Chain, JointLimit, SolveParams, Solver};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

const ITERATIONS: u32 = 10;
const SIZES: [usize; 3] = [1_000, 10_000, 100_000];

/// The driver's parameters for exactly 10 iterations: a tolerance too small to stop early,
/// no restarts, no stall test.
fn driver_params() -> SolveParams {
    SolveParams {
        max_iterations: ITERATIONS,
        tolerance: f32::MIN_POSITIVE,
        max_restarts: 0,
        stall_window: u32::MAX,
        ..SolveParams::default()
    }
}

/// Seeded chains with their own lengths, bases, poses and limits (an elbow-like limit on
/// every joint after the first), and reachable targets.
fn cases(links: usize, count: usize, seed: u64) -> Vec<(Chain, Vec2)> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let lengths: Vec<f32> = (0..links).map(|_| rng.random_range(0.5..2.0)).collect();
            let limits: Vec<Option<JointLimit>> = (0..links)
                .map(|j| (j > 0).then(|| JointLimit::new(-2.6, 2.6).expect("valid limit")))
                .collect();
            let pose = |rng: &mut Pcg64| -> Vec<f32> {
                (0..links).map(|_| rng.random_range(-2.5..2.5)).collect()
            };
            let base = Vec2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
            let goal = pose(&mut rng);
            let start = pose(&mut rng);
            let target = Chain::new(base, &lengths, &goal)
                .and_then(|c| c.with_limits(&limits))
                .expect("valid chain")
                .end_effector();
            let chain = Chain::new(base, &lengths, &start)
                .and_then(|c| c.with_limits(&limits))
                .expect("valid chain");
            (chain, target)
        })
        .collect()
}

fn batch_of(set: &[(Chain, Vec2)]) -> ChainBatch {
    let mut batch = ChainBatch::with_capacity(set[0].0.len(), set.len()).expect("valid links");
    for (chain, target) in set {
        batch.push(chain, *target).expect("valid chain");
    }
    batch
}

/// Times `run` on a fresh copy of `input` each time (the copy is not timed), so that
/// every run starts from the same state.
fn on_fresh<T: Clone, O>(b: &mut Bencher<'_>, input: &T, run: impl FnMut(&mut T) -> O) {
    b.iter_batched_ref(|| input.clone(), run, BatchSize::LargeInput);
}

const SOLVERS: [Solver; 4] = [
    Solver::Fabrik,
    Solver::Ccd,
    Solver::JacobianTranspose,
    Solver::DampedLeastSquares,
];

fn bench_batch(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik_batch");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let params = SolveParams::default();
    for solver in SOLVERS {
        for chains in SIZES {
            let set = cases(3, chains, 11);
            let batch = batch_of(&set);
            group.throughput(Throughput::Elements(chains as u64 * u64::from(ITERATIONS)));
            let id = |layout: &str| BenchmarkId::new(format!("{}/{layout}", solver.id()), chains);
            group.bench_function(id("scalar"), |b| {
                on_fresh(b, &set, |set| {
                    for (chain, target) in set.iter_mut() {
                        black_box(
                            solver
                                .iterate(chain, *target, ITERATIONS, &params)
                                .expect("valid"),
                        );
                    }
                });
            });
            group.bench_function(id("soa"), |b| {
                on_fresh(b, &batch, |batch| {
                    batch.iterate(solver, ITERATIONS, &params).expect("valid");
                });
            });
            group.bench_function(id("soa_parallel"), |b| {
                on_fresh(b, &batch, |batch| {
                    batch
                        .iterate_parallel(solver, ITERATIONS, &params)
                        .expect("valid");
                });
            });
        }
    }
    bench_k_crate(&mut group);
    group.finish();
}

/// The full driver (`solve` with at most 10 iterations: convergence and stall tests,
/// best-pose tracking, line searches), one chain at a time and batched, at 10,000 chains.
fn bench_driver(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik_batch_driver");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let params = driver_params();
    let chains = 10_000;
    let set = cases(3, chains, 11);
    let batch = batch_of(&set);
    group.throughput(Throughput::Elements(chains as u64 * u64::from(ITERATIONS)));
    for solver in SOLVERS {
        let id = |layout: &str| BenchmarkId::new(format!("{}/{layout}", solver.id()), chains);
        group.bench_function(id("scalar"), |b| {
            on_fresh(b, &set, |set| {
                for (chain, target) in set.iter_mut() {
                    black_box(solver.solve(chain, *target, &params).expect("valid"));
                }
            });
        });
        group.bench_function(id("soa"), |b| {
            on_fresh(b, &batch, |batch| {
                batch.solve(solver, &params).expect("valid");
            });
        });
    }
    group.finish();
}

/// One frame of 10,000 four-limb agents: 40,000 3-link limbs, 100 plain iterations each, on
/// one thread.
fn bench_frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik_frame");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let params = SolveParams::default();
    let limbs = 40_000;
    let set = cases(3, limbs, 17);
    let batch = batch_of(&set);
    group.throughput(Throughput::Elements(limbs as u64 * 100));
    for solver in SOLVERS {
        group.bench_function(BenchmarkId::new(solver.id(), "10000_agents_x100"), |b| {
            on_fresh(b, &batch, |batch| {
                batch.iterate(solver, 100, &params).expect("valid");
            });
        });
    }
    group.finish();
}

/// The `k` crate (openrr) on the same chains: three revolute joints about z, links along
/// x, the target constraining only x and y.
fn bench_k_crate(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    use k::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use k::prelude::*;
    let set = cases(3, 1_000, 11);
    let arms: Vec<(k::SerialChain<f32>, Vec<f32>, Isometry3<f32>)> = set
        .iter()
        .map(|(chain, target)| {
            let base = chain.base();
            let mut nodes: Vec<k::Node<f32>> = vec![
                k::NodeBuilder::new()
                    .name("base")
                    .joint_type(k::JointType::Fixed)
                    .translation(Translation3::new(base.x, base.y, 0.0))
                    .finalize()
                    .into(),
            ];
            let mut offset = 0.0;
            for (j, &length) in chain.lengths().iter().enumerate() {
                nodes.push(
                    k::NodeBuilder::new()
                        .name(&format!("joint{j}"))
                        .joint_type(k::JointType::Rotational {
                            axis: Vector3::z_axis(),
                        })
                        .translation(Translation3::new(offset, 0.0, 0.0))
                        .finalize()
                        .into(),
                );
                offset = length;
            }
            nodes.push(
                k::NodeBuilder::new()
                    .name("hand")
                    .joint_type(k::JointType::Fixed)
                    .translation(Translation3::new(offset, 0.0, 0.0))
                    .finalize()
                    .into(),
            );
            for pair in nodes.windows(2) {
                pair[1].set_parent(&pair[0]);
            }
            let arm = k::SerialChain::from_end(nodes.last().expect("hand node"));
            let pose = Isometry3::from_parts(
                Translation3::new(target.x, target.y, 0.0),
                UnitQuaternion::identity(),
            );
            (arm, chain.angles().to_vec(), pose)
        })
        .collect();
    let solver = k::JacobianIkSolver::new(1e-9, 1e-9, 0.5, ITERATIONS as usize);
    let constraints = k::Constraints {
        position_z: false,
        rotation_x: false,
        rotation_y: false,
        rotation_z: false,
        ..k::Constraints::default()
    };
    group.throughput(Throughput::Elements(1_000 * u64::from(ITERATIONS)));
    group.bench_function(BenchmarkId::new("k_crate", 1_000), |b| {
        b.iter(|| {
            for (arm, start, pose) in &arms {
                arm.set_joint_positions_unchecked(start);
                // Not reaching 1e-9 within 10 tries is the expected outcome.
                let _ = black_box(solver.solve_with_constraints(arm, pose, &constraints));
            }
        });
    });
}

fn bench_two_link(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik_two_link");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let params = SolveParams::default();
    for chains in SIZES {
        let set = cases(2, chains, 13);
        let batch = batch_of(&set);
        group.throughput(Throughput::Elements(chains as u64));
        group.bench_function(BenchmarkId::new("scalar", chains), |b| {
            on_fresh(b, &set, |set| {
                for (chain, target) in set.iter_mut() {
                    black_box(
                        Solver::ClosedForm
                            .solve(chain, *target, &params)
                            .expect("valid"),
                    );
                }
            });
        });
        let mut limbs = TwoLinkBatch::with_capacity(chains);
        for (chain, target) in &set {
            limbs.push(chain, *target).expect("valid");
        }
        // The solve overwrites the positions it reads nothing back from (but for a target
        // on the base, never drawn here), so no fresh copy is needed per run.
        group.bench_function(BenchmarkId::new("soa", chains), |b| {
            b.iter(|| limbs.solve(params.elbow));
        });
        group.bench_function(BenchmarkId::new("soa_parallel", chains), |b| {
            b.iter(|| limbs.solve_parallel(params.elbow));
        });
        // The same limbs with every target moved out along its line to 1.1-2 times the
        // reach: a stretched limb takes other branches (and, with a floor of half the least
        // normal float, computed with a subnormal).
        let mut rng = Pcg64::seed_from_u64(14);
        let mut stretched = TwoLinkBatch::with_capacity(chains);
        for (chain, target) in &set {
            let base = chain.base();
            let reach: f32 = chain.lengths().iter().sum();
            let out = (*target - base).normalize_or(Vec2::X) * reach * rng.random_range(1.1..2.0);
            stretched.push(chain, base + out).expect("valid");
        }
        group.bench_function(BenchmarkId::new("soa_out_of_reach", chains), |b| {
            b.iter(|| stretched.solve(params.elbow));
        });
        group.bench_function(BenchmarkId::new("chain_batch", chains), |b| {
            on_fresh(b, &batch, |batch| {
                batch.solve(Solver::ClosedForm, &params).expect("valid");
            });
        });
    }
    group.finish();
}

/// What a posture costs: the same 10,000 chains with no posture (`plain`) and each with a
/// rest pose (`posture`, the default 8 settle steps), 10 plain iterations (`iterate`) and
/// the whole driver (`solve`), scalar and batched.
fn bench_posture(c: &mut Criterion) {
    use ik::Posture;
    let mut group = c.benchmark_group("ik_posture");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let params = SolveParams::default();
    let chains = 10_000;
    let plain = cases(3, chains, 11);
    let rested: Vec<(Chain, Vec2)> = plain
        .iter()
        .map(|(chain, target)| {
            let rest = Posture::new(&[0.5, 0.8, 0.6]).expect("valid rest pose");
            (chain.clone().with_posture(rest).expect("3 joints"), *target)
        })
        .collect();
    group.throughput(Throughput::Elements(chains as u64));
    for solver in [Solver::Fabrik, Solver::DampedLeastSquares] {
        for (name, set) in [("plain", &plain), ("posture", &rested)] {
            let batch = batch_of(set);
            let id = |what: &str| BenchmarkId::new(format!("{}/{what}", solver.id()), name);
            group.bench_function(id("iterate_soa"), |b| {
                on_fresh(b, &batch, |batch| {
                    batch.iterate(solver, ITERATIONS, &params).expect("valid");
                });
            });
            group.bench_function(id("solve_soa"), |b| {
                on_fresh(b, &batch, |batch| {
                    batch.solve(solver, &params).expect("valid");
                });
            });
            group.bench_function(id("solve_scalar"), |b| {
                on_fresh(b, set, |set| {
                    for (chain, target) in set.iter_mut() {
                        black_box(solver.solve(chain, *target, &params).expect("valid"));
                    }
                });
            });
        }
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_batch,
    bench_driver,
    bench_frame,
    bench_two_link,
    bench_posture
);
criterion_main!(benches);
