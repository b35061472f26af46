//! Offscreen renders of shipped walls on whatever adapter there is (on CI: Mesa's
//! lavapipe), checked by what must be in them and against reference images.
//!
//! `UPDATE_REFERENCE=1 cargo test -p stick-solo-render --test offscreen` rewrites the references.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use agents::{Scenario, World};
use glam::Vec2;
use render::{Camera, DrawOptions, Frame, Image, Models, Offscreen, Particles};

fn wall(file: &str) -> World {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/walls")
        .join(file);
    World::new(Scenario::load(path).unwrap(), 1).unwrap()
}

fn offscreen() -> Offscreen {
    Offscreen::new(
        &Models::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models")).unwrap(),
    )
    .unwrap()
}

const SIZE: [u32; 2] = [640, 400];

fn camera(world: &World) -> Camera {
    let b = &world.scenario().bounds;
    Camera::framing(b.min.into(), b.max.into(), SIZE[0] as f32 / SIZE[1] as f32)
}

/// Still options: no particles, so nothing drifts over what a test looks at.
fn still() -> DrawOptions {
    DrawOptions {
        particles: false,
        paths: false,
        slip_paths: false,
        ..DrawOptions::default()
    }
}

fn shot(off: &mut Offscreen, world: &World, options: DrawOptions) -> Image {
    let frame = Frame::build(world, &options, &Particles::default());
    off.render(&frame, &camera(world), SIZE).unwrap()
}

fn at(image: &Image, cam: &Camera, p: Vec2) -> [i32; 4] {
    let s = cam.world_to_screen(p, [SIZE[0] as f32, SIZE[1] as f32]);
    let px = image.pixel(s.x as u32, s.y as u32).unwrap();
    px.map(i32::from)
}

#[test]
fn the_finish_hold_is_green_where_it_is() {
    let mut off = offscreen();
    for file in ["default.ron", "diagonal.ron", "down.ron"] {
        let world = wall(file);
        let image = shot(&mut off, &world, still());
        assert_eq!(image.rgba.len(), (SIZE[0] * SIZE[1] * 4) as usize);
        let finish = world.roadmap().position(world.finish()).unwrap();
        let [r, g, b, a] = at(&image, &camera(&world), finish);
        assert_eq!(a, 255);
        assert!(
            g > r + 60 && g > b + 60,
            "{file}: the finish hold is ({r}, {g}, {b}), not green"
        );
    }
}

#[test]
fn agent_pixels_are_where_the_agent_is_in_models_and_stick_figures() {
    let mut off = offscreen();
    let world = wall("two-arm.ron");
    let cam = camera(&world);
    let agent = &world.agents()[0];
    let color = agent.color();
    let dominant = (0..3)
        .max_by(|&i, &j| color[i].total_cmp(&color[j]))
        .unwrap();
    for stick in [false, true] {
        let image = shot(
            &mut off,
            &world,
            DrawOptions {
                stick_figures: stick,
                ..still()
            },
        );
        let mut hits = 0;
        let segments: Vec<_> = agent.body().segments().collect();
        for &(p, q) in &segments {
            let px = at(&image, &cam, (p + q) * 0.5);
            let top = (0..3).max_by_key(|&i| px[i]).unwrap();
            if top == dominant && px[top] - px[..3].iter().min().unwrap() > 40 {
                hits += 1;
            }
        }
        assert!(
            hits == segments.len(),
            "stick {stick}: {hits} of {} links show the agent's colour",
            segments.len()
        );
        // And far from the agent there is no agent colour: the bottom-right corner is rock.
        let b = &world.scenario().bounds;
        let corner = at(&image, &cam, Vec2::new(b.max.0 - 5.0, b.min.1 + 5.0));
        assert!(
            corner[0] >= corner[2],
            "rock is warm, not the agent's blue: {corner:?}"
        );
    }
}

