//! Live edits: holds, obstacles, bodies and solvers change while climbers climb, and
//! the routes are repaired without a restart.

#![allow(clippy::unwrap_used)]

use agents::{BodySpec, HoldKind, HoldSpec, ObstacleSpec, Scenario, World};
use glam::Vec2;
use ik::Solver;

const LADDER: &str = r#"(
    version: 1,
    name: "ladder",
    bounds: (min: (-20, -40), max: (20, 40)),
    holds: [(pos: (0, -30)), (pos: (0, -20)), (pos: (0, -10)), (pos: (0, 0)), (pos: (0, 10), kind: Finish), (pos: (-6, 19))],
    roadmap: (max_edge: 12),
    agents: [(name: "stick", body: Cartwheel(links: [6, 6]), solver: "fabrik", start: (0, -30))],
)"#;

fn ladder() -> World {
    World::new(Scenario::from_ron(LADDER, "ladder.ron").unwrap(), 1).unwrap()
}

fn route(world: &World) -> Option<Vec<Vec2>> {
    let path = world.agents()[0].planned_path(world.roadmap())?;
    Some(
        path.milestones
            .iter()
            .map(|&m| world.roadmap().position(m).unwrap())
            .collect(),
    )
}

#[track_caller]
fn says<T: std::fmt::Debug>(r: Result<T, agents::AgentError>, what: &str) {
    let e = r.unwrap_err().to_string();
    assert!(e.contains(what), "`{e}` should say `{what}`");
}

fn reloads(world: &World) {
    let text = world.scenario().to_ron().unwrap();
    let back = Scenario::from_ron(&text, "edited.ron").unwrap();
    assert_eq!(&back, world.scenario());
    World::new(back, 1).unwrap();
}

#[test]
fn an_obstacle_cuts_the_route_and_a_new_hold_reopens_it_without_a_restart() {
    let mut world = ladder();
    for _ in 0..30 {
        world.tick();
    }
    assert!(route(&world).is_some());
    let cut = world
        .add_obstacle(ObstacleSpec::Circle {
            center: (0.0, -15.0),
            radius: 2.0,
            margin: 0.5,
        })
        .unwrap();
    assert_eq!(cut, 0);
    assert!(
        route(&world).is_none(),
        "the ladder is cut between -20 and -10"
    );
    let detour = world
        .add_hold(HoldSpec {
            pos: (8.0, -15.0),
            kind: HoldKind::Normal,
        })
        .unwrap();
    let r = route(&world).unwrap();
    assert!(
        r.contains(&Vec2::new(8.0, -15.0)),
        "the route goes round by the new hold: {r:?}"
    );
    reloads(&world);
    while !world.is_over() && world.time() < 120.0 {
        world.tick();
    }
    assert!(
        world.agents()[0].finished(),
        "it climbs on to the finish: {:?} at {}",
        world.agents()[0].phase(),
        world.time()
    );
    // Taking the obstacle away again is also repaired in place.
    let removed = world.remove_obstacle(0).unwrap();
    assert!(matches!(removed, ObstacleSpec::Circle { .. }));
    assert!(world.scenario().obstacles.is_empty());
    assert_eq!(world.scenario().holds[detour].pos, (8.0, -15.0));
}

