//! Postures: every solver returns the most comfortable of the poses that reach, and still
//! reaches as often as without one.
#![allow(clippy::unwrap_used)] // Test helpers and tables; a failure names its case.

use glam::Vec2;
use ik::solvers::closed_form::two_link_angles;
use ik::{Chain, Elbow, IkError, JointLimit, Posture, SolveParams, Solver};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// A seeded chain of `links` links with a random rest pose, and a reachable target.
fn case(rng: &mut Pcg64, links: usize) -> (Chain, Posture, Vec2) {
    let lengths: Vec<f32> = (0..links).map(|_| rng.random_range(0.5..2.0)).collect();
    let start: Vec<f32> = (0..links).map(|_| rng.random_range(-3.0..3.0)).collect();
    let goal: Vec<f32> = (0..links).map(|_| rng.random_range(-2.5..2.5)).collect();
    let rest: Vec<f32> = (0..links).map(|_| rng.random_range(-1.5..1.5)).collect();
    let chain = Chain::new(Vec2::new(1.0, -2.0), &lengths, &start).unwrap();
    let target = Chain::new(chain.base(), &lengths, &goal)
        .unwrap()
        .end_effector();
    (chain, Posture::new(&rest).unwrap(), target)
}

const ITERATIVE: [Solver; 5] = [
    Solver::JacobianTranspose,
    Solver::PseudoInverse,
    Solver::DampedLeastSquares,
    Solver::Ccd,
    Solver::Fabrik,
];

#[test]
fn every_iterative_solver_reaches_as_often_and_rests_more_comfortably() {
    let params = SolveParams::default();
    for solver in ITERATIVE {
        for links in [3, 4, 6] {
            let mut rng = Pcg64::seed_from_u64(7 + links as u64);
            let (mut reached_plain, mut reached_rest) = (0, 0);
            let (mut cost_plain, mut cost_rest) = (0.0, 0.0);
            let count = 120;
            for _ in 0..count {
                let (chain, posture, target) = case(&mut rng, links);
                let mut plain = chain.clone();
                let a = solver.solve(&mut plain, target, &params).unwrap();
                let mut rested = chain.with_posture(posture.clone()).unwrap();
                let b = solver.solve(&mut rested, target, &params).unwrap();
                reached_plain += usize::from(a.reached);
                reached_rest += usize::from(b.reached);
                if b.reached {
                    assert!(b.distance <= params.tolerance * rested.reach());
                }
                assert!((b.end - rested.end_effector()).length() < 1e-4);
                cost_plain += posture.cost(plain.angles());
                cost_rest += posture.cost(rested.angles());
            }
            let at = format!("{solver} with {links} links");
            // Reaching from the rest pose is no harder than from a random one.
            assert!(
                reached_rest + 2 >= reached_plain,
                "{at}: reached {reached_rest} with a posture, {reached_plain} without"
            );
            assert!(
                reached_rest >= count * 9 / 10,
                "{at}: reached {reached_rest}"
            );
            // Measured: with a posture the mean cost is a half (3 links) to a fifth (6 links)
            // of the plain one.
            assert!(
                cost_rest < 0.6 * cost_plain,
                "{at}: mean cost {} with a posture, {} without",
                cost_rest / count as f32,
                cost_plain / count as f32
            );
        }
    }
}

#[test]
fn settling_moves_a_redundant_chain_towards_its_rest_pose_with_the_end_held() {
    // A reached three-link pose far from rest: settling alone (iterate with no plain
    // iterations) brings it nearer rest and keeps the free end on the target.
    let mut chain = Chain::new(Vec2::ZERO, &[1.0, 1.0, 1.0], &[1.2, -1.4, 1.3])
        .unwrap()
        .with_posture(Posture::new(&[0.2, 0.4, 0.4]).unwrap())
        .unwrap();
    let target = chain.end_effector();
    let before = chain.posture().unwrap().cost(chain.angles());
    let params = SolveParams {
        settle_iterations: 30,
        ..SolveParams::default()
    };
    let report = Solver::Ccd.iterate(&mut chain, target, 0, &params).unwrap();
    let after = chain.posture().unwrap().cost(chain.angles());
    assert_eq!(report.iterations, 30);
    assert!(report.reached, "{report:?}");
    assert!(
        chain.end_effector().distance(target) <= 0.5 * params.tolerance * chain.reach(),
        "{}",
        chain.end_effector().distance(target)
    );
    assert!(after < 0.5 * before, "cost {before} -> {after}");
    // No settle steps, no change.
    let mut still = chain.clone();
    let none = SolveParams {
        settle_iterations: 0,
        ..params
    };
    Solver::Ccd.iterate(&mut still, target, 0, &none).unwrap();
    assert_eq!(still.angles(), chain.angles());
}

