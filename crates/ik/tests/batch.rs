//! The batch solvers against the scalar ones, chain by chain.
#![allow(clippy::unwrap_used)] // Test helpers and tables; a failure names its case.

use glam::Vec2;
use ik::batch::ChainBatch;
use ik::{Chain, IkError, JointLimit, SolveParams, Solver};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

struct Case {
    chain: Chain,
    target: Vec2,
}

fn cases(links: usize, count: usize, limits: bool, seed: u64) -> Vec<Case> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let lengths: Vec<f32> = (0..links).map(|_| rng.random_range(0.5..2.0)).collect();
            let lim: Vec<Option<JointLimit>> = (0..links)
                .map(|_| {
                    (limits && rng.random_bool(0.6)).then(|| {
                        let min = rng.random_range(-3.0..0.0);
                        let max = rng.random_range(0.0..3.0);
                        JointLimit::new(min, max).expect("valid limit")
                    })
                })
                .collect();
            let start: Vec<f32> = (0..links).map(|_| rng.random_range(-3.0..3.0)).collect();
            let goal: Vec<f32> = (0..links).map(|_| rng.random_range(-3.0..3.0)).collect();
            let base = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let reach: f32 = lengths.iter().sum();
            let target = if rng.random_bool(0.15) {
                // Out of reach.
                base + Vec2::from_angle(rng.random_range(-3.0..3.0)) * reach * 1.3
            } else {
                Chain::new(base, &lengths, &goal)
                    .and_then(|c| c.with_limits(&lim))
                    .expect("valid chain")
                    .end_effector()
            };
            let chain = Chain::new(base, &lengths, &start)
                .and_then(|c| c.with_limits(&lim))
                .expect("valid chain");
            Case { chain, target }
        })
        .collect()
}

/// Solves `set` both ways; returns the worst end-effector gap over the reach and the number
/// of chains whose gap exceeds `1e-3`, and checks that limits hold.
fn compare(solver: Solver, set: &[Case], params: &SolveParams) -> (f32, usize) {
    compare_with(solver, set, params, None)
}

/// As [`compare`], with `Some(n)`: `n` plain iterations (`iterate`) instead of a solve.
fn compare_with(
    solver: Solver,
    set: &[Case],
    params: &SolveParams,
    plain: Option<u32>,
) -> (f32, usize) {
    let links = set[0].chain.len();
    let mut batch = ChainBatch::new(links).expect("valid link count");
    for case in set {
        batch.push(&case.chain, case.target).expect("valid chain");
    }
    match plain {
        Some(n) => batch.iterate(solver, n, params),
        None => batch.solve(solver, params),
    }
    .expect("valid parameters");
    let mut worst = 0.0_f32;
    let mut differ = 0;
    for (i, case) in set.iter().enumerate() {
        let mut chain = case.chain.clone();
        let want = match plain {
            Some(n) => solver.iterate(&mut chain, case.target, n, params),
            None => solver.solve(&mut chain, case.target, params),
        }
        .expect("valid input");
        let got = batch.report(i).expect("chain in batch");
        if plain.is_some() && solver.is_iterative() {
            assert_eq!(got.iterations, want.iterations);
            assert_eq!((got.restarts, got.stalls), (0, 0));
        }
        // The report's distance is the free end's, and "reached" follows from it.
        let scale = chain.reach() + case.target.length();
        assert!(
            (got.distance - got.end.distance(case.target)).abs() <= 1e-5 * scale,
            "{solver}: reported distance {} for an end {} away",
            got.distance,
            got.end.distance(case.target)
        );
        assert_eq!(
            got.reached,
            got.distance <= params.tolerance * chain.reach(),
            "{solver}: {got:?}"
        );
        let gap = got.end.distance(chain.end_effector()) / chain.reach();
        // Joint limits hold.
        let angles = batch.angles(i).expect("chain in batch");
        for (&a, &l) in angles.iter().zip(chain.limits()) {
            if let Some(l) = l {
                assert!(l.contains(a), "{solver}: angle {a} outside {l:?}");
            }
        }
        assert!((got.end - batch.end_effector(i).unwrap()).length() < 1e-6);
        // A non-finite gap (a NaN pose) counts as differing.
        if gap.is_nan() || gap > 1e-3 {
            differ += 1;
        }
        worst = worst.max(gap);
    }
    (worst, differ)
}