#[test]
fn edits_that_would_break_the_wall_are_refused_with_what_is_wrong() {
    let mut world = ladder();
    let before = world.scenario().clone();
    says(
        world.add_hold(HoldSpec {
            pos: (0.0, -20.0),
            kind: HoldKind::Normal,
        }),
        "same place",
    );
    says(
        world.add_hold(HoldSpec {
            pos: (99.0, 0.0),
            kind: HoldKind::Normal,
        }),
        "hold 6",
    );
    says(
        world.add_hold(HoldSpec {
            pos: (f32::NAN, 0.0),
            kind: HoldKind::Normal,
        }),
        "hold 6",
    );
    says(
        world.add_hold(HoldSpec {
            pos: (5.0, 5.0),
            kind: HoldKind::Finish,
        }),
        "finish",
    );
    says(world.remove_hold(4), "is the finish");
    says(world.remove_hold(0), "where agent 'stick' starts");
    says(
        world.remove_hold(17),
        "hold 17: does not exist; the wall has",
    );
    says(world.set_hold_kind(4, HoldKind::Normal), "is the finish");
    says(
        world.add_obstacle(ObstacleSpec::Circle {
            center: (0.0, 0.0),
            radius: 2.0,
            margin: 0.0,
        }),
        "cover hold 3",
    );
    says(
        world.add_obstacle(ObstacleSpec::Circle {
            center: (10.0, 0.0),
            radius: -2.0,
            margin: 0.0,
        }),
        "obstacle 0",
    );
    says(
        world.replace_obstacle(
            3,
            ObstacleSpec::Circle {
                center: (10.0, 0.0),
                radius: 2.0,
                margin: 0.0,
            },
        ),
        "obstacle 3: does not exist",
    );
    says(
        world.set_body(
            0,
            BodySpec::Cartwheel {
                links: vec![6.0, f32::INFINITY],
            },
        ),
        "agent 'stick'",
    );
    says(
        world.set_solver(0, ik::Solver::ClosedForm).and_then(|()| {
            world.set_body(
                0,
                BodySpec::Cartwheel {
                    links: vec![4.0; 3],
                },
            )
        }),
        "closed",
    );
    // Nothing refused changed the wall (the solver switch before the refused body stays).
    assert_eq!(world.scenario().holds, before.holds);
    assert_eq!(world.scenario().obstacles, before.obstacles);
    assert_eq!(world.agents()[0].body().limbs[0].chain.len(), 2);
    reloads(&world);
}

#[test]
fn moving_holds_keeps_starts_and_refuses_held_ones() {
    let mut world = ladder();
    // The start hold is gripped: it cannot move under the climber.
    let e = world.move_hold(0, (1.0, -31.0)).unwrap_err().to_string();
    assert!(e.contains("held by agent 'stick'"), "{e}");
    world.move_hold(5, (-8.0, 22.0)).unwrap();
    assert_eq!(
        world.roadmap().position(world.hold_milestone(5).unwrap()),
        Some(Vec2::new(-8.0, 22.0))
    );
    reloads(&world);
}

#[test]
fn a_new_finish_sends_the_climber_there() {
    let mut world = ladder();
    world.set_hold_kind(5, HoldKind::Finish).unwrap();
    assert_eq!(world.finish(), world.hold_milestone(5).unwrap());
    assert_eq!(world.scenario().holds[4].kind, HoldKind::Normal);
    reloads(&world);
    while !world.is_over() && world.time() < 120.0 {
        world.tick();
    }
    assert!(world.agents()[0].finished());
    let end = world.agents()[0].body().limbs[0].chain.end_effector();
    let base = world.agents()[0].body().limbs[0].chain.base();
    let finish = Vec2::new(-6.0, 19.0);
    assert!(
        end.distance(finish) < 0.5 || base.distance(finish) < 0.5,
        "it ends on the new finish"
    );
}

#[test]
fn a_new_body_and_solver_take_effect_live() {
    let mut world = ladder();
    for _ in 0..20 {
        world.tick();
    }
    world
        .set_body(
            0,
            BodySpec::Cartwheel {
                links: vec![4.0, 4.0, 4.0],
            },
        )
        .unwrap();
    world.set_solver(0, ik::Solver::Ccd).unwrap();
    assert_eq!(world.agents()[0].body().limbs[0].chain.len(), 3);
    assert_eq!(world.scenario().agents[0].solver, Solver::Ccd);
    while !world.is_over() && world.time() < 120.0 {
        world.tick();
    }
    assert!(world.agents()[0].finished());
    reloads(&world);
}
