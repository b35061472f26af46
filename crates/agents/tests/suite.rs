//! A slice of the climbing suite: every body on generated walls of every kind and
//! direction, every tick checked against the rock. The whole suite (`sandbox suite`, or
//! the ignored `the_whole_suite`) is written up in BENCHMARKS.md.

#![allow(clippy::unwrap_used)]

use agents::NO_PROGRESS_LIMIT;
use agents::generate::{Direction, WallKind};
use agents::suite::{SuiteParams, SuiteReport, run_suite};

fn check(params: &SuiteParams, least_rate: f32) -> SuiteReport {
    let report = run_suite(params, |_, _| {});
    eprint!("{}", report.table());
    for r in &report.results {
        assert_eq!(
            r.touches, 0,
            "{} {} seed {}: a link touched the rock",
            r.wall, r.body, r.seed
        );
        assert!(
            r.longest_without_progress <= NO_PROGRESS_LIMIT + 2.0,
            "{} {} seed {}: {:.1} s without progress",
            r.wall,
            r.body,
            r.seed,
            r.longest_without_progress
        );
        assert!(r.error.is_none(), "{} {}: {:?}", r.wall, r.body, r.error);
        if !r.finished {
            // A climber that does not finish says why, well before the time limit.
            assert!(
                r.stuck_reason.is_some(),
                "{} {} seed {}: neither finished nor stuck",
                r.wall,
                r.body,
                r.seed
            );
        }
    }
    let mut names: Vec<&str> = report.results.iter().map(|r| r.body).collect();
    names.dedup();
    for name in names {
        let (done, all) = report.rate(|r| r.body == name);
        assert!(
            done as f32 >= least_rate * all as f32,
            "{name}: {done}/{all} finished\n{}",
            report.table()
        );
    }
    // Every kind and direction was climbed.
    for kind in WallKind::ALL {
        assert!(report.results.iter().any(|r| r.kind == kind), "{kind:?}");
    }
    for direction in Direction::ALL {
        assert!(
            report.results.iter().any(|r| r.direction == direction),
            "{direction:?}"
        );
    }
    report
}

/// Each of the 45 kinds and directions once, every body, one seed: every climb finishes,
/// and the bodies with arms keep the pose figures they have reached (issue 25 aims lower
/// still: see [`agents::suite::POSE_THRESHOLDS`]).
#[test]
fn every_body_climbs_a_wall_of_every_kind_and_direction() {
    let report = check(
        &SuiteParams {
            walls: 45,
            seeds: 1,
            ..SuiteParams::default()
        },
        1.0,
    );
    for name in ["two-arm", "four-limb"] {
        let pose = report.pose(name).unwrap();
        assert_eq!(pose.climbs, 45, "{name}");
        assert!(
            pose.max_joint_step.worst <= 3.0,
            "{name}: a joint jumped\n{report}"
        );
    }
    // Four-limb: before the whole-body search kept to poses without crossings, drew the
    // carried limbs up as a climber does and cut its detours short, the means were 18.4%
    // crossing, 16.4% bent inwards and 12.3% a foot above the hips, the median crossing
    // 14.4%. Before deliberate cross-throughs (counted apart) and plans that keep a
    // tangled body from tangling further: 11.4% crossing, median 5.2%, 14 of 45 climbs
    // within 1%. Before hand hops with no uncrossed way were routed round while another
    // route was left: 7.9%, 2.2% and 21, 11.2% bent inwards and 7.3% a foot above the
    // hips, with 3.2% of ticks in cross-throughs (now 3.3%, 0.0% and 31, 8.4% and 6.1%,
    // with 4.0% in cross-throughs).
    let four = report.pose("four-limb").unwrap();
    let at = format!("{four:?}\n{report}");
    assert!(four.crossing.mean <= 0.04, "{at}");
    assert!(four.crossing.median <= 0.005, "{at}");
    assert!(four.crossing.within >= 28, "{at}");
    assert!(four.cross_through.mean <= 0.05, "{at}");
    assert!(four.inward.mean <= 0.095, "{at}");
    assert!(four.foot_above_hips.mean <= 0.07, "{at}");
    assert!(four.hands_together.mean <= 0.035, "{at}");
    // Two-arm: 3.1% crossing and 7.2% bent inwards before the search's changes, 1.6% and
    // 5.8% before cross-throughs, 0.8% and 5.9% (35 of 45 climbs within 1%) before hops
    // with no uncrossed way were routed round (now 0.1% and 4.9%, 44 within, with 0.2% of
    // ticks in cross-throughs).
    let two = report.pose("two-arm").unwrap();
    let at = format!("{two:?}\n{report}");
    assert!(two.crossing.mean <= 0.004, "{at}");
    assert!(two.crossing.within >= 42, "{at}");
    assert!(two.cross_through.mean <= 0.02, "{at}");
    assert!(two.inward.mean <= 0.06, "{at}");
    assert!(two.hands_together.mean <= 0.03, "{at}");
    assert_eq!(
        two.foot_above_hips.within, 45,
        "a two-arm body has no feet: {at}"
    );
}

/// The suite as BENCHMARKS.md reports it: 200 walls, seeds 1 to 3, every body, at least
/// 99% each. About 30 minutes on two cores:
/// `cargo test --release -p stick-solo-agents --all-features --test suite -- --ignored`.
#[test]
#[ignore = "the whole suite takes minutes; run it with --ignored"]
fn the_whole_suite() {
    check(&SuiteParams::default(), 0.99);
}
