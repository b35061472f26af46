//! The positions-only closed form against the scalar closed form.
#![allow(clippy::unwrap_used)] // Test tables; a failure names its case.

use glam::Vec2;
use ik::batch::TwoLinkBatch;
use ik::{Chain, Elbow, IkError, SolveParams, Solver};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// Seeded two-link limbs and targets of every kind: in reach, too far, too near (inside the
/// inner radius), on the base, and with equal links.
fn cases(count: usize, seed: u64) -> Vec<(Chain, Vec2)> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..count)
        .map(|k| {
            let l1 = rng.random_range(0.5..2.0);
            let l2 = if k % 7 == 3 {
                l1
            } else {
                rng.random_range(0.5..2.0)
            };
            let base = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let angles = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
            let chain = Chain::new(base, &[l1, l2], &angles).unwrap();
            let heading = Vec2::from_angle(rng.random_range(-3.0..3.0));
            let (inner, outer) = ((l1 - l2).abs(), l1 + l2);
            let distance = match k % 5 {
                0 => outer * rng.random_range(1.01..2.0),
                1 => inner * rng.random_range(0.0..0.99),
                2 if k % 3 == 0 => 0.0,
                _ => rng.random_range(inner + 0.01..outer - 0.01),
            };
            (chain, base + heading * distance)
        })
        .collect()
}

#[test]
fn positions_match_the_scalar_closed_form() {
    for count in [1, 31, 33, 100, 1000] {
        assert_matches_scalar(&cases(count, count as u64));
    }
}

/// The kernel skips the on-the-base blends in a block of 32 where no target sits on the
/// base: blocks with and without such a target must both match.
#[test]
fn positions_match_in_blocks_with_and_without_a_target_on_the_base() {
    let mut set = cases(200, 77);
    for (chain, target) in &mut set[..64] {
        if target.distance(chain.base()) < 1e-3 {
            *target = chain.base() + Vec2::new(0.3, 0.4) * chain.reach();
        }
    }
    assert!(set[..64].iter().all(|(c, t)| t.distance(c.base()) > 1e-3));
    assert!(set[64..96].iter().any(|(c, t)| *t == c.base()));
    assert_matches_scalar(&set);
}

/// One limb of a set, solved by the batch and by the scalar closed form with one elbow.
struct Solved<'a> {
    index: usize,
    chain: &'a Chain,
    target: Vec2,
    bend: Elbow,
    /// The batch's elbow and end.
    elbow: Vec2,
    end: Vec2,
    /// The scalar solver's joint positions: base, elbow, end.
    scalar: Vec<Vec2>,
    /// `1e-4` of the limb's reach.
    tolerance: f32,
}