#[test]
fn the_roadmap_overlay_shows_only_when_on() {
    let mut off = offscreen();
    let world = wall("default.ron");
    let cam = camera(&world);
    let off_a = shot(&mut off, &world, still());
    let off_b = shot(&mut off, &world, still());
    assert!(off_a == off_b, "the same frame renders the same pixels");
    let on = shot(
        &mut off,
        &world,
        DrawOptions {
            roadmap: true,
            ..still()
        },
    );
    // At the middle of long edges the overlay's pale line must show, and only when on.
    let roadmap = world.roadmap();
    let mut diffs = Vec::new();
    let mut lengths: Vec<f32> = roadmap.edges().map(|(_, _, c)| c).collect();
    lengths.sort_by(f32::total_cmp);
    let long = lengths[lengths.len() * 9 / 10];
    for (a, b, _) in roadmap.edges() {
        let (p, q) = (roadmap.position(a).unwrap(), roadmap.position(b).unwrap());
        if p.distance(q) >= long {
            let m = (p + q) * 0.5;
            let (x, y) = (at(&on, &cam, m), at(&off_a, &cam, m));
            diffs.push((0..3).map(|i| (x[i] - y[i]).abs()).sum::<i32>());
        }
    }
    assert!(diffs.len() >= 10);
    let shown = diffs.iter().filter(|&&d| d > 60).count();
    assert!(
        shown * 10 >= diffs.len() * 8,
        "only {shown} of {} edge midpoints changed",
        diffs.len()
    );
}

#[test]
fn particles_draw_the_waterfall_and_dust_where_a_climber_slips() {
    let mut off = offscreen();
    let mut world = wall("slippery.ron");
    let mut particles = Particles::default();
    let mut slip = None;
    while slip.is_none() && world.time() < 300.0 {
        world.tick();
        let events = world.drain_events();
        particles.observe(&events);
        slip = events.iter().find_map(|e| match e.kind {
            agents::EventKind::Slip { at, .. } => Some(at),
            _ => None,
        });
    }
    let slip = slip.unwrap();
    for _ in 0..12 {
        world.tick();
    }
    let cam = camera(&world);
    let with = off
        .render(
            &Frame::build(&world, &DrawOptions::default(), &particles),
            &cam,
            SIZE,
        )
        .unwrap();
    let without = off
        .render(
            &Frame::build(
                &world,
                &DrawOptions {
                    particles: false,
                    ..DrawOptions::default()
                },
                &particles,
            ),
            &cam,
            SIZE,
        )
        .unwrap();
    let changed = |centre: Vec2, r: f32| {
        let mut n = 0;
        for dy in -4..=4 {
            for dx in -4..=4 {
                let p = centre + Vec2::new(dx as f32, dy as f32) * r / 4.0;
                let (a, b) = (at(&with, &cam, p), at(&without, &cam, p));
                if (0..3).map(|i| (a[i] - b[i]).abs()).sum::<i32>() > 30 {
                    n += 1;
                }
            }
        }
        n
    };
    let b = &world.scenario().bounds;
    let size = b.max.0 - b.min.0;
    let fall = Vec2::new(b.max.0 - 0.1 * size, 0.0);
    assert!(changed(fall, 3.0) >= 20, "the waterfall shows");
    assert!(
        changed(slip, 6.0) >= 8,
        "dust flies where the climber slipped"
    );
}

fn reference(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference")
        .join(name)
}

/// The share of pixels where some channel differs by more than `tolerance`.
fn differing(a: &Image, b: &Image, tolerance: u8) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let n = a
        .rgba
        .chunks_exact(4)
        .zip(b.rgba.chunks_exact(4))
        .filter(|(p, q)| {
            p.iter()
                .zip(q.iter())
                .any(|(x, y)| x.abs_diff(*y) > tolerance)
        })
        .count();
    n as f64 / f64::from(a.width * a.height)
}

