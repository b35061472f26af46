//! Behaviour every solver must show: convergence on reachable targets, honest failure on
//! unreachable ones, joint limits, singular poses and stalls.

use glam::Vec2;
use ik::{Chain, Elbow, IkError, JointLimit, SolveParams, Solver};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x5717_c5010),
        failure_persistence: None,
        ..Config::default()
    }
}

/// A random chain of 1..=10 links with a random start pose and a reachable target (the end
/// of another random pose of the same chain).
fn chain_and_target() -> impl Strategy<Value = (Vec<f32>, Vec<f32>, Vec<f32>, Vec2)> {
    (1usize..=10)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(0.1f32..5.0, n),
                prop::collection::vec(-3.1f32..3.1, n),
                prop::collection::vec(-3.1f32..3.1, n),
                (-50.0f32..50.0, -50.0f32..50.0),
            )
        })
        .prop_map(|(lengths, start, goal, (bx, by))| {
            let base = Vec2::new(bx, by);
            let target = Chain::new(base, &lengths, &goal)
                .expect("valid chain")
                .end_effector();
            (lengths, start, vec![bx, by], target)
        })
}

/// Whether the target lies at least 2% of the reach inside the workspace annulus. On its
/// boundary (a fully stretched or folded chain) the Jacobian loses rank and every iterative
/// method converges sublinearly; that case has its own, looser test.
fn interior(lengths: &[f32], base: &[f32], target: Vec2) -> bool {
    let chain = Chain::straight(Vec2::new(base[0], base[1]), lengths).expect("valid chain");
    let r = (target - chain.base()).length();
    r <= 0.98 * chain.reach() && r >= chain.inner_reach() + 0.02 * chain.reach()
}

proptest! {
    #![proptest_config(config(192))]

    #[test]
    fn iterative_solvers_converge_on_reachable_targets(
        (lengths, start, base, target) in chain_and_target().prop_filter("interior target", |(l, _, b, t)| interior(l, b, *t)),
    ) {
        let base = Vec2::new(base[0], base[1]);
        for solver in Solver::ALL.into_iter().filter(|s| s.is_iterative()) {
            let mut chain = Chain::new(base, &lengths, &start).unwrap();
            let params = SolveParams::default();
            let report = solver.solve(&mut chain, target, &params).unwrap();
            prop_assert!(report.reached, "{solver}: {report:?}");
            prop_assert!(report.distance <= params.tolerance * chain.reach());
            prop_assert_eq!(report.end, chain.end_effector());
            prop_assert!((chain.end_effector().distance(target) - report.distance).abs() <= 1e-5 * (1.0 + chain.reach()));
        }
    }

    #[test]
    fn targets_on_the_workspace_boundary_come_close((lengths, start, base, target) in chain_and_target()) {
        let base = Vec2::new(base[0], base[1]);
        for solver in Solver::ALL.into_iter().filter(|s| s.is_iterative()) {
            let mut chain = Chain::new(base, &lengths, &start).unwrap();
            let report = solver.solve(&mut chain, target, &SolveParams::default()).unwrap();
            prop_assert!(report.distance <= 2e-3 * chain.reach(), "{solver}: {report:?}");
        }
    }

    #[test]
    fn closed_form_is_exact(l1 in 0.1f32..20.0, l2 in 0.1f32..20.0, a in -3.1f32..3.1, b in -3.1f32..3.1) {
        let target = Chain::new(Vec2::ZERO, &[l1, l2], &[a, b]).unwrap().end_effector();
        for elbow in [Elbow::Positive, Elbow::Negative] {
            let mut chain = Chain::straight(Vec2::ZERO, &[l1, l2]).unwrap();
            let report = Solver::ClosedForm.solve(&mut chain, target, &SolveParams { elbow, ..Default::default() }).unwrap();
            prop_assert!(report.reached);
            prop_assert!(report.distance <= 2e-5 * (l1 + l2), "{report:?}");
            prop_assert_eq!(report.end, chain.end_effector());
        }
    }

    #[test]
    fn unreachable_targets_stretch_and_report((lengths, start, base, _) in chain_and_target(), angle in -3.1f32..3.1, factor in 1.05f32..4.0) {
        let base = Vec2::new(base[0], base[1]);
        let reach: f32 = lengths.iter().sum();
        let target = base + Vec2::from_angle(angle) * reach * factor;
        let gap = reach * (factor - 1.0);
        for solver in Solver::ALL.into_iter().filter(|s| s.fits(lengths.len())) {
            let mut chain = Chain::new(base, &lengths, &start).unwrap();
            let report = solver.solve(&mut chain, target, &SolveParams::default()).unwrap();
            prop_assert!(!report.reached);
            prop_assert!(chain.angles().iter().all(|a| a.is_finite()));
            prop_assert!(report.distance.is_finite());
            prop_assert!(report.distance >= gap - 1e-4 * reach);
            // Stretched out towards the target: within 1% of the reach of the best possible.
            prop_assert!(report.distance <= gap + 1e-2 * reach, "{solver}: {} vs {gap}", report.distance);
        }
    }

    #[test]
    fn joint_limits_are_never_exceeded(
        (lengths, start, base, target) in chain_and_target(),
        bounds in prop::collection::vec((-2.5f32..0.0, 0.0f32..2.5), 10),
    ) {
        let base = Vec2::new(base[0], base[1]);
        let limits: Vec<Option<JointLimit>> = bounds
            .iter()
            .take(lengths.len())
            .enumerate()
            .map(|(i, &(lo, hi))| (i % 3 != 2).then(|| JointLimit::new(lo, hi).unwrap()))
            .collect();
        for solver in Solver::ALL.into_iter().filter(|s| s.fits(lengths.len())) {
            let mut chain = Chain::new(base, &lengths, &start).unwrap().with_limits(&limits).unwrap();
            let report = solver.solve(&mut chain, target, &SolveParams::default()).unwrap();
            prop_assert!(report.distance.is_finite());
            for (a, l) in chain.angles().iter().zip(&limits) {
                if let Some(l) = l {
                    prop_assert!(*a >= l.min && *a <= l.max, "{solver}: {a} outside {l:?}");
                }
            }
        }
    }

    #[test]
    fn stepping_is_frame_rate_independent(
        (lengths, start, _base, _) in chain_and_target(),
        goal in prop::collection::vec(-3.1f32..3.1, 10),
        speed in 0.1f32..5.0,
    ) {
        let goal = &goal[..lengths.len()];
        let mut coarse = Chain::new(Vec2::ZERO, &lengths, &start).unwrap();
        let mut fine = coarse.clone();
        for _ in 0..15 {
            coarse.step_towards(goal, speed, 1.0 / 30.0).unwrap();
        }
        for _ in 0..60 {
            fine.step_towards(goal, speed, 1.0 / 120.0).unwrap();
        }
        for (a, b) in coarse.angles().iter().zip(fine.angles()) {
            prop_assert!(ik::wrap_angle(a - b).abs() < 1e-4, "{a} vs {b}");
        }
    }
}