/// Solves `set` as one batch with each elbow, and every limb with the scalar closed form,
/// and hands each limb's two answers to `check`.
fn for_each_solved(set: &[(Chain, Vec2)], check: impl Fn(&Solved<'_>)) {
    for bend in [Elbow::Positive, Elbow::Negative] {
        let mut batch = TwoLinkBatch::new();
        for (chain, target) in set {
            batch.push(chain, *target).unwrap();
        }
        batch.solve(bend);
        let params = SolveParams {
            elbow: bend,
            ..SolveParams::default()
        };
        for (index, (chain, target)) in set.iter().enumerate() {
            let mut scalar = chain.clone();
            Solver::ClosedForm
                .solve(&mut scalar, *target, &params)
                .unwrap();
            check(&Solved {
                index,
                chain,
                target: *target,
                bend,
                elbow: batch.elbow(index).unwrap(),
                end: batch.end(index).unwrap(),
                scalar: scalar.joint_positions(),
                tolerance: 1e-4 * chain.reach(),
            });
        }
    }
}

/// Checks that each limb's elbow is a link length from the base and its end one from the
/// elbow.
fn assert_links_keep_their_lengths(limb: &Solved<'_>) {
    let (i, lengths) = (limb.index, limb.chain.lengths());
    let (e, f) = (limb.elbow, limb.end);
    assert!(
        (e.distance(limb.chain.base()) - lengths[0]).abs() < limb.tolerance,
        "limb {i}"
    );
    assert!(
        (f.distance(e) - lengths[1]).abs() < limb.tolerance,
        "limb {i}"
    );
}

/// Solves `set` as one batch with each elbow and checks every limb against the scalar
/// closed form.
fn assert_matches_scalar(set: &[(Chain, Vec2)]) {
    for_each_solved(set, |limb| {
        let (i, joints, tolerance) = (limb.index, &limb.scalar, limb.tolerance);
        let (e, f) = (limb.elbow, limb.end);
        assert!(
            e.distance(joints[1]) < tolerance && f.distance(joints[2]) < tolerance,
            "limb {i} of {}, {:?}: batch {e} {f}, scalar {} {}",
            set.len(),
            limb.bend,
            joints[1],
            joints[2]
        );
        assert_links_keep_their_lengths(limb);
    });
}

#[test]
fn parallel_gives_the_same_bits() {
    let set = cases(5000, 9);
    let mut serial = TwoLinkBatch::with_capacity(set.len());
    for (chain, target) in &set {
        serial.push(chain, *target).unwrap();
    }
    let start = serial.clone();
    serial.solve(Elbow::Negative);
    for threads in [1, 2, 3] {
        let mut copy = start.clone();
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| copy.solve_parallel(Elbow::Negative));
        for i in 0..set.len() {
            assert_eq!(copy.elbow(i), serial.elbow(i));
            assert_eq!(copy.end(i), serial.end(i));
        }
    }
}

#[test]
fn moving_bases_and_targets() {
    let arm = Chain::straight(Vec2::ZERO, &[1.0, 1.0]).unwrap();
    let mut batch = TwoLinkBatch::new();
    batch.push(&arm, Vec2::new(1.0, 1.0)).unwrap();
    batch.solve(Elbow::Positive);
    assert!(batch.end(0).unwrap().distance(Vec2::new(1.0, 1.0)) < 1e-6);
    batch.set_base(0, Vec2::new(10.0, 0.0)).unwrap();
    batch.set_target(0, Vec2::new(10.0, 2.0)).unwrap();
    assert_eq!(batch.base(0), Some(Vec2::new(10.0, 0.0)));
    assert_eq!(batch.target(0), Some(Vec2::new(10.0, 2.0)));
    batch.solve(Elbow::Positive);
    // Straight up: both links along +y.
    assert!(batch.elbow(0).unwrap().distance(Vec2::new(10.0, 1.0)) < 1e-5);
    assert!(batch.end(0).unwrap().distance(Vec2::new(10.0, 2.0)) < 1e-5);
    // A target on the base keeps the first link where it was and folds the second back.
    batch.set_target(0, Vec2::new(10.0, 0.0)).unwrap();
    batch.solve(Elbow::Positive);
    assert!(batch.elbow(0).unwrap().distance(Vec2::new(10.0, 1.0)) < 1e-5);
    assert!(batch.end(0).unwrap().distance(Vec2::new(10.0, 0.0)) < 1e-5);
}

/// The batch keeps points as offsets from their limb's base: a limb whose target is in
/// reach ends exactly on the target given (no rounding from adding the base back), a moved
/// base carries the solved limb along, and a moved target leaves the last solve's end in
/// place until the next solve.
#[test]
fn ends_are_the_targets_given_and_limbs_follow_their_base() {
    let set = cases(300, 21);
    let mut batch = TwoLinkBatch::new();
    for (chain, target) in &set {
        batch.push(chain, *target).unwrap();
    }
    batch.solve(Elbow::Positive);
    let mut in_reach = 0;
    for (i, (chain, target)) in set.iter().enumerate() {
        let d = target.distance(chain.base());
        let (l1, l2) = (chain.lengths()[0], chain.lengths()[1]);
        if d < l1 + l2 - 1e-3 && d > (l1 - l2).abs() + 1e-3 {
            assert_eq!(batch.end(i), Some(*target), "limb {i}");
            in_reach += 1;
        }
    }
    assert!(in_reach > 100, "{in_reach} limbs in reach");
    let (elbow, end) = (batch.elbow(7).unwrap(), batch.end(7).unwrap());
    let shift = Vec2::new(3.0, -2.0);
    let base = batch.base(7).unwrap() + shift;
    batch.set_base(7, base).unwrap();
    assert_eq!(batch.target(7), Some(set[7].1));
    assert!(batch.elbow(7).unwrap().distance(elbow + shift) < 1e-5);
    assert!(batch.end(7).unwrap().distance(end + shift) < 1e-5);
    let (l1, l2) = (set[7].0.lengths()[0], set[7].0.lengths()[1]);
    let target = base + Vec2::from_angle(0.4) * (l1 + l2 + (l1 - l2).abs()) / 2.0;
    batch.set_target(7, target).unwrap();
    assert!(batch.end(7).unwrap().distance(end + shift) < 1e-5);
    batch.solve(Elbow::Positive);
    assert_eq!(batch.end(7), Some(target));
}

