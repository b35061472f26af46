//! A slice of the climbing suite: every body on generated walls of every kind and
//! direction, every tick checked against the rock. The whole suite (`sandbox suite`, or
//! the ignored `the_whole_suite`) is written up in BENCHMARKS.md.

#![allow(clippy::unwrap_used)]

use agents::NO_PROGRESS_LIMIT;
use agents::generate::{Direction, WallKind};
use agents::suite::{SuiteParams, run_suite};

fn check(params: &SuiteParams, least_rate: f32) {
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
}

/// Each of the 45 kinds and directions once, every body, one seed: every climb finishes.
#[test]
fn every_body_climbs_a_wall_of_every_kind_and_direction() {
    check(
        &SuiteParams {
            walls: 45,
            seeds: 1,
            ..SuiteParams::default()
        },
        1.0,
    );
}

/// The suite as BENCHMARKS.md reports it: 200 walls, seeds 1 to 3, every body, at least
/// 99% each. About 8 minutes on two cores:
/// `cargo test --release -p stick-solo-agents --all-features --test suite -- --ignored`.
#[test]
#[ignore = "the whole suite takes minutes; run it with --ignored"]
fn the_whole_suite() {
    check(&SuiteParams::default(), 0.99);
}
