//! Damped least squares: `Δθ = Jᵀ (JJᵀ + λ²I)⁻¹ e`.
//!
//! Wampler (1986) and Nakamura and Hanafusa (1986); see Buss (2004). The damping `λ`
//! (a fraction [`SolveParams::damping`] of the chain's reach) keeps the step bounded where
//! the pseudo-inverse blows up near singular poses, at the price of slower convergence
//! there. Joints on a limit that the error pushes outwards drop out of the step.
//!
//! ```
//! use ik::{Chain, Solver, SolveParams};
//! use glam::Vec2;
//! // Straight chain, target behind the base: J Jᵀ is singular at the start.
//! let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0, 1.0]).unwrap();
//! let report = Solver::DampedLeastSquares.solve(&mut chain, Vec2::new(-1.0, 0.5), &SolveParams::default()).unwrap();
//! assert!(report.reached);
//! ```

use glam::Vec2;

use super::{Links, Scratch, SolveParams, aimed_error, apply_step, damped_step, transpose_step};

/// One damped-least-squares update.
pub(crate) fn iterate(
    links: Links<'_>,
    angles: &mut [f32],
    target: Vec2,
    params: &SolveParams,
    scratch: &mut Scratch,
) {
    let (e, e_aim) = aimed_error(links, angles, target, scratch);
    let lambda = params.damping * links.reach();
    // Near a singularity the Gauss-Newton step may not reduce the error at all (it asks
    // for motion the chain cannot make); the transpose step always can.
    if !(damped_step(e_aim, lambda * lambda, scratch)
        && apply_step(links, angles, target, e.length(), params.max_step, scratch))
    {
        transpose_step(e, scratch);
        apply_step(links, angles, target, e.length(), params.max_step, scratch);
    }
}
