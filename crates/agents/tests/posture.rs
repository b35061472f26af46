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

/// The mean lean of a four-limb climber's torso over a climb of generated wall `wall`, in
/// degrees: positive with the neck right of the hips.
fn mean_lean(wall: usize) -> f32 {
    let four = bodies(14.0)
        .into_iter()
        .find(|b| b.name == "four-limb")
        .unwrap();
    let scenario = with_body(&generate(&wall_params(wall, 14.0)).unwrap(), &four);
    let mut world = World::new(scenario, 1).unwrap();
    let (mut sum, mut ticks) = (0.0, 0);
    while !world.is_over() && world.time() < 600.0 {
        world.tick();
        let body = world.agents()[0].body();
        let axis = body.neck - body.tail;
        sum += axis.x.atan2(axis.y).to_degrees();
        ticks += 1;
    }
    assert!(world.agents()[0].finished(), "wall {wall}");
    sum / ticks as f32
}

/// The torso leans with the climb: on bare rock a traverse leads with the neck (left on
/// a climb to the left, right on one to the right), where a climb straight up hangs
/// nearly upright. Before, every one of these climbs kept the torso upright on a
/// traverse (0 degrees).
#[test]
fn the_torso_leans_with_a_traverse() {
    let (up, left, right) = (mean_lean(0), mean_lean(18), mean_lean(27));
    let at = format!("up {up:.1}, left {left:.1}, right {right:.1} degrees");
    assert!(left < -10.0, "{at}");
    assert!(right > 10.0, "{at}");
    assert!(up.abs() < 8.0, "{at}");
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
            // of ticks crossing, 88% to 100% bent inwards. A deliberate cross-through
            // (the moving hand reaching past the staying one) is counted apart.
            assert!(p.fraction(p.crossing) <= 0.01, "crossing: {at}");
            assert!(p.cross_through + p.crossing <= p.ticks, "{at}");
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

/// The four-limb wall's text with `limits` added to the climber's body.
fn four_limb_with(limits: &str) -> String {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/walls/four-limb.ron");
    let text = std::fs::read_to_string(path).unwrap();
    let body = "leg_offset: (5, 5))";
    assert!(
        text.contains(body),
        "the wall's body is as this test expects"
    );
    text.replacen(body, &format!("leg_offset: (5, 5), limits: {limits})"), 1)
}

/// A body's `limits` in the wall file replace the human ranges of the joints it names and
/// keep the others; the climber's limbs carry them while it climbs (beyond them only on a
/// relaxed hop), and the file saves them back.
#[test]
fn a_body_sets_its_own_joint_ranges_in_the_wall_file() {
    use agents::{BodySpec, JointRanges, LimbRole, Side, anatomical_limits};
    let text = four_limb_with("(elbow: Some((0, 90)), knee: Some((-20, 120)))");
    let scenario = Scenario::from_ron(&text, "four-limb.ron").unwrap();
    let BodySpec::FourLimb { limits, .. } = &scenario.agents[0].body else {
        panic!("a four-limb body");
    };
    let want = JointRanges {
        elbow: Some((0.0, 90.0)),
        knee: Some((-20.0, 120.0)),
        ..JointRanges::default()
    };
    assert_eq!(*limits, want);
    let saved = scenario.to_ron().unwrap();
    assert!(saved.contains("limits"), "the ranges are saved: {saved}");
    assert_eq!(Scenario::from_ron(&saved, "saved.ron").unwrap(), scenario);
    // A body left human saves no `limits`.
    let plain = common::wall("four-limb.ron");
    assert!(!plain.to_ron().unwrap().contains("limits"));

    let mut world = World::new(scenario, 1).unwrap();
    let roles = [
        LimbRole::Arm(Side::Left),
        LimbRole::Arm(Side::Right),
        LimbRole::Leg(Side::Left),
        LimbRole::Leg(Side::Right),
    ];
    let mut held = 0;
    for _ in 0..1200 {
        world.tick();
        let body = world.agents()[0].body();
        for (limb, role) in body.limbs.iter().zip(roles) {
            let ranges = want.limits(role, 2);
            assert_eq!(limb.anatomy, ranges, "{role:?} carries the file's ranges");
            // The shoulder and hip stay human.
            assert_eq!(limb.anatomy[0], anatomical_limits(role, 2)[0]);
            if body.is_relaxed() {
                continue;
            }
            held += 1;
            let fold = limb.chain.angles()[1].abs();
            let max = if role.is_leg() { 120.0 } else { 90.0 };
            assert!(
                fold <= f32::to_radians(max) + 1e-4,
                "{role:?} folds {:.1} degrees, past {max}",
                fold.to_degrees()
            );
        }
    }
    assert!(held > 1000, "the limits held in {held} limb-ticks");
}

/// Bad ranges are refused naming the joint, the value and where in the file.
#[test]
fn bad_joint_ranges_are_refused_by_name() {
    for (limits, what) in [
        ("(elbow: Some((90, 10)))", "body.limits.elbow"),
        ("(knee: Some((-200, 10)))", "body.limits.knee"),
        ("(shoulder: Some((0, inf)))", "body.limits.shoulder"),
        ("(hip: Some((-400, 0)))", "body.limits.hip"),
    ] {
        let err = Scenario::from_ron(&four_limb_with(limits), "four-limb.ron")
            .expect_err(limits)
            .to_string();
        assert!(err.contains(what), "{limits}: {err}");
        assert!(err.contains("climber"), "names the climber: {err}");
    }
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/walls/two-arm.ron"),
    )
    .unwrap()
    .replacen(
        "neck_offset: 18)",
        "neck_offset: 18, limits: (knee: Some((0, 90))))",
        1,
    );
    let err = Scenario::from_ron(&text, "two-arm.ron")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("body.limits.knee") && err.contains("has none"),
        "{err}"
    );
    let typo = four_limb_with("(elbw: Some((0, 90)))");
    let err = Scenario::from_ron(&typo, "four-limb.ron")
        .unwrap_err()
        .to_string();
    assert!(err.contains("elbw"), "{err}");
}