#[test]
fn closed_form_target_on_base_with_equal_links_is_finite_and_deterministic() {
    let run = || {
        let mut chain = Chain::new(Vec2::new(3.0, 4.0), &[2.0, 2.0], &[0.7, 0.2]).unwrap();
        let report = Solver::ClosedForm
            .solve(&mut chain, Vec2::new(3.0, 4.0), &SolveParams::default())
            .unwrap();
        (report, chain)
    };
    let (report, chain) = run();
    assert!(report.reached, "{report:?}");
    assert!(chain.angles().iter().all(|a| a.is_finite()));
    // The first link keeps its direction: no jerk.
    assert!((chain.angles()[0] - 0.7).abs() < 1e-6);
    assert_eq!(run(), (report, chain));
}

#[test]
fn closed_form_out_of_reach_is_not_nan() {
    // The report's solver returned NaN here and froze the agent.
    let mut chain = Chain::straight(Vec2::ZERO, &[15.0, 5.0]).unwrap();
    let far = Solver::ClosedForm
        .solve(&mut chain, Vec2::new(0.0, 30.0), &SolveParams::default())
        .unwrap();
    assert!(!far.reached);
    assert!((far.distance - 10.0).abs() < 1e-4);
    let near = Solver::ClosedForm
        .solve(&mut chain, Vec2::new(0.0, 2.0), &SolveParams::default())
        .unwrap();
    assert!(!near.reached);
    assert!((near.distance - 8.0).abs() < 1e-4, "{near:?}");
}

#[test]
fn singular_straight_chain_with_target_behind_is_solved_deterministically() {
    for solver in Solver::ALL.into_iter().filter(|s| s.is_iterative()) {
        let run = || {
            let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
            let report = solver
                .solve(&mut chain, Vec2::new(-1.5, 0.0), &SolveParams::default())
                .unwrap();
            (report, chain.angles().to_vec())
        };
        let (report, angles) = run();
        assert!(report.reached, "{solver}: {report:?}");
        assert!(angles.iter().all(|a| a.is_finite()));
        assert_eq!(run(), (report, angles), "{solver} is not deterministic");
    }
}

