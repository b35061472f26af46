//! Simulation ticks of many four-limb climbers on one wall.
//!
//! `world_step/four_limb/<agents>`: `World::tick` with 1,000 and 10,000 climbers (the
//! report's four-limb body: arms and legs of 10 + 10, body 10), each with its own D* Lite
//! route over a shared 3,000-milestone roadmap, started together from a grid of holds.
//! Holds are not exclusive here, so every climber keeps moving: the worst case.
//!
//! `world_step/four_limb_crowded/<agents>`: the same with one climber's hands per hold, so
//! most climbers queue for holds.
//!
//! One iteration is a whole window of [`WINDOW`] ticks from the same mid-climb state (after
//! 5 simulated seconds), and the throughput reads in ticks per second. Ticks differ a lot:
//! climbers started together reach their hard moves together, and a tick where hundreds of
//! them search for a way round the rock costs ten times one where they only move. Timing a
//! single tick, which criterion's flat sampling falls back to when ticks are slow, measured
//! whichever tick came first after the start state and missed those waves.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use stick_solo::agents::{Scenario, World};

/// Ticks per iteration: two simulated seconds, two or three of the waves of hard moves.
const WINDOW: u64 = 120;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("world_step");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20))
        .throughput(Throughput::Elements(WINDOW));
    for (layout, exclusive) in [("four_limb", false), ("four_limb_crowded", true)] {
        for n in [1_000, 10_000] {
            let mut world = World::new(Scenario::crowd(n, exclusive), 1).expect("valid scenario");
            for _ in 0..300 {
                world.tick();
            }
            // Every window starts from the same mid-climb state, so the climbers do not
            // all finish during the measurement and leave nothing to time.
            group.bench_function(BenchmarkId::new(layout, n), |b| {
                b.iter_custom(|iters| {
                    let mut elapsed = Duration::ZERO;
                    for _ in 0..iters {
                        let mut w = world.clone();
                        let start = Instant::now();
                        for _ in 0..WINDOW {
                            w.tick();
                        }
                        elapsed += start.elapsed();
                        black_box(w.ticks());
                    }
                    elapsed
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
