//! Property test: a scenario survives a save and a load unchanged, whatever its wall,
//! bodies, names and settings.

use agents::generate::{Direction, WallKind, WallParams, generate};
use agents::scenario::{BodySpec, JointRanges, Scenario, WindSpec};
use proptest::prelude::*;

/// A generated wall with its climbers replaced and its settings and names varied.
fn scenario() -> impl Strategy<Value = Scenario> {
    (
        (
            0..WallKind::ALL.len(),
            0..Direction::ALL.len(),
            any::<u64>(),
            10.0f32..16.0,
        ),
        prop::collection::vec(
            (
                0..BodySpec::KINDS.len(),
                prop::option::of((-90.0f32..0.0, 0.0f32..150.0)),
                prop::option::of((-120.0f32..0.0, 0.0f32..60.0)),
            ),
            1..4,
        ),
        // Names and descriptions with quotes, backslashes, newlines and non-ASCII text.
        "[a-zA-Z0-9 \"\\\\\n\t'é🧗]{0,24}",
        "[a-zA-Z0-9 \"\\\\\n\t'é🧗]{0,40}",
        (
            0.0f32..1.0,
            0.0f32..1.0,
            -3.2f32..3.2,
            0.0f32..1.0,
            any::<bool>(),
        ),
    )
        .prop_map(
            |((kind, direction, seed, reach), bodies, name, description, settings)| {
                let params = WallParams {
                    kind: WallKind::ALL[kind],
                    direction: Direction::ALL[direction],
                    seed,
                    reach,
                };
                let mut s = generate(&params).expect("the generator makes a valid wall");
                let template = s.agents[0].clone();
                s.agents = bodies
                    .iter()
                    .enumerate()
                    .map(|(i, &(b, elbow, hip))| {
                        let mut a = template.clone();
                        a.name = format!("{name} {i}");
                        a.body = BodySpec::example(BodySpec::KINDS[b]).expect("a shipped kind");
                        // Joint ranges of the body's own, where it has the joints.
                        match &mut a.body {
                            BodySpec::TwoArm { limits, .. } => {
                                *limits = JointRanges {
                                    elbow,
                                    ..JointRanges::default()
                                };
                            }
                            BodySpec::FourLimb { limits, .. } => {
                                *limits = JointRanges {
                                    elbow,
                                    hip,
                                    ..JointRanges::default()
                                };
                            }
                            _ => {}
                        }
                        a
                    })
                    .collect();
                s.name = name;
                s.description = description;
                let (slip, strength, direction, gusts, exclusive) = settings;
                s.slip_probability = slip;
                s.wind = WindSpec {
                    strength,
                    direction,
                    gusts,
                };
                s.exclusive_holds = exclusive;
                s
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// The text a scenario saves reads back as the same scenario, bit for bit, and a file
    /// saved and loaded gives it back too.
    #[test]
    fn a_scenario_survives_a_save_and_a_load_unchanged(s in scenario()) {
        let text = s.to_ron().expect("a valid scenario serializes");
        let back = Scenario::from_ron(&text, "saved.ron").expect("its own text parses");
        prop_assert_eq!(&back, &s, "the text was:\n{}", text);
        prop_assert_eq!(back.to_ron().expect("serializes again"), text, "a second save differs");

        let path = std::env::temp_dir().join(format!("stick-solo-files-{}.ron", std::process::id()));
        s.save(&path).expect("a valid scenario saves");
        let loaded = Scenario::load(&path).expect("a saved file loads");
        std::fs::remove_file(&path).expect("the test's own file");
        prop_assert_eq!(loaded, s);
    }
}
