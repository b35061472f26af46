//! Climbers that look like climbers: on every shipped wall with a two-arm or four-limb
//! climber, and on generated walls of every direction, the poses are measured tick by
//! tick ([`agents::pose`]) and held to what a climber's eye asks.

#![allow(clippy::unwrap_used)]

mod common;

use agents::pose::{PoseMeter, PoseStats};
use agents::suite::{bodies, wall_params, with_body};
use agents::{Scenario, World, generate::generate};

/// Climbs to the end (or `max_seconds`): whether every climber finished, and the pose
/// figures of each one the meter watches.
fn climb(scenario: Scenario, seed: u64, max_seconds: f32) -> (bool, Vec<(String, PoseStats)>) {
    let mut world = World::new(scenario, seed).unwrap();
    let mut meter = PoseMeter::new(&world);
    while !world.is_over() && world.time() < max_seconds {
        world.tick();
        meter.observe(&world);
    }
    let finished = world.agents().iter().all(agents::Agent::finished);
    let stats = world
        .agents()
        .iter()
        .enumerate()
        .filter_map(|(i, a)| meter.stats(i).map(|s| (a.name().to_owned(), s)))
        .collect();
    (finished, stats)
}

/// The shipped walls with arms on them.
fn walls_with_arms() -> Vec<(String, Scenario)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/walls");
    let mut out: Vec<(String, Scenario)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| {
            std::path::Path::new(f)
                .extension()
                .is_some_and(|e| e == "ron")
        })
        .map(|f| {
            let s = common::wall(&f);
            (f, s)
        })
        .filter(|(_, s)| s.agents.iter().any(|a| a.body.roles().len() >= 2))
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn shipped_walls_look_human(seed: u64) {
    let walls = walls_with_arms();
    assert!(walls.len() >= 8, "{} walls with arms", walls.len());
    for (file, scenario) in walls {
        let (finished, stats) = climb(scenario, seed, 600.0);
        assert!(finished, "{file} seed {seed} did not finish");
        for (name, p) in stats {
            let at = format!("{file} seed {seed} {name}: {p:?}");
            assert!(p.ticks > 0, "{at}");
            // Before anatomical joints and hands and feet on their own sides: 60% to 99%
            // of ticks crossing, 88% to 100% bent inwards.
            assert!(p.fraction(p.crossing) <= 0.05, "crossing: {at}");
            assert!(p.fraction(p.inward) <= 0.05, "bent inwards: {at}");
            assert!(p.fraction(p.hands_together) <= 0.05, "hands together: {at}");
            assert!(
                p.fraction(p.foot_above_hips) <= 0.01,
                "foot above hips: {at}"
            );
            assert!(
                p.max_joint_step <= 3.0 && p.jumps == 0,
                "a joint jumped: {at}"
            );
        }
    }
}

#[test]
fn climbers_on_the_shipped_walls_look_human_seed_1() {
    shipped_walls_look_human(1);
}

#[test]
fn climbers_on_the_shipped_walls_look_human_seed_2() {
    shipped_walls_look_human(2);
}

#[test]
fn climbers_on_the_shipped_walls_look_human_seed_3() {
    shipped_walls_look_human(3);
}

/// Generated walls, one of each direction (and five kinds): the two bodies with arms
/// finish, and no joint ever jumps (it did by up to 16 units in a tick before).
#[test]
fn no_joint_jumps_on_generated_walls_of_every_direction() {
    let bodies = bodies(14.0);
    for i in [0, 10, 20, 30, 40] {
        let params = wall_params(i, 14.0);
        let wall = generate(&params).unwrap();
        for body in bodies
            .iter()
            .filter(|b| b.name == "two-arm" || b.name == "four-limb")
        {
            let (finished, stats) = climb(with_body(&wall, body), 1, 600.0);
            let at = format!("wall {i} ({:?}) {}", params.direction, body.name);
            assert!(finished, "{at} did not finish");
            for (_, p) in stats {
                assert!(p.max_joint_step <= 3.0 && p.jumps == 0, "{at}: {p:?}");
            }
        }
    }
}
