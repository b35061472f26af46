//! Determinism, slips, energy, wind, races and bad scenario files.

// The helpers below unwrap like the tests they serve: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use agents::{AgentError, EventKind, Phase, Scenario, World};

mod common;
use common::wall;

fn run(mut world: World, limit: f32) -> (World, Vec<agents::Event>, String) {
    let mut events = Vec::new();
    let mut trace = String::new();
    while !world.is_over() && world.time() < limit {
        world.tick();
        world.write_trace(&mut trace);
        events.extend(world.drain_events());
    }
    (world, events, trace)
}

#[test]
fn same_scenario_and_seed_give_the_same_trace() {
    for file in ["four-limb.ron", "slippery.ron", "windy.ron", "race.ron"] {
        let (_, _, a) = run(World::new(wall(file), 7).unwrap(), 60.0);
        let (_, _, b) = run(World::new(wall(file), 7).unwrap(), 60.0);
        assert!(!a.is_empty());
        assert!(a == b, "{file}: two runs differ");
    }
}

#[test]
fn different_seeds_give_different_slips() {
    let slips = |seed| {
        let (_, events, _) = run(World::new(wall("slippery.ron"), seed).unwrap(), 200.0);
        events
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::Slip { hold, .. } => Some(hold),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    let all: Vec<Vec<planner::MilestoneId>> = (1..=4).map(slips).collect();
    assert!(all.iter().any(|s| !s.is_empty()));
    assert!(all.windows(2).any(|w| w[0] != w[1]), "{all:?}");
}

#[test]
fn frame_rate_does_not_change_the_motion() {
    let snapshot = |dt: f32| {
        let mut world = World::new(wall("four-limb.ron"), 3).unwrap();
        let mut seen = std::collections::BTreeMap::new();
        while world.time() < 20.0 {
            world.step(dt);
            let mut t = String::new();
            world.write_trace(&mut t);
            seen.insert(world.ticks(), t);
        }
        seen
    };
    let slow = snapshot(1.0 / 24.0);
    let fast = snapshot(1.0 / 144.0);
    let mut common = 0;
    for (tick, state) in &slow {
        if let Some(other) = fast.get(tick) {
            assert_eq!(state, other, "tick {tick}");
            common += 1;
        }
    }
    assert!(common > 100);
}

#[test]
fn a_climber_that_slipped_never_grabs_that_hold_again_and_still_finishes() {
    let mut slipped_any = false;
    for seed in 1..=6 {
        let (world, events, _) = run(World::new(wall("slippery.ron"), seed).unwrap(), 500.0);
        for (i, a) in world.agents().iter().enumerate() {
            assert!(a.finished(), "seed {seed}: {} did not finish", a.name());
            let mut bad = Vec::new();
            for e in events.iter().filter(|e| e.agent == i) {
                match e.kind {
                    EventKind::Slip { hold, .. } => {
                        slipped_any = true;
                        bad.push(hold);
                    }
                    EventKind::Grab { hold, .. } if bad.contains(&hold) => {
                        panic!(
                            "seed {seed}: {} grabbed {hold} again after slipping on it",
                            a.name()
                        );
                    }
                    _ => {}
                }
            }
            assert!(bad.iter().all(|h| world.is_slippery(*h)));
            assert_eq!(a.stats().slips as usize, bad.len());
        }
    }
    assert!(slipped_any);
}

#[test]
fn energy_drains_forces_rests_and_can_be_set_or_switched_off() {
    let (world, events, _) = run(World::new(wall("four-limb.ron"), 1).unwrap(), 500.0);
    let a = &world.agents()[0];
    assert!(a.stats().rests >= 1);
    assert!(a.stats().min_energy <= a.spec().tuning.rest_threshold + 1e-3);
    let first_rest = events
        .iter()
        .position(|e| e.kind == EventKind::RestStart)
        .unwrap();
    let moves_before = events[..first_rest]
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Release { .. }))
        .count();
    // 5% of the current energy per move: 100 * 0.95^n <= 5 after 59 moves.
    assert_eq!(moves_before, 59);
    assert!(events.iter().any(|e| e.kind == EventKind::RestEnd));

    let mut tireless = wall("four-limb.ron");
    tireless.agents[0].tuning.energy_enabled = false;
    let (world, _, _) = run(World::new(tireless, 1).unwrap(), 500.0);
    assert_eq!(world.agents()[0].stats().rests, 0);
    assert!((world.agents()[0].energy() - 100.0).abs() < 1e-6);

    let mut world = World::new(wall("four-limb.ron"), 1).unwrap();
    world.set_energy(0, 4.0).unwrap();
    let before = world.agents()[0].color();
    for _ in 0..120 {
        world.tick();
    }
    assert_eq!(
        world.agents()[0].phase(),
        &Phase::Rest,
        "set below the threshold: rests at its next move"
    );
    // The colour follows energy: at 4 of 100 it is nearly the tired red.
    let full = agents::energy_color([0.2, 0.5, 0.95], 1.0);
    assert!(
        (full[0] - 0.2).abs() < 1e-6 && before[0] > 0.8 && before[2] < 0.2,
        "{before:?}"
    );
    assert!(world.set_energy(0, f32::NAN).is_err());
    assert_eq!(
        world.set_energy(5, 1.0).unwrap_err(),
        AgentError::UnknownAgent(5)
    );
}

