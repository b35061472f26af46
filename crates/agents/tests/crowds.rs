//! Crowds with exclusive holds: climbers that share a start spread out or queue, a row of a
//! hundred all reach the top, no two climbers grip one hold, and a jam ends with a reason.

#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use agents::{
    AgentSpec, Grip, HoldKind, HoldSpec, Phase, QUEUE_LIMIT, Scenario, StuckReason, World,
};

mod common;
use common::wall;

/// Runs to the end (or `limit`), counting the ticks on which two climbers still on the
/// wall grip one hold other than a start or the finish.
fn run(mut world: World, limit: f32) -> (World, u64) {
    let finish = world.finish();
    let starts: Vec<_> = world
        .agents()
        .iter()
        .map(agents::Agent::milestone)
        .collect();
    let mut shared = 0;
    let mut owner = HashMap::new();
    while !world.is_over() && world.time() < limit {
        world.tick();
        owner.clear();
        let mut clash = false;
        for (i, a) in world.agents().iter().enumerate() {
            if a.is_over() {
                continue;
            }
            for limb in &a.body().limbs {
                if let Some(Grip::Hold(h)) = limb.grip
                    && h != finish
                    && !starts.contains(&h)
                {
                    clash |= *owner.entry(h).or_insert(i) != i;
                }
            }
        }
        shared += u64::from(clash);
    }
    (world, shared)
}

fn finish_times(world: &World) -> Vec<f32> {
    let mut t: Vec<f32> = world
        .agents()
        .iter()
        .filter_map(|a| a.stats().finish_seconds)
        .collect();
    t.sort_by(f32::total_cmp);
    t.dedup();
    t
}

fn shared_start(exclusive: bool) -> Scenario {
    let mut s = wall("two-arm.ron");
    let a = s.agents[0].clone();
    s.agents = (0..200)
        .map(|i| AgentSpec {
            name: format!("c{i}"),
            ..a.clone()
        })
        .collect();
    s.exclusive_holds = exclusive;
    s
}

#[test]
fn two_hundred_climbers_sharing_a_start_spread_out_or_queue_and_all_finish() {
    let (world, shared) = run(World::new(shared_start(true), 1).unwrap(), 1200.0);
    assert!(world.agents().iter().all(agents::Agent::finished));
    assert_eq!(shared, 0, "ticks with two climbers on one hold");
    // One after another, not as one: nearly every climber finishes on its own tick.
    let times = finish_times(&world);
    assert!(times.len() >= 190, "{} distinct finish times", times.len());
    // Some went round the others: not every climber followed the first one's holds.
    let routes: std::collections::HashSet<u64> = world
        .agents()
        .iter()
        .map(|a| a.stats().path_length.to_bits().into())
        .collect();
    assert!(routes.len() > 10, "{} distinct path lengths", routes.len());

    // Without exclusive holds they climb through each other, sharing holds.
    let (free, shared) = run(World::new(shared_start(false), 1).unwrap(), 1200.0);
    assert!(free.agents().iter().all(agents::Agent::finished));
    assert!(shared > 0);
    assert!(free.time() < world.time() / 4.0);
}

#[test]
fn a_row_of_a_hundred_climbers_all_reach_the_top_with_exclusive_holds() {
    // race.ron without its fences: one four-limb climber on each of 100 holds along the
    // bottom, 2 apart.
    let mut s = wall("race.ron");
    s.obstacles.clear();
    let body = s.agents[0].clone();
    s.holds.retain(|h| h.kind == HoldKind::Finish);
    s.agents.clear();
    for i in 0..100u8 {
        let x = -99.0 + f32::from(i) * 2.0;
        s.holds.push(HoldSpec {
            pos: (x, -90.0),
            kind: HoldKind::Normal,
        });
        s.agents.push(AgentSpec {
            name: format!("c{i}"),
            start: (x, -90.0),
            ..body.clone()
        });
    }
    assert!(s.exclusive_holds);
    let (world, shared) = run(World::new(s, 1).unwrap(), 1800.0);
    let done = world.agents().iter().filter(|a| a.finished()).count();
    assert_eq!(done, 100, "finished");
    assert_eq!(shared, 0, "ticks with two climbers on one hold");
}