#[test]
fn single_link_has_singular_jjt_and_stays_finite() {
    for solver in Solver::ALL.into_iter().filter(|s| s.is_iterative()) {
        let mut chain = Chain::straight(Vec2::ZERO, &[2.0]).unwrap();
        let report = solver
            .solve(&mut chain, Vec2::new(0.0, 2.0), &SolveParams::default())
            .unwrap();
        assert!(report.reached, "{solver}: {report:?}");
        let report = solver
            .solve(&mut chain, Vec2::new(0.0, 0.5), &SolveParams::default())
            .unwrap();
        assert!(
            !report.reached && (report.distance - 1.5).abs() < 1e-4,
            "{solver}: {report:?}"
        );
    }
}

#[test]
fn stall_is_detected_and_escaped() {
    // A straight chain with the target on its line behind the base: the Jacobian-transpose
    // gradient is exactly zero, a local minimum it cannot leave by itself (figure 12).
    let target = Vec2::new(-1.5, 0.0);
    let mut stuck = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
    let no_restarts = SolveParams {
        max_restarts: 0,
        ..Default::default()
    };
    let report = Solver::JacobianTranspose
        .solve(&mut stuck, target, &no_restarts)
        .unwrap();
    assert!(!report.reached);
    assert_eq!(report.stalls, 1);

    let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
    let report = Solver::JacobianTranspose
        .solve(&mut chain, target, &SolveParams::default())
        .unwrap();
    assert!(report.reached, "{report:?}");
    assert!(report.stalls >= 1 && report.restarts >= 1);
}

#[test]
fn joint_limit_forces_the_other_elbow_in_closed_form() {
    let limits = [None, Some(JointLimit::new(-3.0, 0.0).unwrap())];
    let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0])
        .unwrap()
        .with_limits(&limits)
        .unwrap();
    let report = Solver::ClosedForm
        .solve(&mut chain, Vec2::new(1.0, 1.0), &SolveParams::default())
        .unwrap();
    assert!(report.reached);
    assert!(chain.angles()[1] <= 0.0);
}

#[test]
fn bad_input_gives_typed_errors() {
    let cases: Vec<(Result<Chain, IkError>, IkError)> = vec![
        (Chain::straight(Vec2::ZERO, &[]), IkError::EmptyChain),
        (
            Chain::straight(Vec2::ZERO, &[1.0, -2.0]),
            IkError::NonPositiveLength {
                index: 1,
                length: -2.0,
            },
        ),
        (
            Chain::straight(Vec2::ZERO, &[1.0, 0.0]),
            IkError::NonPositiveLength {
                index: 1,
                length: 0.0,
            },
        ),
        (
            Chain::straight(Vec2::ZERO, &[f32::INFINITY]),
            IkError::NonFiniteLength {
                index: 0,
                length: f32::INFINITY,
            },
        ),
        (
            Chain::new(Vec2::ZERO, &[1.0, 1.0], &[0.0]),
            IkError::CountMismatch {
                what: "angles",
                expected: 2,
                found: 1,
            },
        ),
        (
            Chain::new(Vec2::ZERO, &[1.0], &[f32::NEG_INFINITY]),
            IkError::NonFiniteAngle {
                index: 0,
                angle: f32::NEG_INFINITY,
            },
        ),
        (
            Chain::straight(Vec2::new(f32::INFINITY, 0.0), &[1.0]),
            IkError::NonFiniteBase {
                x: f32::INFINITY,
                y: 0.0,
            },
        ),
        (
            Chain::straight(Vec2::ZERO, &[1.0]).and_then(|c| {
                c.with_limits(&[Some(JointLimit {
                    min: 1.0,
                    max: -1.0,
                })])
            }),
            IkError::InvalidLimit {
                index: 0,
                min: 1.0,
                max: -1.0,
            },
        ),
    ];
    for (got, want) in cases {
        assert_eq!(got.unwrap_err(), want);
    }
    // NaN never compares equal, so match on the variant.
    assert!(matches!(
        Chain::straight(Vec2::ZERO, &[f32::NAN]),
        Err(IkError::NonFiniteLength { index: 0, .. })
    ));

    let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
    let params = SolveParams::default();
    assert_eq!(
        Solver::ClosedForm
            .solve(&mut chain, Vec2::ONE, &params)
            .unwrap_err(),
        IkError::ClosedFormNeedsTwoLinks { links: 3 }
    );
    for solver in Solver::ALL {
        let err = solver
            .solve(&mut chain, Vec2::new(f32::NAN, 0.0), &params)
            .unwrap_err();
        assert!(matches!(err, IkError::NonFiniteTarget { .. }), "{err}");
    }
    let bad = SolveParams {
        damping: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        Solver::DampedLeastSquares.solve(&mut chain, Vec2::ONE, &bad),
        Err(IkError::InvalidParameter {
            name: "damping",
            ..
        })
    ));
    assert!(matches!(
        chain.step_towards(&[0.0; 3], f32::NAN, 0.1),
        Err(IkError::InvalidParameter {
            name: "max_speed",
            ..
        })
    ));
    assert!(
        chain.angles().iter().all(|a| *a == 0.0),
        "a failed call leaves the chain as it was"
    );
}