/// Every swing eases in and out, and no joint turns faster than the swing's speed limit
/// (`limb_speed`, times the wind's push of at most 1.7, a second); the neck moves no faster
/// than `body_speed` in a torso shift.
#[test]
fn moves_ease_in_and_out_under_the_speed_limits() {
    use agents::{Phase, TICK};
    for file in ["four-limb.ron", "two-arm.ron", "worm.ron"] {
        let scenario = common::wall(file);
        let tuning = scenario.agents[0].tuning;
        let mut world = World::new(scenario, 2).unwrap();
        let (limb_limit, body_limit) = (
            tuning.limb_speed * 1.7 * TICK + 1e-4,
            tuning.body_speed * TICK + 1e-4,
        );
        // Per swing: the joint steps of its ticks.
        let mut swings: Vec<Vec<f32>> = Vec::new();
        let mut last_swing = None;
        while !world.is_over() && world.time() < 300.0 {
            let before = world.agents()[0].body().clone();
            world.tick();
            let a = &world.agents()[0];
            match a.phase() {
                Phase::Limb { limb, .. } => {
                    let (from, to) = (
                        before.limbs[*limb].chain.angles(),
                        a.body().limbs[*limb].chain.angles(),
                    );
                    let step = from
                        .iter()
                        .zip(to)
                        .map(|(x, y)| ik::wrap_angle(y - x).abs())
                        .fold(0.0, f32::max);
                    assert!(
                        step <= limb_limit,
                        "{file}: a joint turned {step} in a tick"
                    );
                    if last_swing != Some(*limb) {
                        swings.push(Vec::new());
                    }
                    swings.last_mut().unwrap().push(step);
                    last_swing = Some(*limb);
                }
                Phase::Shift { .. } => {
                    let moved = before.neck.distance(a.body().neck);
                    assert!(
                        moved <= body_limit,
                        "{file}: the neck moved {moved} in a tick"
                    );
                    last_swing = None;
                }
                _ => last_swing = None,
            }
        }
        assert!(world.agents()[0].finished(), "{file} finishes");
        // A long swing starts slow, speeds up and slows down again.
        let long: Vec<&Vec<f32>> = swings.iter().filter(|s| s.len() >= 20).collect();
        assert!(long.len() >= 3, "{file}: {} long swings", long.len());
        for s in long {
            let top = s.iter().copied().fold(0.0, f32::max);
            assert!(
                s[0] < 0.25 * top,
                "{file}: a swing starts at {} of {top}",
                s[0]
            );
        }
    }
}

/// Every point of a body that moves: neck, hips, every joint and free end.
fn body_points(body: &agents::Body) -> Vec<glam::Vec2> {
    let mut out = vec![body.neck, body.tail];
    for l in &body.limbs {
        out.extend(l.chain.joint_positions());
    }
    out
}

