//! Body-aware climbing: hops the body cannot make are refused and routed round, a climber
//! with no route left is stuck with a reason in bounded time, start poses clear the rock,
//! and the worm's bunch lets it hop its full reach.

#![allow(clippy::unwrap_used)]

use agents::{EventKind, NO_PROGRESS_LIMIT, Phase, Scenario, StuckReason, World};

fn climb(text: &str, limit: f32) -> (World, Vec<agents::Event>) {
    let mut world = World::new(Scenario::from_ron(text, "test.ron").unwrap(), 1).unwrap();
    let mut events = Vec::new();
    while !world.is_over() && world.time() < limit {
        world.tick();
        events.extend(world.drain_events());
    }
    (world, events)
}

/// A one-link cartwheel pivoting on P, lying down towards Q, must turn a quarter to reach
/// F: one disc blocks the sweep one way round and another the other. Nothing else leads to
/// F.
const WALLED_SWING: &str = r#"(
    version: 1,
    name: "walled swing",
    bounds: (min: (-20, -20), max: (20, 20)),
    holds: [(pos: (0, -10)), (pos: (0, 0)), (pos: (10, 0), kind: Finish)],
    obstacles: [Circle(center: (7, -7), radius: 1), Circle(center: (-7, 7), radius: 1)],
    roadmap: (min_edge: 9.5, max_edge: 10.5),
    agents: [(name: "stick", body: Cartwheel(links: [10]), solver: "ccd", start: (0, -10))],
)"#;

#[test]
fn a_climber_whose_body_cannot_make_the_last_move_is_stuck_with_the_reason() {
    let (world, events) = climb(WALLED_SWING, 120.0);
    let a = &world.agents()[0];
    let Phase::Stuck(reason) = a.phase() else {
        panic!("not stuck: {:?} at {:.1} s", a.phase(), world.time());
    };
    let StuckReason::NoRoute {
        refused_hops, last, ..
    } = *reason
    else {
        panic!("{reason:?}");
    };
    assert!(refused_hops >= 1);
    assert!(last.is_some());
    // Within bounded time, never a livelock up to the limit.
    assert!(world.time() < 30.0, "stuck only at {:.1} s", world.time());
    assert!(a.stats().longest_without_progress <= NO_PROGRESS_LIMIT);
    assert!(events.iter().any(|e| e.kind == EventKind::Stuck));
    assert!(
        a.stuck_reason()
            .unwrap()
            .to_string()
            .contains("could not make")
    );
}

/// The same blocked move on the short way to the finish (Q, P, F), and a longer way by
/// two more holds (Q, A, B, F): the climber refuses the blocked move and goes the long way.
#[test]
fn a_move_the_body_cannot_make_is_routed_round() {
    let text = WALLED_SWING.replace(
        "(pos: (10, 0), kind: Finish)]",
        "(pos: (10, 0), kind: Finish), (pos: (8, -4)), (pos: (17.71779, -6.35890))]",
    );
    let (world, _) = climb(&text, 300.0);
    let a = &world.agents()[0];
    assert!(a.finished(), "{:?} {:?}", a.phase(), a.stats());
    assert!(a.stats().refused_hops >= 1, "{:?}", a.stats());
}

/// A four-limb climber whose hanging pose would lie across a disc below its start hold
/// starts in a clear pose instead.
#[test]
fn a_start_pose_is_found_clear_of_the_rock() {
    let text = r#"(
        version: 1,
        name: "start",
        bounds: (min: (-40, -60), max: (40, 40)),
        holds: [(pos: (0, 0)), (pos: (0, 12)), (pos: (0, 24), kind: Finish)],
        obstacles: [Circle(center: (0, -14), radius: 3)],
        roadmap: (max_edge: 13),
        agents: [(name: "c", body: FourLimb(arm: [8, 8], leg: [8, 8], body: 10, neck_offset: 6, leg_offset: (3, 6)), start: (0, 0))],
    )"#;
    let scenario = Scenario::from_ron(text, "start.ron").unwrap();
    // The plain hanging body crosses the disc.
    let plain = agents::Body::new(
        &scenario.agents[0].body,
        planner::MilestoneId(0),
        glam::Vec2::ZERO,
    )
    .unwrap();
    let disc = scenario.planner_obstacles().unwrap()[0];
    assert!(
        plain
            .segments()
            .chain(plain.torso_segments())
            .any(|(p, q)| disc.distance_to_segment(p, q) <= 0.0)
    );
    let world = World::new(scenario, 1).unwrap();
    let body = world.agents()[0].body();
    assert!(
        body.segments()
            .chain(body.torso_segments())
            .all(|(p, q)| disc.distance_to_segment(p, q) > 0.0)
    );
    let (world, _) = climb(text, 200.0);
    assert!(world.agents()[0].finished());
}