#[test]
fn bad_input_is_an_error() {
    let mut batch = TwoLinkBatch::new();
    let three = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
    assert_eq!(
        batch.push(&three, Vec2::ONE),
        Err(IkError::ClosedFormNeedsTwoLinks { links: 3 })
    );
    let arm = Chain::straight(Vec2::ZERO, &[1.0, 1.0]).unwrap();
    assert!(matches!(
        batch.push(&arm, Vec2::new(f32::NAN, 0.0)),
        Err(IkError::NonFiniteTarget { .. })
    ));
    assert!(batch.is_empty());
    batch.push(&arm, Vec2::ONE).unwrap();
    assert!(matches!(
        batch.set_target(0, Vec2::new(0.0, f32::INFINITY)),
        Err(IkError::NonFiniteTarget { .. })
    ));
    assert!(matches!(
        batch.set_base(0, Vec2::NAN),
        Err(IkError::NonFiniteBase { .. })
    ));
    assert!(matches!(
        batch.set_target(1, Vec2::ONE),
        Err(IkError::CountMismatch { .. })
    ));
    assert_eq!(batch.elbow(1), None);
    assert_eq!(batch.len(), 1);
}

/// Targets within a hair of the edges of reach (fully stretched, fully folded), where the
/// sine of the bend is the square root of a difference that rounding can push below zero.
#[test]
fn positions_match_at_the_edges_of_reach() {
    let mut rng = Pcg64::seed_from_u64(5);
    let set: Vec<(Chain, Vec2)> = (0..2000)
        .map(|k| {
            let l1 = rng.random_range(0.5..2.0);
            let l2 = rng.random_range(0.5..2.0);
            let base = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let chain = Chain::new(base, &[l1, l2], &[0.3, 0.7]).unwrap();
            let heading = Vec2::from_angle(rng.random_range(-3.0..3.0));
            let edge = if k % 2 == 0 { l1 + l2 } else { (l1 - l2).abs() };
            let hair = [0.0, 1e-7, -1e-7, 1e-5, -1e-5, 1e-3, -1e-3][k % 7];
            (chain, base + heading * edge * (1.0 + hair))
        })
        .collect();
    // There the elbow is as ill-conditioned as f32 targets make it (a target's rounding
    // moves it by up to a percent of the reach, in the scalar solver as here), so it is not
    // compared; the pose must still be whole: finite, both links their length, the end
    // where the scalar puts it, and the elbow on the side asked for.
    for_each_solved(&set, |limb| {
        let (i, e, f, tolerance) = (limb.index, limb.elbow, limb.end, limb.tolerance);
        assert!(e.is_finite() && f.is_finite(), "limb {i}: {e} {f}");
        assert_links_keep_their_lengths(limb);
        let end = limb.scalar[2];
        assert!(
            f.distance(end) < tolerance,
            "limb {i}: end {f}, scalar {end}"
        );
        // Positive turns clockwise from the line to the target.
        let base = limb.chain.base();
        let side = (limb.target - base).perp_dot(e - base);
        let wrong = if limb.bend == Elbow::Positive {
            side
        } else {
            -side
        };
        assert!(
            wrong <= tolerance * limb.chain.reach(),
            "limb {i}, {:?}: side {side}",
            limb.bend
        );
    });
}