#[test]
fn the_benchmark_crowd_of_a_hundred_all_finish() {
    let (world, shared) = run(World::new(Scenario::crowd(100, true), 1).unwrap(), 1800.0);
    assert!(world.agents().iter().all(agents::Agent::finished));
    assert_eq!(shared, 0);
}

/// A ladder of holds ten apart that only a ten-long cartwheel fits: the climber above runs
/// out of energy at once and rests for hours on the holds the one below needs.
const LADDER: &str = r#"(
    version: 1,
    name: "ladder",
    bounds: (min: (-20, -40), max: (20, 40)),
    holds: [(pos: (0, -30)), (pos: (0, -20)), (pos: (0, -10)), (pos: (0, 0)), (pos: (0, 10)), (pos: (0, 20)), (pos: (0, 30), kind: Finish)],
    roadmap: (min_edge: 9.5, max_edge: 10.5),
    agents: [
        (name: "below", body: Cartwheel(links: [10]), solver: "ccd", start: (0, -30)),
        (name: "resting", body: Cartwheel(links: [10]), solver: "ccd", start: (0, -10), energy: 1, tuning: (rest_threshold: 0.99, recovery: 0.000001)),
    ],
)"#;

#[test]
fn a_climber_held_up_by_one_that_never_moves_on_gives_up_with_the_reason() {
    let mut world = World::new(Scenario::from_ron(LADDER, "ladder.ron").unwrap(), 1).unwrap();
    while !world.agents()[0].is_over() && world.time() < 600.0 {
        world.tick();
    }
    let [below, resting] = world.agents() else {
        panic!("two climbers");
    };
    assert!(
        matches!(resting.phase(), Phase::Rest),
        "{:?}",
        resting.phase()
    );
    let Phase::Stuck(StuckReason::Crowded { waited }) = *below.phase() else {
        panic!(
            "not stuck in the jam: {:?} at {:.1} s",
            below.phase(),
            world.time()
        );
    };
    assert!(waited > QUEUE_LIMIT);
    assert!(world.time() < 120.0, "gave up at {:.1} s", world.time());
    assert!(
        below
            .stuck_reason()
            .unwrap()
            .to_string()
            .contains("for holds other climbers keep")
    );
}

/// The thousand-climber target, ignored for its minute in release:
/// `cargo test --release -p stick-solo-agents --test crowds -- --ignored --nocapture`.
#[test]
#[ignore = "a minute in release: a thousand climbers to the top"]
fn a_thousand_climbers_all_finish_with_exclusive_holds() {
    let t = std::time::Instant::now();
    let (world, shared) = run(World::new(Scenario::crowd(1000, true), 1).unwrap(), 3600.0);
    let took = t.elapsed().as_secs_f32();
    let done = world.agents().iter().filter(|a| a.finished()).count();
    println!(
        "crowd: {done} of 1000 finished in {:.0} simulated s; {took:.1} s, {:.3} ms a tick",
        world.time(),
        1e3 * took / world.ticks() as f32
    );
    assert_eq!(done, 1000);
    assert_eq!(shared, 0);
}

#[test]
fn a_crowd_climbs_on_while_the_wall_is_edited() {
    // Holds added and removed under a crowd with slips: the per-hold tables grow with the
    // roadmap and every climber still finishes.
    let mut s = Scenario::crowd(30, true);
    s.slip_probability = 0.1;
    let mut world = World::new(s, 3).unwrap();
    let mut added = Vec::new();
    while !world.is_over() && world.time() < 1800.0 {
        world.tick();
        let t = world.ticks();
        if t.is_multiple_of(120) && t < 120 * 20 {
            let k = (t / 120) as f32;
            let pos = (-60.0 + 6.1 * k, -80.0 + 1.3 * k);
            if let Ok(i) = world.add_hold(HoldSpec {
                pos,
                kind: HoldKind::Normal,
            }) {
                added.push(i);
            }
        }
    }
    assert!(added.len() > 10, "{} holds added", added.len());
    assert!(world.agents().iter().all(agents::Agent::finished));
}