#[test]
fn moves_against_the_wind_are_slower() {
    let finish_time = |direction: f32| {
        let mut s = wall("sideways.ron");
        s.wind.strength = 0.8;
        s.wind.direction = direction;
        s.agents[0].tuning.energy_enabled = false;
        let (world, _, _) = run(World::new(s, 1).unwrap(), 500.0);
        world.agents()[0].stats().finish_seconds.unwrap()
    };
    let with = finish_time(0.0);
    let against = finish_time(std::f32::consts::PI);
    assert!(
        against > with * 1.1,
        "with the wind {with:.1}s, against {against:.1}s"
    );
}

#[test]
fn a_race_has_standings_and_a_winner() {
    let (world, events, _) = run(World::new(wall("race.ron"), 1).unwrap(), 500.0);
    let standings = world.standings();
    assert_eq!(standings.len(), 2);
    let winner = world.winner().unwrap();
    assert_eq!(standings[0], winner);
    let times: Vec<f32> = standings
        .iter()
        .map(|&i| world.agents()[i].stats().finish_seconds.unwrap())
        .collect();
    assert!(times[0] <= times[1]);
    let finishes: Vec<usize> = events
        .iter()
        .filter(|e| e.kind == EventKind::Finish)
        .map(|e| e.agent)
        .collect();
    assert_eq!(finishes[0], winner);
}

#[test]
fn the_two_link_configuration_space_is_exposed() {
    let mut world = World::new(wall("closed-form-2link.ron"), 1).unwrap();
    let mut saw_goal = false;
    for _ in 0..600 {
        world.tick();
        let (now, goal) = world.agents()[0].configuration().unwrap();
        assert!(now.iter().all(|x| x.is_finite()));
        saw_goal |= goal.is_some();
    }
    assert!(saw_goal);
    assert!(
        World::new(wall("four-limb.ron"), 1).unwrap().agents()[0]
            .configuration()
            .is_none()
    );
}