#[test]
fn renders_match_the_reference_images() {
    let mut off = offscreen();
    let cases = [
        (
            "four-limb.ron",
            8.0,
            DrawOptions {
                particles: false,
                ..DrawOptions::default()
            },
        ),
        (
            "race.ron",
            6.0,
            DrawOptions {
                particles: false,
                margins: true,
                ..DrawOptions::default()
            },
        ),
        (
            "worm.ron",
            4.0,
            DrawOptions {
                particles: false,
                roadmap: true,
                stick_figures: true,
                ..DrawOptions::default()
            },
        ),
    ];
    let update = std::env::var_os("UPDATE_REFERENCE").is_some();
    for (file, t, options) in cases {
        let mut world = wall(file);
        while world.time() < t {
            world.tick();
        }
        let image = shot(&mut off, &world, options);
        let path = reference(&file.replace(".ron", ".png"));
        if update || !path.exists() {
            image.save_png(&path).unwrap();
            assert!(
                update,
                "{}: no reference image yet; wrote one, check it in",
                path.display()
            );
        }
        let expected = Image::load_png(&path).unwrap();
        let share = differing(&image, &expected, 24);
        if share > 0.01 {
            let got = std::env::temp_dir().join(file.replace(".ron", "-got.png"));
            image.save_png(&got).unwrap();
            panic!(
                "{file}: {:.2}% of pixels differ from {} (see {})",
                share * 100.0,
                path.display(),
                got.display()
            );
        }
    }
}

#[test]
fn draw_calls_do_not_grow_with_agents() {
    let mut off = offscreen();
    let mut calls = Vec::new();
    for n in [10, 200] {
        let world = World::new(Scenario::crowd(n, false), 1).unwrap();
        let frame = Frame::build(&world, &DrawOptions::default(), &Particles::default());
        assert!(
            frame.counts().parts >= n * 15,
            "every climber's parts are drawn"
        );
        off.render(&frame, &camera(&world), SIZE).unwrap();
        calls.push(off.renderer().stats().draw_calls);
    }
    assert_eq!(calls[0], calls[1], "one instanced draw per kind of thing");
    assert!(calls[0] <= 12);
}

#[test]
fn bad_sizes_are_refused() {
    let mut off = offscreen();
    let world = wall("default.ron");
    let frame = Frame::build(&world, &DrawOptions::default(), &Particles::default());
    for size in [[0, 10], [10, 0], [render::MAX_SIDE + 1, 10]] {
        let err = off.render(&frame, &camera(&world), size).unwrap_err();
        assert!(
            matches!(err, render::RenderError::InvalidSize { .. }),
            "{err}"
        );
    }
}

#[test]
fn an_added_hold_stands_out_from_the_rock() {
    let mut off = offscreen();
    let mut world = wall("default.ron");
    let p = (-60.0, 60.0);
    world
        .add_hold(agents::HoldSpec {
            pos: p,
            kind: agents::HoldKind::Normal,
        })
        .unwrap();
    let image = shot(&mut off, &world, still());
    let cam = camera(&world);
    let [r, g, b, _] = at(&image, &cam, Vec2::from(p));
    assert!(
        r > g + 40 && g > b + 40,
        "the hold is ({r}, {g}, {b}), not orange"
    );
    // Its dark ring, just outside it, is darker than the rock further out.
    let luma = |[r, g, b, _]: [i32; 4]| r + g + b;
    let ring = (0..8)
        .map(|k| {
            let a = k as f32 * std::f32::consts::TAU / 8.0;
            luma(at(&image, &cam, Vec2::from(p) + 2.2 * Vec2::from_angle(a)))
        })
        .min()
        .unwrap();
    let rock = luma(at(&image, &cam, Vec2::from(p) + Vec2::new(6.0, 0.0)));
    assert!(ring + 60 < rock, "ring {ring}, rock {rock}");
}

#[test]
fn without_stones_only_the_holds_placed_by_hand_are_drawn() {
    let world = wall("default.ron");
    let with = Frame::build(&world, &still(), &Particles::default()).counts();
    let without = Frame::build(
        &world,
        &DrawOptions {
            stones: false,
            ..still()
        },
        &Particles::default(),
    )
    .counts();
    let sampled = world.roadmap().milestone_count() - world.scenario().holds.len();
    assert_eq!(with.parts - without.parts, sampled);
}
