//! Every shipped wall: every body reaches the finish, across seeds and every solver that

// The helpers below unwrap like the tests they serve: a failure is a test failure.
#![allow(clippy::unwrap_used)]
//! fits it, without a link ever passing through an obstacle.

use agents::{Scenario, World};
use ik::Solver;

const SEEDS: [u64; 3] = [1, 2, 3];
const LIMIT_SECONDS: f32 = 500.0;

fn walls_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/walls")
}

fn limb_sizes(scenario: &Scenario) -> Vec<usize> {
    scenario
        .agents
        .iter()
        .map(|a| match &a.body {
            agents::BodySpec::Cartwheel { links } | agents::BodySpec::Worm { links } => links.len(),
            agents::BodySpec::TwoArm { arm, .. } => arm.len(),
            agents::BodySpec::FourLimb { arm, leg, .. } => {
                arm.len().max(leg.len()) * 10 + arm.len().min(leg.len())
            }
        })
        .collect()
}

/// Climbs `file` with every seed and every solver that fits every body on it.
fn climb(file: &str) {
    let scenario = Scenario::load(walls_dir().join(file)).unwrap();
    let sizes = limb_sizes(&scenario);
    let solvers: Vec<Solver> = Solver::ALL
        .into_iter()
        .filter(|s| {
            sizes.iter().all(|&n| {
                if n >= 10 {
                    n == 22 || *s != Solver::ClosedForm
                } else {
                    s.fits(n)
                }
            })
        })
        .collect();
    assert!(!solvers.is_empty());
    for solver in solvers {
        let mut s = scenario.clone();
        for a in &mut s.agents {
            a.solver = solver;
        }
        for seed in SEEDS {
            let mut world = World::new(s.clone(), seed).unwrap();
            let obstacles = world.roadmap().obstacles().to_vec();
            while !world.is_over() && world.time() < LIMIT_SECONDS {
                world.tick();
                for a in world.agents() {
                    for (p, q) in a.body().segments() {
                        for o in &obstacles {
                            assert!(
                                o.distance_to_segment(p, q) > 0.0,
                                "{file} {solver} seed {seed}: {} has a link {p}-{q} through {o:?} at {:.2}s",
                                a.name(),
                                world.time()
                            );
                        }
                    }
                }
            }
            if std::env::var("WALLS_VERBOSE").is_ok() {
                eprintln!("{file} {solver} seed {seed}: {:.1}s", world.time());
            }
            for a in world.agents() {
                assert!(
                    a.finished(),
                    "{file} {solver} seed {seed}: {} did not finish ({:?}, {:?})",
                    a.name(),
                    a.phase(),
                    a.stats()
                );
            }
        }
    }
}

macro_rules! wall_tests {
    ($($name:ident => $file:literal),* $(,)?) => {
        $(#[test] fn $name() { climb($file); })*

        #[test]
        fn every_shipped_wall_has_a_test() {
            let tested = [$($file),*];
            for entry in std::fs::read_dir(walls_dir()).unwrap() {
                let name = entry.unwrap().file_name().into_string().unwrap();
                if name.ends_with(".ron") {
                    assert!(tested.contains(&name.as_str()), "{name} has no test");
                }
            }
        }
    };
}

wall_tests! {
    cartwheel_1link => "cartwheel-1link.ron",
    closed_form_2link => "closed-form-2link.ron",
    jacobian_4link => "jacobian-4link.ron",
    pseudo_inverse_4link => "pseudo-inverse-4link.ron",
    worm => "worm.ron",
    two_arm => "two-arm.ron",
    two_arm_obstacles => "two-arm-obstacles.ron",
    four_limb => "four-limb.ron",
    slippery => "slippery.ron",
    windy => "windy.ron",
    race => "race.ron",
    down => "down.ron",
    sideways => "sideways.ron",
    diagonal => "diagonal.ron",
    default_wall => "default.ron",
    traverse_left => "traverse-left.ron",
}
