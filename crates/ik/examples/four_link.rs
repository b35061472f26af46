//! Solves one 4-link chain (the report's 5, 10, 5, 10 arm) with every iterative solver
//! and prints iterations and residuals; the closed form is shown on a 2-link chain.
//!
//! ```text
//! cargo run -p ik --example four_link
//! ```

use glam::Vec2;
use ik::{Chain, IkError, SolveParams, Solver};

fn main() -> Result<(), IkError> {
    let lengths = [5.0, 10.0, 5.0, 10.0];
    let start = [0.4, 0.3, -0.2, 0.5];
    let targets = [
        ("reachable", Vec2::new(12.0, 18.0)),
        ("behind the base", Vec2::new(-20.0, -5.0)),
        ("out of reach", Vec2::new(40.0, 0.0)),
    ];
    let params = SolveParams::default();
    println!(
        "4-link chain {lengths:?}, reach {}",
        lengths.iter().sum::<f32>()
    );
    println!(
        "{:<22} {:<16} {:>6} {:>8} {:>12} {:>8}",
        "solver", "target", "iters", "restarts", "residual", "reached"
    );
    for (label, target) in targets {
        for solver in Solver::ALL.into_iter().filter(|s| s.fits(lengths.len())) {
            let mut chain = Chain::new(Vec2::ZERO, &lengths, &start)?;
            let r = solver.solve(&mut chain, target, &params)?;
            println!(
                "{:<22} {:<16} {:>6} {:>8} {:>12.3e} {:>8}",
                solver.name(),
                label,
                r.iterations,
                r.restarts,
                r.distance,
                r.reached
            );
        }
    }
    let mut two = Chain::straight(Vec2::ZERO, &[15.0, 5.0])?;
    let r = Solver::ClosedForm.solve(&mut two, Vec2::new(10.0, 8.0), &params)?;
    println!(
        "{:<22} {:<16} {:>6} {:>8} {:>12.3e} {:>8}  (2-link 15, 5)",
        Solver::ClosedForm.name(),
        "reachable",
        r.iterations,
        r.restarts,
        r.distance,
        r.reached
    );
    Ok(())
}