#[test]
fn scenarios_round_trip_through_ron() {
    let s = wall("race.ron");
    let text = s.to_ron().unwrap();
    assert_eq!(Scenario::from_ron(&text, "again.ron").unwrap(), s);
    let dir = std::env::temp_dir().join(format!("stick-solo-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("saved.ron");
    s.save(&path).unwrap();
    assert_eq!(Scenario::load(&path).unwrap(), s);
    assert!(!dir.join("saved.ron.tmp").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

const GOOD: &str = r#"(
    version: 1,
    name: "t",
    bounds: (min: (-50, -50), max: (50, 50)),
    holds: [(pos: (0, -40)), (pos: (0, -30)), (pos: (0, -20), kind: Finish)],
    obstacles: [Circle(center: (30, 30), radius: 5, margin: 1)],
    roadmap: (max_edge: 12),
    agents: [(name: "a", body: Cartwheel(links: [6, 6]), start: (0, -40))],
)"#;

#[test]
fn bad_files_give_their_own_clear_messages() {
    assert!(Scenario::from_ron(GOOD, "good.ron").is_ok());
    let cases: Vec<(String, &str)> = vec![
        (
            GOOD.replace("version: 1", "version: 9"),
            "version 9 is unsupported; this build reads version 1",
        ),
        (
            GOOD.replace("(pos: (0, -20), kind: Finish)", "(pos: (0, -20))"),
            "no finish hold",
        ),
        (
            GOOD.replace("(pos: (0, -30))", "(pos: (0, -30), kind: Finish)"),
            "2 finish holds",
        ),
        (
            GOOD.replace("start: (0, -40)", "start: (5, 5)"),
            "agent 'a': start (5.0, 5.0) is not one of the holds",
        ),
        (
            GOOD.replace("body: Cartwheel", "solver: \"newton\", body: Cartwheel"),
            "good.ron:8:35: unknown solver `newton`",
        ),
        (
            GOOD.replace("links: [6, 6]", "links: [6, 0]"),
            "agent 'a': body.links has link 1 of length 0",
        ),
        (
            GOOD.replace("links: [6, 6]", "links: []"),
            "agent 'a': body.links has no links",
        ),
        (
            GOOD.replace(
                "body: Cartwheel(links: [6, 6])",
                "body: Cartwheel(links: [3, 3, 3]), solver: \"closed_form\"",
            ),
            "agent 'a': solver closed_form needs 2-link limbs",
        ),
        (
            GOOD.replace("radius: 5", "radius: -5"),
            "obstacle 0: circle radius -5",
        ),
        (
            GOOD.replace("margin: 1", "margin: -1"),
            "obstacle 0: obstacle margin -1",
        ),
        (
            GOOD.replace("center: (30, 30), radius: 5", "center: (0, -40), radius: 2"),
            "agent 'a': start (0.0, -40.0) is inside obstacle 0",
        ),
        (
            GOOD.replace(
                "agents: [(name",
                "agents: [(name: \"a\", body: Worm(links: [6, 6]), start: (0, -40)), (name",
            ),
            "agent 'a': the name is used twice",
        ),
        (
            GOOD.replace(
                "(pos: (0, -20), kind: Finish)",
                "(pos: (0, 40), kind: Finish)",
            ),
            "",
        ),
        (
            GOOD.replace("name: \"t\",", "name: \"t\", colour: 3,"),
            "good.ron:3:",
        ),
        (
            GOOD.replace("holds: [", "holds: [(pos: (0, x)),"),
            "good.ron:5:",
        ),
        (GOOD.replace("max: (50, 50)", "max: (-60, 50)"), "bounds"),
        (
            GOOD.replace(
                "min: (-50, -50), max: (50, 50)",
                "min: (-2e38, -50), max: (2e38, 50)",
            ),
            "bounds (-2e38, -50) to (2e38, 50) reach past ±1000000, the largest coordinate",
        ),
        (
            GOOD.replace("center: (30, 30)", "center: (0, 1e30)"),
            "obstacle 0: (0, 1e30) lies far outside the bounds (-50, -50) to (50, 50)",
        ),
        (
            GOOD.replace("links: [6, 6]", "links: [6, 3e38]"),
            "agent 'a': body.links reaches 3e38, more than the wall's diagonal 141.4",
        ),
        (
            GOOD.replace(
                "links: [6, 6]",
                &format!("links: [{}]", ["1"; 33].join(", ")),
            ),
            "agent 'a': body.links has 33 links; a limb has at most 32",
        ),
        (
            GOOD.replace(
                "roadmap: (max_edge: 12)",
                "roadmap: (samples: 1000000, min_spacing: 0, min_edge: 3, max_edge: 7, extra_edges: true)",
            ),
            "roadmap: with extra_edges, about 7.7e9 edges (about 1000003 milestones, each within max_edge 7 of 15394 others)",
        ),
        (
            GOOD.replace("center: (30, 30)", "center: (NaN, 30)"),
            "obstacle 0: circle centre (NaN, 30) is not finite",
        ),
        (
            GOOD.replace("radius: 5,", "radius: 1e9,"),
            "obstacle 0: size 1e9 is larger than the wall's diagonal 141.4",
        ),
        (
            GOOD.replace(
                "start: (0, -40))",
                "start: (0, -40), color: Some((5, -1, NaN)))",
            ),
            "agent 'a': color (5, -1, NaN) must have each part from 0 to 1",
        ),
        (
            GOOD.replace("(pos: (0, -30))", "(pos: (NaN, -30))"),
            "hold 1: pos (NaN, -30.0) is not finite",
        ),
        (
            GOOD.replace(
                "roadmap: (max_edge: 12)",
                "roadmap: (max_edge: 12, samples: 99999999999)",
            ),
            "more than the 1000000",
        ),
        (
            GOOD.replace(
                "roadmap: (max_edge: 12)",
                "roadmap: (max_edge: 12, min_edge: 20)",
            ),
            "edge length range [20, 12] is empty",
        ),
        (
            GOOD.replace("start: (0, -40))", "start: (0, -40), energy: inf)"),
            "agent 'a': energy inf must be above 0 and at most 1000000",
        ),
        (
            GOOD.replace(
                "start: (0, -40))",
                "start: (0, -40), tuning: (limb_speed: 0))",
            ),
            "agent 'a': tuning.limb_speed 0",
        ),
        (
            GOOD.replace("version: 1,", "version: 1, slip_probability: 2,"),
            "slip_probability 2 must be between 0 and 1",
        ),
        (
            GOOD.replace("links: [6, 6]", "links: [12]"),
            "agent 'a': no route its body can climb from (0.0, -40.0) to the finish; the move nearest the finish it cannot make is (0.0, -40.0) to (0.0, -30.0): the hop is 10.0 long and the links fold no nearer than 12.0",
        ),
        (
            GOOD.replace("links: [6, 6]", "links: [3, 3]"),
            "agent 'a': no route its body can climb from (0.0, -40.0) to the finish; the move nearest the finish it cannot make is (0.0, -40.0) to (0.0, -30.0): the hop is 10.0 long and the body reaches 6.0",
        ),
        (
            GOOD.replace(
                "agents: [(name: \"a\", body: Cartwheel(links: [6, 6]), start: (0, -40))]",
                "agents: []",
            ),
            "no agents",
        ),
    ];
    for (text, expected) in cases {
        let err = Scenario::from_ron(&text, "good.ron").and_then(|s| World::new(s, 1).map(|_| ()));
        let message = err.expect_err(&format!("accepted: {text}")).to_string();
        let expected = if expected.is_empty() {
            "agent 'a': no route from its start hold"
        } else {
            expected
        };
        assert!(
            message.contains(expected),
            "expected `{expected}` in `{message}`"
        );
    }
    let missing = Scenario::load("/nonexistent/wall.ron").unwrap_err();
    assert!(missing.to_string().starts_with("/nonexistent/wall.ron: "));
}

#[test]
fn long_serial_bodies_climb_as_cartwheels_and_worms() {
    for (body, links, length) in [
        ("Cartwheel", 20, "1.5"),
        ("Worm", 20, "1.5"),
        ("Cartwheel", 2, "6"),
    ] {
        let lengths = vec![length; links].join(", ");
        let text = format!(
            r#"(
                version: 1,
                name: "long",
                bounds: (min: (-60, -60), max: (60, 60)),
                holds: [(pos: (0, -50)), (pos: (5, 50), kind: Finish)],
                roadmap: (samples: 600, min_spacing: 3, min_edge: 2, max_edge: 9, seed: 4),
                agents: [(name: "n", body: {body}(links: [{lengths}]), solver: "fabrik", start: (0, -50))],
            )"#
        );
        let (world, _, _) = run(
            World::new(Scenario::from_ron(&text, "long.ron").unwrap(), 1).unwrap(),
            500.0,
        );
        let a = &world.agents()[0];
        assert!(
            a.finished(),
            "{body} of {links}: {:?} {:?}",
            a.phase(),
            a.stats()
        );
        assert_eq!(a.body().limbs[0].chain.len(), links);
    }
}

#[test]
fn human_like_bodies_have_a_head_above_the_neck() {
    let world = World::new(wall("four-limb.ron"), 1).unwrap();
    let body = world.agents()[0].body();
    let head = body.head().unwrap();
    assert!(head.y > body.neck.y && body.neck.y > body.tail.y);
    assert!(
        World::new(wall("worm.ron"), 1).unwrap().agents()[0]
            .body()
            .head()
            .is_none()
    );
}

#[test]
fn a_slip_keeps_the_route_before_it_and_the_new_route_avoids_the_hold() {
    let mut world = World::new(wall("slippery.ron"), 1).unwrap();
    assert!(world.agents()[0].route_before_slip().is_empty());
    while world.time() < 300.0 && !world.is_over() {
        world.tick();
        let slip = world.drain_events().into_iter().find_map(|e| match e.kind {
            EventKind::Slip { at, .. } => Some(at),
            _ => None,
        });
        if let Some(at) = slip {
            let a = &world.agents()[0];
            let before = a.route_before_slip();
            assert!(before.len() >= 2, "the route before the slip is kept");
            assert!(
                before.iter().any(|p| p.distance(at) < 1e-4),
                "it ran through the slippery hold"
            );
            let after = a.planned_path(world.roadmap()).unwrap();
            assert!(
                after
                    .milestones
                    .iter()
                    .all(|&m| world.roadmap().position(m).unwrap().distance(at) > 1e-4),
                "the repaired route avoids it"
            );
            return;
        }
    }
    panic!("no slip on slippery.ron with seed 1");
}

#[test]
fn limits_hold_at_their_edges() {
    // Bounds right at the largest coordinate are fine; a hair past, refused.
    let at_edge = GOOD.replace(
        "min: (-50, -50), max: (50, 50)",
        "min: (-1000000, -50), max: (1000000, 50)",
    );
    assert!(Scenario::from_ron(&at_edge, "edge.ron").is_ok());
    let past = GOOD.replace(
        "min: (-50, -50), max: (50, 50)",
        "min: (-1000001, -50), max: (50, 50)",
    );
    assert!(Scenario::from_ron(&past, "past.ron").is_err());
    // An obstacle one wall-width outside the bounds is fine; further, refused.
    let near = GOOD.replace("center: (30, 30)", "center: (150, 30)");
    assert!(Scenario::from_ron(&near, "near.ron").is_ok());
    let far = GOOD.replace("center: (30, 30)", "center: (151, 30)");
    assert!(Scenario::from_ron(&far, "far.ron").is_err());
    // A limb may reach across the wall's diagonal (141.4 here), not further; 32 links.
    let reach = |links: &str| GOOD.replace("links: [6, 6]", &format!("links: [{links}]"));
    assert!(Scenario::from_ron(&reach("70, 71"), "r.ron").is_ok());
    assert!(Scenario::from_ron(&reach("70, 72"), "r.ron").is_err());
    assert!(Scenario::from_ron(&reach(&["1"; 32].join(", ")), "r.ron").is_ok());
    // Colours from 0 to 1, ends included.
    let c = |col: &str| {
        GOOD.replace(
            "start: (0, -40))",
            &format!("start: (0, -40), color: Some({col}))"),
        )
    };
    assert!(Scenario::from_ron(&c("(0, 1, 0.5)"), "c.ron").is_ok());
    assert!(Scenario::from_ron(&c("(0, 1.001, 0.5)"), "c.ron").is_err());
    // Energy up to a million; the rest threshold below it.
    let agent =
        |extra: &str| GOOD.replace("start: (0, -40))", &format!("start: (0, -40), {extra})"));
    let ok = |text: String| Scenario::from_ron(&text, "t.ron").is_ok();
    assert!(ok(agent("energy: 1000000")));
    assert!(!ok(agent("energy: 1000001")));
    assert!(ok(agent("energy: 10, tuning: (rest_threshold: 9.99)")));
    assert!(!ok(agent("energy: 10, tuning: (rest_threshold: 10)")));
    // Each tuning value at its edge and a hair past (the wall's diagonal is 141.42).
    let tuning = |field: &str, x: &str| agent(&format!("tuning: ({field}: {x})"));
    for (field, edge, past) in [
        ("limb_speed", "60", "60.01"),
        ("body_speed", "8485", "8486"),
        ("fall_speed", "8485", "8486"),
        ("tired_speed", "1", "1.001"),
        ("recovery", "1000000", "1000001"),
        ("move_cost", "0.999", "1"),
        ("slip_drop", "141.4", "141.5"),
        ("sway", "0", "-0.001"),
        ("limb_speed", "0.001", "0"),
    ] {
        assert!(ok(tuning(field, edge)), "{field}: {edge} refused");
        let e = Scenario::from_ron(&tuning(field, past), "t.ron").unwrap_err();
        assert!(
            e.to_string().contains(&format!("tuning.{field} ")),
            "{field}: {past}: {e}"
        );
    }
    // Samples up to a million; slip probability 0 to 1.
    let samples = |n: &str| {
        GOOD.replace(
            "roadmap: (max_edge: 12)",
            &format!("roadmap: (max_edge: 12, samples: {n})"),
        )
    };
    assert!(ok(samples("1000000")));
    assert!(!ok(samples("1000001")));
    let slips = |p: &str| {
        GOOD.replace(
            "agents: [",
            &format!("slip_probability: {p},\n    agents: ["),
        )
    };
    assert!(ok(slips("1")) && ok(slips("0")));
    assert!(!ok(slips("1.001")) && !ok(slips("-0.001")));
    // A two-arm neck and a four-limb body up to the wall's diagonal, 141.42.
    let two_arm = |neck: &str| {
        GOOD.replace(
            "body: Cartwheel(links: [6, 6])",
            &format!("body: TwoArm(arm: [6, 6], neck_offset: {neck})"),
        )
    };
    assert!(ok(two_arm("141.4")));
    assert!(!ok(two_arm("141.5")));
    let four_limb = |body: &str, legs: &str| {
        GOOD.replace(
            "body: Cartwheel(links: [6, 6])",
            &format!("body: FourLimb(arm: [6, 6], leg: [6, 6], body: {body}, neck_offset: 3, leg_offset: ({legs}))"),
        )
    };
    assert!(ok(four_limb("141.4", "3, 3")));
    assert!(!ok(four_limb("141.5", "3, 3")));
    assert!(ok(four_limb("10", "141.4, 3")));
    assert!(!ok(four_limb("10", "3, -141.5")));
    // Wind from 0 to 100.
    let wind = |w: &str| {
        GOOD.replace(
            "agents: [",
            &format!("wind: (strength: {w}, gusts: {w}),\n    agents: ["),
        )
    };
    assert!(ok(wind("100")));
    assert!(!ok(wind("100.01")));
    // At most 100,000 climbers, each name once.
    let mut s = Scenario::from_ron(GOOD, "good.ron").unwrap();
    let a = s.agents[0].clone();
    s.agents = (0..=agents::scenario::MAX_AGENTS)
        .map(|i| agents::AgentSpec {
            name: format!("c{i}"),
            ..a.clone()
        })
        .collect();
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("100001 agents is more than the 100000"), "{e}");
    s.agents.pop();
    assert!(s.validate().is_ok());
}

#[test]
fn a_file_starting_with_a_byte_order_mark_reads() {
    let text = format!("\u{feff}{GOOD}");
    assert_eq!(
        Scenario::from_ron(&text, "bom.ron").unwrap(),
        Scenario::from_ron(GOOD, "good.ron").unwrap()
    );
}

#[test]
fn a_climber_that_starts_on_the_finish_is_done_at_tick_zero() {
    let text = GOOD.replace("start: (0, -40))", "start: (0, -20))");
    let world = World::new(Scenario::from_ron(&text, "t.ron").unwrap(), 1).unwrap();
    assert!(world.is_over());
    assert!(world.agents()[0].finished());
    assert_eq!(world.agents()[0].stats().finish_seconds, Some(0.0));
}
