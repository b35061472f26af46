//! One frame at 1280x800, offscreen, on whatever adapter wgpu picks (here: Mesa's
//! lavapipe on the CPU).
//!
//! `render_frame/<what>/<agents>`: `Offscreen::render` (upload, draw, resolve, read back
//! the 4 MB image) of `Scenario::crowd(agents)` mid-climb:
//! - `no_particles`: wall, holds and climbers only;
//! - `particles`: plus the waterfall (5,000) and leaves;
//! - `particles_dust`: plus 20 slips' dust (10,000 more particles).
//!
//! `frame_build/<agents>`: reading the world into instance lists on the CPU.

use std::hint::black_box;

use agents::{Event, EventKind, Scenario, World};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::Vec2;
use render::{Camera, DrawOptions, Frame, Models, Offscreen, Particles};

const SIZE: [u32; 2] = [1280, 800];

fn world(agents: usize) -> World {
    let mut w = World::new(Scenario::crowd(agents, false), 1).expect("crowd scenario");
    for _ in 0..120 {
        w.tick();
    }
    w
}

fn bench(c: &mut Criterion) {
    let Ok(mut off) = Offscreen::new(&Models::builtin()) else {
        eprintln!("render_frame: no adapter, skipped");
        return;
    };
    eprintln!(
        "render_frame on {} ({:?})",
        off.gpu().info.name,
        off.gpu().info.backend
    );
    let camera = Camera::framing(Vec2::splat(-100.0), Vec2::splat(100.0), 1.6);
    let mut dust = Particles::default();
    let slips: Vec<Event> = (0..20)
        .map(|i| Event {
            time: 2.0,
            agent: 0,
            kind: EventKind::Slip {
                hold: planner::MilestoneId(i),
                at: Vec2::new(-90.0 + 9.0 * i as f32, 0.0),
            },
        })
        .collect();
    dust.observe(&slips);
    let mut group = c.benchmark_group("render_frame");
    group.sample_size(10);
    for agents in [1, 100, 1000] {
        let w = world(agents);
        let cases = [
            (
                "no_particles",
                DrawOptions {
                    particles: false,
                    ..DrawOptions::default()
                },
                Particles::default(),
            ),
            ("particles", DrawOptions::default(), Particles::default()),
            ("particles_dust", DrawOptions::default(), dust.clone()),
        ];
        for (name, options, particles) in cases {
            let frame = Frame::build(&w, &options, &particles);
            group.bench_with_input(BenchmarkId::new(name, agents), &frame, |b, frame| {
                b.iter(|| black_box(off.render(frame, &camera, SIZE).expect("frame")));
            });
        }
    }
    group.finish();
    let mut group = c.benchmark_group("frame_build");
    for agents in [100, 1000] {
        let w = world(agents);
        group.bench_with_input(BenchmarkId::from_parameter(agents), &w, |b, w| {
            b.iter(|| {
                black_box(Frame::build(
                    w,
                    &DrawOptions::default(),
                    &Particles::default(),
                ))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