/// Sizes around and past the block width (32), so that partly filled blocks are covered.
const SIZES: [usize; 5] = [1, 15, 17, 33, 100];

/// The stated tolerance: the free ends agree within `1e-3` of the reach for all but
/// `percent`% of the chains. The rest are rounding differences amplified where a line search
/// or a limit takes the other branch, or (in full solves) where that leads a stalled solve to
/// restart elsewhere.
fn assert_close(
    solver: Solver,
    what: &str,
    size: usize,
    percent: usize,
    (worst, differ): (f32, usize),
) {
    assert!(
        differ <= (size * percent).div_ceil(100),
        "{solver} {what}: {differ} of {size} chains differ from the scalar solver (worst {worst})"
    );
}

/// Calls `f(solver, links, limits)` for every solver, every link count it fits among
/// 1 to 5, 7 and 9 (one general kernel past the specialised six), and with and without
/// joint limits.
fn each_setup(mut f: impl FnMut(Solver, usize, bool)) {
    for solver in Solver::ALL {
        for links in [1, 2, 3, 4, 5, 7, 9] {
            if !solver.fits(links) {
                continue;
            }
            for limits in [false, true] {
                f(solver, links, limits);
            }
        }
    }
}

#[test]
fn batch_matches_scalar_with_default_parameters() {
    let params = SolveParams::default();
    each_setup(|solver, links, limits| {
        for (k, &size) in SIZES.iter().enumerate() {
            let set = cases(links, size, limits, 100 * links as u64 + k as u64);
            let what = format!("{links} links, limits {limits}, {size} chains");
            assert_close(solver, &what, size, 3, compare(solver, &set, &params));
        }
    });
}

#[test]
fn batch_matches_scalar_fixed_iterations() {
    let params = SolveParams {
        max_iterations: 10,
        tolerance: f32::MIN_POSITIVE,
        max_restarts: 0,
        stall_window: u32::MAX,
        ..SolveParams::default()
    };
    each_setup(|solver, links, limits| {
        let set = cases(links, 300, limits, 7 * links as u64);
        let what = format!("{links} links, limits {limits}, 10 iterations");
        assert_close(solver, &what, 300, 1, compare(solver, &set, &params));
    });
}

/// Straight chains, whose Jacobian is singular, mixed into blocks of bent ones: the
/// pseudo-inverse (and DLS, should its damped matrix be singular) falls back on the
/// transpose step lane by lane, as the scalar solvers do.
#[test]
fn singular_lanes_fall_back_like_the_scalar_solver() {
    let params = SolveParams::default();
    for solver in [Solver::PseudoInverse, Solver::DampedLeastSquares] {
        let mut set = cases(3, 70, false, 5);
        for case in set.iter_mut().step_by(3) {
            let base = case.chain.base();
            case.chain = Chain::straight(base, case.chain.lengths()).unwrap();
            case.target = base + Vec2::new(1.0, 1.5);
        }
        for iterations in [1, 5] {
            let what = format!("straight chains, {iterations} plain iterations");
            let result = compare_with(solver, &set, &params, Some(iterations));
            assert_close(solver, &what, set.len(), 1, result);
        }
    }
}

/// The plain iterations (`iterate`) agree with the scalar ones within `1e-3` of the reach on
/// every chain but 1% after 1 and 10 iterations, and after 60 for FABRIK and CCD. The
/// Jacobian solvers with joint limits are the exception after 60 iterations: with no line
/// search, a joint that rounding puts just inside its limit rather than on it keeps its
/// column, the step changes, and the two runs part ways. Up to 6% of those chains differ
/// (counted over all sizes together; 5% is the most seen).
#[test]
fn plain_iterations_match_scalar() {
    let params = SolveParams::default();
    each_setup(|solver, links, limits| {
        for iterations in [1, 10, 60] {
            let (mut differ, mut total, mut worst) = (0, 0, 0.0_f32);
            for (k, &size) in SIZES.iter().enumerate() {
                let set = cases(links, size, limits, 31 * links as u64 + k as u64);
                let (w, d) = compare_with(solver, &set, &params, Some(iterations));
                differ += d;
                total += size;
                worst = worst.max(w);
            }
            let jacobian = matches!(
                solver,
                Solver::JacobianTranspose | Solver::PseudoInverse | Solver::DampedLeastSquares
            );
            let percent = if jacobian && limits && iterations > 10 {
                6
            } else {
                1
            };
            let what = format!("{links} links, limits {limits}, {iterations} plain iterations");
            assert_close(solver, &what, total, percent, (worst, differ));
        }
    });
}