/// A two-arm climber whose start hold sits in a slot too narrow for any pose of its arms
/// is refused, with the reason (the slot leaves the move up it clear for a point).
#[test]
fn a_start_hold_with_no_clear_pose_is_refused() {
    let text = r#"(
        version: 1,
        name: "slot",
        bounds: (min: (-40, -40), max: (40, 40)),
        holds: [(pos: (0, 0)), (pos: (0, 10), kind: Finish)],
        obstacles: [
            Segment(a: (-0.75, -30), b: (-0.75, 30)),
            Segment(a: (0.75, -30), b: (0.75, 30)),
        ],
        roadmap: (max_edge: 12),
        agents: [(name: "slotted", body: TwoArm(arm: [8, 8], neck_offset: 6), start: (0, 0))],
    )"#;
    let err = World::new(Scenario::from_ron(text, "slot.ron").unwrap(), 1)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("agent 'slotted': no pose on its start hold (0, 0) clears the obstacles"),
        "{err}"
    );
}

/// Holds 13.9 apart in a line and a worm reaching 14: each hop needs all but 0.1 of its
/// reach, so the tail must bunch up to the head before the head stretches.
#[test]
fn the_worm_bunches_up_to_hop_nearly_its_full_reach() {
    let holds: Vec<String> = (0..8)
        .map(|i| format!("(pos: (0, {}))", -50.0 + 13.9 * i as f32))
        .collect();
    let text = format!(
        r#"(
        version: 1,
        name: "long hops",
        bounds: (min: (-30, -60), max: (30, 70)),
        holds: [{}, (pos: (0, {}), kind: Finish)],
        roadmap: (min_edge: 13, max_edge: 14),
        agents: [(name: "worm", body: Worm(links: [4, 4, 3, 3]), solver: "fabrik", start: (0, -50))],
    )"#,
        holds.join(", "),
        -50.0 + 13.9 * 8.0
    );
    let (world, _) = climb(&text, 300.0);
    let a = &world.agents()[0];
    assert!(a.finished(), "{:?} {:?}", a.phase(), a.stats());
    assert_eq!(a.stats().refused_hops, 0);
}

/// On the suite's wall 202 (slippery, leftwards), the race's worm stretches its head onto a
/// slippery hold with nowhere clear to fall: the head slides off and the worm hangs from
/// its tail's smear. It reaches back for the hold it came from and climbs on.
#[test]
fn a_worm_whose_head_slides_off_reaches_back_for_its_hold() {
    use agents::suite::{bodies, wall_params, with_body};
    let wall = agents::generate::generate(&wall_params(202, 14.0)).unwrap();
    let race = bodies(14.0).into_iter().find(|b| b.name == "race").unwrap();
    let mut world = World::new(with_body(&wall, &race), 1).unwrap();
    let worm = world
        .agents()
        .iter()
        .position(|a| a.name().starts_with("worm"))
        .unwrap();
    let mut slid = false;
    while !world.is_over() && world.time() < 120.0 {
        world.tick();
        for e in world.drain_events() {
            slid |= e.agent == worm && matches!(e.kind, EventKind::Slip { .. });
        }
    }
    assert!(
        slid,
        "the worm never slipped: the wall no longer tests this"
    );
    for a in world.agents() {
        assert!(a.finished(), "{}: {:?}", a.name(), a.phase());
    }
}

/// One generated wall's climb with one of the suite's bodies.
fn suite_case(wall: usize, body: &str, seed: u64) -> agents::suite::CaseResult {
    use agents::generate::generate;
    use agents::suite::{bodies, run_case, wall_params, with_body};
    let params = wall_params(wall, 14.0);
    let bodies = bodies(14.0);
    let body = bodies.iter().find(|b| b.name == body).unwrap();
    let scenario = with_body(&generate(&params).unwrap(), body);
    run_case(
        scenario,
        seed,
        600.0,
        (params.kind, params.direction, body.name),
    )
}

/// Where a two-arm climber's lead hand went round the tip of a rock ridge (generated
/// wall 88, diagonal, seed 1) while the other hand stayed below it, 28.6 away, no move
/// on was clear and it was stuck after 108 refused hops. It climbs back down to the hold
/// it came from, each motion retraced along its own way, and goes round; every tick is
/// still clear of the rock and no joint jumps.
#[test]
fn a_climber_with_no_way_on_climbs_back_and_goes_another_way() {
    let r = suite_case(88, "two-arm", 1);
    assert!(r.finished, "{r:?}");
    assert!(r.climbed_back >= 1, "{r:?}");
    assert_eq!(r.touches, 0, "{r:?}");
    assert!(
        r.longest_without_progress <= NO_PROGRESS_LIMIT + 2.0,
        "{r:?}"
    );
    let step = r.pose.as_ref().unwrap().max_joint_step;
    assert!(step <= 3.0, "a joint jumped {step:.2} in a tick");
}

/// A torso shift that passes the neck close by the holding hand spins the arm round the
/// hand faster than a limb may move in a tick, and stopped short every time: on generated
/// wall 56 (down, seed 1) a two-arm climber hanging from one hand stalled five times and
/// was stuck. Such shifts are refused when planned, and it finishes with none stopped.
#[test]
fn shifts_are_planned_so_that_a_holding_arm_never_spins_round_its_hand() {
    let r = suite_case(56, "two-arm", 1);
    assert!(r.finished, "{r:?}");
    assert_eq!(r.aborted_moves, 0, "{r:?}");
}