#[test]
fn interpolation_ends_at_the_poses() {
    let chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0]).unwrap();
    let from = [0.5, -1.0];
    let to = [1.5, 2.0];
    assert_eq!(chain.interpolate(&from, &to, 0.0).unwrap(), from.to_vec());
    let end = chain.interpolate(&from, &to, 1.0).unwrap();
    assert!(end.iter().zip(to).all(|(a, b)| (a - b).abs() < 1e-6));
}

#[test]
fn solver_ids_round_trip_and_unknown_ones_are_named() {
    for solver in Solver::ALL {
        assert_eq!(solver.id().parse::<Solver>().unwrap(), solver);
    }
    let err = "newton".parse::<Solver>().unwrap_err();
    assert!(err.to_string().contains("`newton`"));
}

/// An angle inside its limit is left exactly as it is, so a straight chain stays straight:
/// `clamp` used to turn it about the arc's middle and back, and 0 in `[-1.2, 1.4]` came
/// back as 6e-8.
#[test]
fn clamp_leaves_an_angle_inside_its_limit_exactly_as_it_is() {
    let limit = JointLimit::new(-1.2, 1.4).expect("valid limit");
    for angle in [0.0, -1.2, 1.4, 0.3, -0.7, 1e-9, 1.399_999_9] {
        assert_eq!(limit.clamp(angle).to_bits(), angle.to_bits(), "{angle}");
    }
    // Outside, the nearer end still.
    assert_eq!(limit.clamp(2.0).to_bits(), 1.4_f32.to_bits());
    assert_eq!(limit.clamp(-2.0).to_bits(), (-1.2_f32).to_bits());
    // A whole turn away, the turn inside (to rounding).
    assert!(limit.clamp(2.0 * std::f32::consts::PI).abs() < 1e-6);
    let straight = Chain::new(Vec2::ZERO, &[1.0; 3], &[0.0; 3])
        .and_then(|c| c.with_limits(&[None, Some(limit), Some(limit)]))
        .expect("valid chain");
    assert_eq!(straight.angles(), &[0.0; 3]);
    assert_eq!(straight.end_effector(), Vec2::new(3.0, 0.0));
}

/// `wrap_angle` skips the remainder within one turn; what it returns is still exactly the
/// remainder's result, bit for bit, on every angle tried (boundaries, far turns, non-finite
/// values), so nothing that wraps angles moves by a rounding.
#[test]
fn wrap_angle_is_the_remainder_bit_for_bit() {
    use std::f32::consts::{PI, TAU};
    let reference = |angle: f32| {
        let a = (angle + PI).rem_euclid(TAU) - PI;
        if a <= -PI { a + TAU } else { a }
    };
    let mut angles = vec![
        0.0,
        -0.0,
        PI,
        -PI,
        TAU,
        -TAU,
        PI.next_up(),
        PI.next_down(),
        (-PI).next_up(),
        (-PI).next_down(),
        1e30,
        -1e30,
        f32::MIN_POSITIVE,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
    ];
    // A dense sweep over five turns either way, and every float near the seams.
    angles.extend((-200_000..=200_000).map(|i| i as f32 * (5.0 * TAU / 200_000.0)));
    for seam in [-3.0 * PI, -PI, PI, 3.0 * PI] {
        let mut x = seam;
        for _ in 0..64 {
            x = x.next_down();
        }
        for _ in 0..128 {
            angles.push(x);
            x = x.next_up();
        }
    }
    for angle in angles {
        assert_eq!(
            ik::wrap_angle(angle).to_bits(),
            reference(angle).to_bits(),
            "{angle:e}"
        );
    }
}
