//! Across crates: every move of a planned route is within reach of the IK solvers.

use glam::Vec2;
use stick_solo::ik::{Chain, SolveParams, Solver};
use stick_solo::planner::{MilestoneId, Obstacle, Roadmap, RoadmapParams, Sampling, Wall};

#[test]
fn every_solver_climbs_a_planned_route() {
    let lengths = [5.0, 10.0, 5.0, 10.0];
    let reach: f32 = lengths.iter().sum();
    let wall = Wall {
        holds: vec![Vec2::new(0.0, -90.0), Vec2::new(0.0, 90.0)],
        obstacles: vec![Obstacle::circle(Vec2::ZERO, 20.0, 5.0).unwrap()],
        sampling: Some(Sampling {
            count: 400,
            min: Vec2::splat(-100.0),
            max: Vec2::splat(100.0),
            min_spacing: 4.0,
            seed: 3,
        }),
    };
    let params = RoadmapParams {
        min_edge: 2.0,
        max_edge: 0.8 * reach,
        ..Default::default()
    };
    let roadmap = Roadmap::build(&wall, params).unwrap();
    let route = roadmap
        .astar(MilestoneId(0), MilestoneId(1))
        .unwrap()
        .expect("a route");
    for solver in Solver::ALL.into_iter().filter(|s| s.fits(lengths.len())) {
        let mut arm = Chain::straight(roadmap.position(MilestoneId(0)).unwrap(), &lengths).unwrap();
        for hold in &route.milestones[1..] {
            let target = roadmap.position(*hold).unwrap();
            let report = solver
                .solve(&mut arm, target, &SolveParams::default())
                .unwrap();
            assert!(report.reached, "{solver} missed {hold}: {report:?}");
            arm.set_base(target).unwrap();
        }
    }
}