#[test]
fn plain_iterations_converge_on_reachable_targets() {
    // Not a speed claim: the plain updates do reach, given enough iterations.
    let params = SolveParams::default();
    for solver in [Solver::Fabrik, Solver::Ccd, Solver::DampedLeastSquares] {
        let set = cases(3, 200, false, 12);
        let mut batch = ChainBatch::new(3).unwrap();
        for case in &set {
            batch.push(&case.chain, case.target).unwrap();
        }
        batch.iterate(solver, 100, &params).unwrap();
        let reached = (0..set.len())
            .filter(|&i| batch.report(i).unwrap().distance < 1e-2 * set[i].chain.reach())
            .count();
        let reachable = set
            .iter()
            .filter(|c| c.target.distance(c.chain.base()) < 0.99 * c.chain.reach())
            .count();
        assert!(
            reached + 10 >= reachable,
            "{solver}: {reached} of {reachable} reachable targets reached"
        );
    }
}

#[test]
fn reports_match_the_scalar_solver() {
    // Iteration, restart and stall counts follow the same driver.
    let params = SolveParams::default();
    for solver in [Solver::Fabrik, Solver::Ccd, Solver::DampedLeastSquares] {
        let set = cases(3, 64, false, 99);
        let mut batch = ChainBatch::new(3).unwrap();
        for case in &set {
            batch.push(&case.chain, case.target).unwrap();
        }
        batch.solve(solver, &params).unwrap();
        let mut same = 0;
        for (i, case) in set.iter().enumerate() {
            let mut chain = case.chain.clone();
            let want = solver.solve(&mut chain, case.target, &params).unwrap();
            let got = batch.report(i).unwrap();
            if got.iterations == want.iterations
                && got.restarts == want.restarts
                && got.reached == want.reached
            {
                same += 1;
            }
        }
        assert!(same >= 60, "{solver}: only {same} of 64 reports agree");
    }
}

#[cfg(feature = "rayon")]
#[test]
fn parallel_is_identical_whatever_the_thread_count() {
    let set = cases(3, 1000, true, 5);
    let params = SolveParams::default();
    for solver in [Solver::Fabrik, Solver::JacobianTranspose, Solver::Ccd] {
        let mut serial = ChainBatch::new(3).unwrap();
        for case in &set {
            serial.push(&case.chain, case.target).unwrap();
        }
        let start = serial.clone();
        serial.solve(solver, &params).unwrap();
        for threads in [1, 2, 3, 8] {
            let mut copy = start.clone();
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| copy.solve_parallel(solver, &params).unwrap());
            for i in 0..set.len() {
                assert_eq!(
                    copy.angles(i),
                    serial.angles(i),
                    "{solver}, {threads} threads"
                );
                assert_eq!(copy.report(i), serial.report(i));
            }
            let mut plain = start.clone();
            plain.iterate(solver, 25, &params).unwrap();
            let mut copy = start.clone();
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| copy.iterate_parallel(solver, 25, &params).unwrap());
            for i in 0..set.len() {
                assert_eq!(
                    copy.angles(i),
                    plain.angles(i),
                    "{solver} plain, {threads} threads"
                );
                assert_eq!(copy.report(i), plain.report(i));
            }
        }
    }
}

