//! One fixed simulation tick of many four-limb climbers on one wall.
//!
//! `world_step/four_limb/<agents>`: `World::tick` with 1,000 and 10,000 climbers (the
//! report's four-limb body: arms and legs of 10 + 10, body 10), each with its own D* Lite
//! route over a shared 3,000-milestone roadmap, started together from a grid of holds and
//! measured mid-climb (after 5 simulated seconds). Holds are not exclusive here, so every
//! climber keeps moving: the worst case.
//!
//! `world_step/four_limb_crowded/<agents>`: the same with one climber's hands per hold, so
//! most climbers queue for holds.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use stick_solo::agents::{Scenario, World};

fn scenario(agents: usize, exclusive_holds: bool) -> Scenario {
    Scenario::crowd(agents, exclusive_holds)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("world_step");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    for (layout, exclusive) in [("four_limb", false), ("four_limb_crowded", true)] {
        for n in [1_000, 10_000] {
            let mut world = World::new(scenario(n, exclusive), 1).expect("valid scenario");
            for _ in 0..300 {
                world.tick();
            }
            // Every sample starts from the same mid-climb state, so the climbers do not
            // all finish during the measurement and leave nothing to time.
            group.bench_function(BenchmarkId::new(layout, n), |b| {
                b.iter_custom(|iters| {
                    let mut w = world.clone();
                    let start = Instant::now();
                    for _ in 0..iters {
                        w.tick();
                    }
                    black_box(w.ticks());
                    start.elapsed()
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