#[test]
fn the_answer_depends_on_the_target_not_on_the_start() {
    let posture = Posture::new(&[0.5, 0.6, 0.6, 0.3]).unwrap();
    let target = Vec2::new(2.0, 1.5);
    for solver in ITERATIVE {
        let mut ends = Vec::new();
        for start in [[0.0; 4], [2.5, -2.0, 1.0, -3.0], [-1.0, 1.0, -1.0, 1.0]] {
            let mut chain = Chain::new(Vec2::ZERO, &[1.0; 4], &start)
                .unwrap()
                .with_posture(posture.clone())
                .unwrap();
            assert!(
                solver
                    .solve(&mut chain, target, &SolveParams::default())
                    .unwrap()
                    .reached
            );
            ends.push(chain.angles().to_vec());
        }
        for pose in &ends[1..] {
            for (a, b) in pose.iter().zip(&ends[0]) {
                assert!((a - b).abs() < 1e-5, "{solver}: {ends:?}");
            }
        }
    }
}

#[test]
fn the_closed_form_takes_the_preferred_bend_or_the_cheaper_one() {
    let mut rng = Pcg64::seed_from_u64(3);
    for _ in 0..200 {
        let target = Vec2::new(rng.random_range(-1.8..1.8), rng.random_range(-1.8..1.8));
        if target.length() < 0.1 || target.length() > 1.95 {
            continue;
        }
        for bend in [Elbow::Positive, Elbow::Negative] {
            // The rest pose bends the other way: the stated bend wins.
            let rest = if bend == Elbow::Positive { -1.0 } else { 1.0 };
            let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0])
                .unwrap()
                .with_posture(Posture::new(&[0.0, rest]).unwrap().with_bend(bend))
                .unwrap();
            let params = SolveParams {
                elbow: bend.flipped(),
                ..SolveParams::default()
            };
            let report = Solver::ClosedForm
                .solve(&mut chain, target, &params)
                .unwrap();
            assert!(report.reached);
            assert_eq!(chain.angles()[1] >= 0.0, bend == Elbow::Positive);
            // Without a stated bend, the bend nearer the rest pose.
            let posture = Posture::new(&[rest, -rest]).unwrap();
            chain.set_posture(Some(posture.clone())).unwrap();
            Solver::ClosedForm
                .solve(&mut chain, target, &params)
                .unwrap();
            let costs = [Elbow::Positive, Elbow::Negative]
                .map(|e| posture.cost(&two_link_angles(1.0, 1.0, target, e, 0.0)));
            let cheaper = if costs[1] < costs[0] {
                Elbow::Negative
            } else {
                Elbow::Positive
            };
            assert_eq!(chain.angles()[1] >= 0.0, cheaper == Elbow::Positive);
        }
    }
}

#[test]
fn a_two_link_chain_bends_like_its_rest_pose_under_every_solver() {
    // Two links have no null space: the start at rest picks the elbow.
    for solver in ITERATIVE {
        for rest in [-1.0_f32, 1.0] {
            let mut chain = Chain::new(Vec2::ZERO, &[1.0, 1.0], &[0.3, -rest])
                .unwrap()
                .with_posture(Posture::new(&[0.5, rest]).unwrap())
                .unwrap();
            let report = solver
                .solve(&mut chain, Vec2::new(1.2, 0.7), &SolveParams::default())
                .unwrap();
            assert!(report.reached, "{solver}");
            assert_eq!(chain.angles()[1] > 0.0, rest > 0.0, "{solver}");
        }
    }
}

#[test]
fn postures_keep_to_the_joint_limits() {
    let limits = [
        None,
        Some(JointLimit::new(-0.2, 1.5).unwrap()),
        Some(JointLimit::new(0.0, 1.0).unwrap()),
    ];
    // A rest pose outside the limits: the solve starts from it clamped.
    let posture = Posture::new(&[0.0, -1.0, 2.0]).unwrap();
    let mut rng = Pcg64::seed_from_u64(11);
    for solver in ITERATIVE {
        for _ in 0..40 {
            let goal = [
                rng.random_range(-3.0..3.0),
                rng.random_range(-0.2..1.5),
                rng.random_range(0.0..1.0),
            ];
            let mut chain = Chain::new(Vec2::ZERO, &[1.0, 0.8, 0.6], &goal)
                .unwrap()
                .with_limits(&limits)
                .unwrap();
            let target = chain.end_effector();
            chain.set_posture(Some(posture.clone())).unwrap();
            solver
                .solve(&mut chain, target, &SolveParams::default())
                .unwrap();
            for (a, l) in chain.angles().iter().zip(&limits) {
                assert!(l.is_none_or(|l| l.contains(*a)), "{solver}: {a}");
            }
        }
    }
}