#[test]
fn bad_input_gives_the_scalar_errors() {
    assert_eq!(ChainBatch::new(0).unwrap_err(), IkError::EmptyChain);
    assert!(matches!(
        ChainBatch::new(33),
        Err(IkError::InvalidParameter { name: "links", .. })
    ));
    let chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
    let mut batch = ChainBatch::new(3).unwrap();
    assert!(matches!(
        batch.push(&chain, Vec2::new(f32::NAN, 0.0)),
        Err(IkError::NonFiniteTarget { .. })
    ));
    let two = Chain::straight(Vec2::ZERO, &[1.0, 1.0]).unwrap();
    assert_eq!(
        batch.push(&two, Vec2::ONE).unwrap_err(),
        IkError::CountMismatch {
            what: "links",
            expected: 3,
            found: 2
        }
    );
    batch.push(&chain, Vec2::ONE).unwrap();
    assert_eq!(
        batch
            .solve(Solver::ClosedForm, &SolveParams::default())
            .unwrap_err(),
        IkError::ClosedFormNeedsTwoLinks { links: 3 }
    );
    let bad = SolveParams {
        tolerance: -1.0,
        ..SolveParams::default()
    };
    let scalar = Solver::Fabrik
        .solve(&mut chain.clone(), Vec2::ONE, &bad)
        .unwrap_err();
    assert_eq!(batch.solve(Solver::Fabrik, &bad).unwrap_err(), scalar);
    // The plain iterations check the same way.
    let plain = Solver::Fabrik
        .iterate(&mut chain.clone(), Vec2::ONE, 10, &bad)
        .unwrap_err();
    assert_eq!(plain, scalar);
    assert_eq!(batch.iterate(Solver::Fabrik, 10, &bad).unwrap_err(), scalar);
    assert!(matches!(
        Solver::Ccd.iterate(&mut chain.clone(), Vec2::NAN, 10, &SolveParams::default()),
        Err(IkError::NonFiniteTarget { .. })
    ));
    assert_eq!(
        batch
            .iterate(Solver::ClosedForm, 10, &SolveParams::default())
            .unwrap_err(),
        IkError::ClosedFormNeedsTwoLinks { links: 3 }
    );
    assert!(batch.set_target(0, Vec2::INFINITY).is_err());
    assert_eq!(batch.set_target(5, Vec2::ONE), Ok(false));
    assert!(batch.report(1).is_none() && batch.angles(1).is_none());
    // An unreachable target stretches the chain, never NaN.
    batch.set_target(0, Vec2::new(100.0, 0.0)).unwrap();
    for solver in Solver::ALL.into_iter().filter(|s| s.fits(3)) {
        batch.solve(solver, &SolveParams::default()).unwrap();
        let report = batch.report(0).unwrap();
        assert!(
            !report.reached && (report.distance - 97.0).abs() < 1e-2,
            "{solver}: {report:?}"
        );
        assert!(batch.angles(0).unwrap().iter().all(|a| a.is_finite()));
        // Plain iterations stretch it too (the Jacobian ones aim at the nearest reachable
        // point), without NaN.
        batch.iterate(solver, 200, &SolveParams::default()).unwrap();
        let report = batch.report(0).unwrap();
        assert!(
            !report.reached && (report.distance - 97.0).abs() < 1e-2,
            "{solver} plain: {report:?}"
        );
        assert!(batch.angles(0).unwrap().iter().all(|a| a.is_finite()));
    }
}

#[test]
fn an_unsolved_chain_reports_where_it_stands() {
    let chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0]).unwrap();
    let mut batch = ChainBatch::new(2).unwrap();
    batch.push(&chain, Vec2::new(0.0, 1.0)).unwrap();
    batch
        .solve(Solver::Fabrik, &SolveParams::default())
        .unwrap();
    // Pushed after a solve, into the same block and moved to another base.
    let i = batch
        .push_with_base(&chain, Vec2::new(5.0, 0.0), Vec2::new(5.0, 3.0))
        .unwrap();
    let report = batch.report(i).unwrap();
    assert!(
        (report.distance - 13.0_f32.sqrt()).abs() < 1e-6,
        "{report:?}"
    );
    assert!(!report.reached && report.iterations == 0);
    assert_eq!(report.end, Vec2::new(7.0, 0.0));
}

#[test]
fn write_to_sets_the_chain() {
    let mut chain = Chain::straight(Vec2::new(1.0, 2.0), &[1.0, 2.0]).unwrap();
    let target = Vec2::new(2.5, 3.5);
    let mut batch = ChainBatch::new(2).unwrap();
    batch.push(&chain, target).unwrap();
    batch
        .solve(Solver::ClosedForm, &SolveParams::default())
        .unwrap();
    assert_eq!(batch.write_to(0, &mut chain), Ok(true));
    assert!(chain.end_effector().distance(target) < 1e-5);
    let positions = batch.joint_positions(0).unwrap();
    assert!(positions[2].distance(target) < 1e-5);
    assert_eq!(positions[0], Vec2::new(1.0, 2.0));
}
