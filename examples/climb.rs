//! A headless climb: a seeded wall with obstacles, a route planned with A*, slippery holds
//! found on the way and the route repaired with D* Lite, and a 4-link climber that
//! cartwheels from hold to hold with IK (its free end grabs the next hold, which becomes
//! its new pivot).
//!
//! ```text
//! cargo run --release --example climb [SEED]
//! ```

use glam::Vec2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use stick_solo::ik::{Chain, SolveParams, Solver};
use stick_solo::planner::{
    DStarLite, MilestoneId, Obstacle, Roadmap, RoadmapParams, Sampling, Wall,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1);
    let lengths = [5.0, 10.0, 5.0, 10.0];
    let wall = Wall {
        holds: vec![Vec2::new(0.0, -90.0), Vec2::new(10.0, 90.0)],
        obstacles: vec![
            Obstacle::circle(Vec2::new(-10.0, 0.0), 18.0, 4.0)?,
            Obstacle::segment(Vec2::new(20.0, 40.0), Vec2::new(70.0, 45.0), 4.0)?,
            Obstacle::segment(Vec2::new(-80.0, -40.0), Vec2::new(5.0, -45.0), 4.0)?,
        ],
        sampling: Some(Sampling {
            count: 500,
            min: Vec2::splat(-100.0),
            max: Vec2::splat(100.0),
            min_spacing: 4.0,
            seed,
        }),
    };
    // Moves no longer than 80% of the reach, so every hold on the route can be grabbed.
    let params = RoadmapParams {
        min_edge: 4.0,
        max_edge: 0.8 * lengths.iter().sum::<f32>(),
        ..Default::default()
    };
    let roadmap = Roadmap::build(&wall, params)?;
    let (start, finish) = (MilestoneId(0), MilestoneId(1));
    println!(
        "wall: {} milestones, {} edges, {} obstacles (seed {seed})",
        roadmap.milestone_count(),
        roadmap.edge_count(),
        roadmap.obstacles().len()
    );
    let Some(first) = roadmap.astar(start, finish)? else {
        println!("no route from the start hold to the finish hold");
        std::process::exit(1);
    };
    println!(
        "planned: {} moves, length {:.1}",
        first.milestones.len() - 1,
        first.cost
    );

    let mut replanner = DStarLite::new(&roadmap, start, finish)?;
    let mut rng = Pcg64::seed_from_u64(seed);
    let position = |m: MilestoneId| roadmap.position(m).ok_or("milestone vanished");
    let mut arm = Chain::straight(position(start)?, &lengths)?;
    let solve = SolveParams::default();
    let (mut at, mut moves, mut slips, mut iterations, mut climbed) = (start, 0, 0, 0, 0.0);
    while at != finish {
        let path = replanner
            .path(&roadmap)
            .ok_or("the wall has no way up any more")?;
        let next = path.milestones[1];
        let target = position(next)?;
        let report = Solver::JacobianTranspose.solve(&mut arm, target, &solve)?;
        iterations += report.iterations;
        if !report.reached {
            return Err(format!(
                "could not reach hold {next} (residual {:.3})",
                report.distance
            )
            .into());
        }
        // One hold in six is slippery (never the finish): the climber slips back and
        // replans around it.
        if next != finish && rng.random_bool(1.0 / 6.0) {
            slips += 1;
            replanner.block(&roadmap, next)?;
            println!("  slipped on {next} at {target:.1}; replanning from {at}");
            continue;
        }
        moves += 1;
        climbed += position(at)?.distance(target);
        at = next;
        arm.set_base(target)?;
        replanner.move_to(&roadmap, at)?;
    }
    println!(
        "finished: {moves} moves, {slips} slips, path length {climbed:.1}, {iterations} IK iterations, {} D* Lite expansions",
        replanner.expansions()
    );
    Ok(())
}