/// A fall after a slip is continuous: from the slip until the hand regrips a lower hold,
/// no point of the body moves more than `fall_speed` in a tick, the landing included (no
/// joint teleports onto the hold), so a drop takes the ticks its length needs.
#[test]
fn a_fall_after_a_slip_is_continuous() {
    let bodies = bodies(14.0);
    let mut climbs: Vec<(String, Scenario, u64)> = (1..=3)
        .map(|seed| {
            (
                "slippery.ron".to_owned(),
                common::wall("slippery.ron"),
                seed,
            )
        })
        .collect();
    for i in [4, 13, 22] {
        let wall = generate(&wall_params(i, 14.0)).unwrap();
        for body in bodies
            .iter()
            .filter(|b| b.name == "two-arm" || b.name == "four-limb")
        {
            climbs.push((format!("wall {i} {}", body.name), with_body(&wall, body), 1));
        }
    }
    let mut falls = 0;
    for (name, scenario, seed) in climbs {
        let mut world = World::new(scenario, seed).unwrap();
        let n = world.agents().len();
        let mut last: Vec<Vec<glam::Vec2>> = world
            .agents()
            .iter()
            .map(|a| body_points(a.body()))
            .collect();
        let mut falling = vec![false; n];
        let mut ticks = vec![0u32; n];
        while !world.is_over() && world.time() < 300.0 {
            world.tick();
            for (i, a) in world.agents().iter().enumerate() {
                let now = body_points(a.body());
                if falling[i] {
                    let limit = a.spec().tuning.fall_speed * agents::TICK;
                    let step = last[i]
                        .iter()
                        .zip(&now)
                        .map(|(p, q)| p.distance(*q))
                        .fold(0.0, f32::max);
                    assert!(
                        step <= limit * 1.001 + 1e-3,
                        "{name} seed {seed}, {} at {:.2} s: a point moved {step} in a tick of its fall (at most {limit})",
                        a.name(),
                        world.time()
                    );
                    ticks[i] += 1;
                }
                let still = matches!(a.phase(), agents::Phase::Fall { .. });
                if falling[i] && !still {
                    falls += 1;
                    assert!(ticks[i] >= 2, "{name}: a fall of one tick");
                }
                if !falling[i] {
                    ticks[i] = 0;
                }
                falling[i] = still;
                last[i] = now;
            }
        }
    }
    assert!(falls >= 3, "only {falls} falls were watched");
}

/// Over close-set holds (walls whose roadmap samples its own holds, a few units apart) a
/// hand passes holds along the route to one an easy reach away, out on its own side: the
/// hands climb apart, the right one right of the left, not bunched over the head.
#[test]
fn hands_climb_apart_on_their_own_sides_over_close_set_holds() {
    for file in ["four-limb.ron", "two-arm.ron"] {
        let mut world = World::new(common::wall(file), 1).unwrap();
        let (mut ticks, mut apart, mut own) = (0u32, 0.0f32, 0u32);
        while !world.is_over() && world.time() < 300.0 {
            world.tick();
            let body = world.agents()[0].body();
            let (Some(agents::Grip::Hold(l)), Some(agents::Grip::Hold(r))) =
                (body.limbs[0].grip, body.limbs[1].grip)
            else {
                continue;
            };
            let (Some(pl), Some(pr)) = (world.roadmap().position(l), world.roadmap().position(r))
            else {
                continue;
            };
            let up = (body.neck - body.tail)
                .try_normalize()
                .unwrap_or(glam::Vec2::Y);
            let right = glam::Vec2::new(up.y, -up.x);
            let d = (pr - pl).dot(right) / body.limbs[0].chain.reach();
            ticks += 1;
            apart += d;
            own += u32::from(d > 0.05);
        }
        assert!(world.agents()[0].finished(), "{file} finishes");
        let (mean, share) = (apart / ticks as f32, own as f32 / ticks as f32);
        // Before, with each hand on the route's next hold: 0.04 and 0.34 on the four-limb
        // wall, -0.004 and 0.03 on the two-arm wall; now 0.10 and 0.61, 0.20 and 0.80.
        assert!(
            mean >= 0.08 && share >= 0.5,
            "{file}: hands apart {mean} of the reach, on their own sides in {share}"
        );
    }
}

/// A hand hop with no uncrossed way is given up while another route is left. On a dense
/// generated wall (wall 3: dense, up, seed 1) the two-arm and four-limb climbers crossed
/// their limbs in 11.1% and 20.4% of ticks, a hand holding across the neck while the
/// other reached past it; routing round those hops they cross in none (outside two
/// deliberate cross-throughs of the four-limb climber, counted apart).
#[test]
fn climbers_route_round_hops_with_no_uncrossed_way() {
    let wall = generate(&wall_params(3, 14.0)).unwrap();
    for body in bodies(14.0)
        .iter()
        .filter(|b| b.name == "two-arm" || b.name == "four-limb")
    {
        let (finished, stats) = climb(with_body(&wall, body), 1, 600.0);
        assert!(finished, "{} finishes", body.name);
        let (_, p) = &stats[0];
        let crossing = p.fraction(p.crossing);
        assert!(
            crossing <= 0.01,
            "{}: limbs crossing in {:.1}% of ticks",
            body.name,
            100.0 * crossing
        );
    }
}