#[test]
fn out_of_reach_a_posture_still_stretches_towards_the_target() {
    for solver in ITERATIVE {
        let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0])
            .unwrap()
            .with_posture(Posture::new(&[1.0, 1.0, 1.0]).unwrap())
            .unwrap();
        let report = solver
            .solve(&mut chain, Vec2::new(0.0, 5.0), &SolveParams::default())
            .unwrap();
        assert!(!report.reached);
        assert!((report.distance - 2.0).abs() < 1e-2, "{solver}: {report:?}");
    }
}

#[test]
fn bad_postures_are_refused_by_name() {
    let chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0]).unwrap();
    let three = Posture::new(&[0.0; 3]).unwrap();
    assert_eq!(
        chain.clone().with_posture(three).unwrap_err(),
        IkError::CountMismatch {
            what: "posture angles",
            expected: 2,
            found: 3
        }
    );
    assert_eq!(Posture::new(&[]).unwrap_err(), IkError::EmptyChain);
    let err = Posture::new(&[0.0, 0.0])
        .unwrap()
        .with_weights(&[0.5, f32::NAN])
        .unwrap_err();
    assert!(
        err.to_string().contains("posture weight"),
        "{err}: names the weight"
    );
    assert!(matches!(
        Posture::new(&[0.0]).unwrap().with_weights(&[0.5, 0.5]),
        Err(IkError::CountMismatch { .. })
    ));
}

/// Seeded chains, two in three with a posture (some with a bend, some with limits), and
/// their targets, for the batch against the scalar solvers.
fn mixed(links: usize, count: usize, seed: u64) -> Vec<(Chain, Vec2)> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..count)
        .map(|k| {
            let (mut chain, posture, target) = case(&mut rng, links);
            if rng.random_bool(0.3) {
                let limits: Vec<Option<JointLimit>> = (0..links)
                    .map(|_| {
                        rng.random_bool(0.5).then(|| {
                            JointLimit::new(
                                rng.random_range(-3.0..-0.5),
                                rng.random_range(0.5..3.0),
                            )
                            .unwrap()
                        })
                    })
                    .collect();
                chain.set_limits(&limits).unwrap();
            }
            if k % 3 != 0 {
                let posture = match k % 4 {
                    0 => posture.with_bend(Elbow::Positive),
                    1 => posture.with_bend(Elbow::Negative),
                    _ => posture,
                };
                chain.set_posture(Some(posture)).unwrap();
            }
            (chain, target)
        })
        .collect()
}

/// The share of chains whose batch pose lies within `1e-3` of the reach of the scalar
/// one at every joint, and whether every report's iteration count agrees.
fn agreement(solver: Solver, links: usize, plain: Option<u32>) -> (f32, bool) {
    use ik::batch::ChainBatch;
    let cases = mixed(links, 150, 40 + links as u64);
    let params = SolveParams::default();
    let mut batch = ChainBatch::new(links).unwrap();
    for (chain, target) in &cases {
        batch.push(chain, *target).unwrap();
    }
    match plain {
        Some(n) => batch.iterate(solver, n, &params).unwrap(),
        None => batch.solve(solver, &params).unwrap(),
    }
    let mut close = 0;
    let mut counts = true;
    for (k, (chain, target)) in cases.iter().enumerate() {
        let mut chain = chain.clone();
        let report = match plain {
            Some(n) => solver.iterate(&mut chain, *target, n, &params).unwrap(),
            None => solver.solve(&mut chain, *target, &params).unwrap(),
        };
        let batched = batch.joint_positions(k).unwrap();
        let worst = chain
            .joint_positions()
            .iter()
            .zip(&batched)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f32::max);
        close += usize::from(worst <= 1e-3 * chain.reach());
        counts &= batch.report(k).unwrap().iterations == report.iterations || plain.is_none();
    }
    (close as f32 / cases.len() as f32, counts)
}

#[test]
fn the_batch_settles_as_the_scalar_solvers_do() {
    for solver in Solver::ALL {
        for links in [2, 3, 4, 7] {
            if !solver.fits(links) {
                continue;
            }
            for plain in [None, Some(10)] {
                let (share, counts) = agreement(solver, links, plain);
                let at = format!("{solver}, {links} links, plain {plain:?}");
                assert!(share >= 0.95, "{at}: {share} agree");
                assert!(counts, "{at}: iteration counts differ");
            }
        }
    }
}
