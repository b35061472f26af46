//! What planning every hop for the body costs: whole climbs of generated walls.
//!
//! `climb/<body>/<wall kind>`: `World::new` and every tick to the finish, for each body
//! of the climbing suite on the suite's "up" walls of one kind (seeds 1 to 5 of the
//! generator). Throughput is counted in moves, so criterion's rate reads as moves per
//! second and its time per element as the cost of one move: planning it (torso search,
//! limb paths, clearance checks) and then animating it. `open` walls have no rock near
//! the holds, so their planning takes the shortcuts; `cluttered` and `maze` walls make
//! every hop search round obstacles. The ratio of the two is the price of the rock.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use stick_solo::agents::generate::{Direction, WallKind, WallParams, generate};
use stick_solo::agents::suite::{bodies, with_body};
use stick_solo::agents::{Agent, Scenario, World};

/// Climbs to the end; returns the moves made.
fn climb(scenario: &Scenario) -> u64 {
    let mut world = World::new(scenario.clone(), 1).expect("the suite's walls are valid");
    while !world.is_over() && world.time() < 600.0 {
        world.tick();
        world.drain_events();
    }
    assert!(
        world.agents().iter().all(Agent::finished),
        "{}",
        scenario.name
    );
    world
        .agents()
        .iter()
        .map(|a| u64::from(a.stats().moves))
        .sum()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("climb");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for body in bodies(14.0) {
        for kind in [WallKind::Open, WallKind::Cluttered, WallKind::Maze] {
            let walls: Vec<Scenario> = (1..=5)
                .map(|seed| {
                    let wall = generate(&WallParams {
                        kind,
                        direction: Direction::Up,
                        seed,
                        reach: 14.0,
                    })
                    .expect("the generator makes a wall");
                    with_body(&wall, &body)
                })
                .collect();
            let moves: u64 = walls.iter().map(climb).sum();
            group.throughput(Throughput::Elements(moves));
            group.bench_function(BenchmarkId::new(body.name, kind.id()), |b| {
                b.iter(|| black_box(walls.iter().map(climb).sum::<u64>()));
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
